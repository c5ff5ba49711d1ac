// seac bench env: environment steps per second with uniform random actions,
// automatic reset, single thread, observations written every step.
#include <chrono>
#include <iomanip>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/registry.h"
#include "sim/rng.h"
#include "train/commands.h"

namespace seac::cli {
namespace {

struct BenchEnvOptions {
  std::string env;
  std::vector<std::string> env_args;
  double seconds = 3.0;
  std::uint64_t seed = 0;
  bool json = false;
};

void run_bench_env(const BenchEnvOptions& o) {
  if (!(o.seconds > 0.0) || o.seconds > 3600.0)
    throw std::runtime_error("bench env: --seconds must be in (0, 3600], got " + std::to_string(o.seconds));
  auto env = sim::make_env(o.env, o.env_args);
  const sim::ActionSpace& space = env->action_space();
  const int agents = env->num_agents();
  const int dims = space.dims();
  sim::ActionBuffer actions(space, static_cast<std::size_t>(agents));
  sim::Rng action_rng(o.seed ^ 0x5eacbe7cULL);
  env->reset(o.seed);

  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto budget = std::chrono::duration<double>(o.seconds);
  std::uint64_t steps = 0, episodes = 0;
  double checksum = 0.0;  // keeps the observation writes observable
  for (;;) {
    for (int k = 0; k < 256; ++k) {
      for (int a = 0; a < agents; ++a)
        for (int d = 0; d < dims; ++d) {
          const auto c = static_cast<std::size_t>(d);
          if (actions.is_float())  // uniform in the Box
            actions.floats()[a * dims + d] =
                static_cast<float>(space.low[c] + (space.high[c] - space.low[c]) * action_rng.uniform());
          else
            actions.ints()[a * dims + d] =
                static_cast<int>(action_rng.below(static_cast<std::uint64_t>(space.nvec[c])));
        }
      env->step(actions);
      checksum += env->obs_all()[0];
      if (env->done() || env->truncated()) {
        env->reset();
        ++episodes;
      }
    }
    steps += 256;
    if (clock::now() - start >= budget) break;
  }
  const double secs = std::chrono::duration<double>(clock::now() - start).count();
  const double sps = static_cast<double>(steps) / secs;
  if (o.json) {
    nlohmann::json j{{"env", o.env},     {"steps", steps},          {"seconds", secs},
                     {"steps_per_second", sps}, {"episodes", episodes}, {"agents", agents},
                     {"obs_size", env->obs_size()}, {"threads", 1}, {"checksum", checksum}};
    std::cout << j.dump() << "\n";
  } else {
    std::cout << o.env << ": " << std::fixed << std::setprecision(0) << sps << " steps/s (" << steps
              << " steps, " << episodes << " episodes, " << std::setprecision(2) << secs
              << " s, 1 thread, " << agents << " agents, obs " << env->obs_size() << ")\n";
  }
}

}  // namespace

CLI::App& add_bench_command(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Benchmarks that print figures");
  bench->require_subcommand(1);
  auto opts = std::make_shared<BenchEnvOptions>();
  auto* env = bench->add_subcommand("env", "Environment steps/s: random actions, auto reset, 1 thread");
  env->add_option("--env", opts->env, "Environment id (see `seac envs`)")->required();
  env->add_option("--env-arg", opts->env_args, "key=value parameter override (repeatable)");
  env->add_option("--seconds", opts->seconds, "Measuring time in seconds")->capture_default_str();
  env->add_option("--seed", opts->seed, "Seed")->capture_default_str();
  env->add_flag("--json", opts->json, "Print one JSON object");
  env->callback([opts] { run_bench_env(*opts); });
  return *bench;
}

}  // namespace seac::cli
