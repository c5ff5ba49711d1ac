// The models folder (MJCF templates, the shipped trained prey): where it is
// and reading a file from it.
#pragma once

#include <string>

namespace seac::sim {

// $SEAC_MODELS_DIR if set, else the compile-time default (the source tree's
// models/).
std::string models_dir();

// Reads `models_dir()/relative`; throws Error naming the path if it cannot.
std::string read_model_file(const std::string& relative);

}  // namespace seac::sim
