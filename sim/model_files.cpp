#include "sim/model_files.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "sim/env.h"

#ifndef SEAC_MODELS_DIR
#define SEAC_MODELS_DIR "models"
#endif

namespace seac::sim {

std::string models_dir() {
  const char* env = std::getenv("SEAC_MODELS_DIR");
  if (env != nullptr && env[0] != '\0') return env;
  return SEAC_MODELS_DIR;
}

std::string read_model_file(const std::string& relative) {
  const std::string path = models_dir() + "/" + relative;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("model file \"" + path + "\" cannot be read (check SEAC_MODELS_DIR)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace seac::sim
