// Helpers shared by the train tests: scratch directories and small runs.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "train/config.h"

namespace seac::train::test {

// A fresh directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("seac-train-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }
  std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// metrics.csv without its last column (timesteps_per_second, wall clock).
inline std::string metrics_without_wall_clock(const std::string& path) {
  std::istringstream in(slurp(path));
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

// The built `seac` binary (SEAC_BINARY) run with `args` by the shell, its
// output captured through files in `dir`.
struct Result {
  int code = -1;
  std::string out, err;
};
inline Result run_seac(const TempDir& dir, const std::string& args) {
  const std::string out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string("'") + SEAC_BINARY + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int st = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// A few hundred timesteps of SEAC on a small foraging task, with every
// interval short enough that each kind of event happens.
inline TrainConfig tiny_config(std::uint64_t seed = 3) {
  TrainConfig c;
  c.env_id = "Foraging-8x8-2p-1f-v3";
  c.time_limit = 25;
  c.seed = seed;
  c.steps = 400;
  c.log_interval = 40;
  c.eval_interval = 200;
  c.eval_episodes = 4;
  c.save_interval = 100;
  return c;
}

}  // namespace seac::train::test
