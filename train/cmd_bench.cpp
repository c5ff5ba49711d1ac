// seac bench env: environment steps per second with uniform random actions
// (uniform among the available ones where the world has action masks),
// automatic reset, single thread, observations written every step. For
// MuJoCo worlds also the real-time factor: simulated over wall seconds.
#include <chrono>
#include <iomanip>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/physics/contention.h"
#include "sim/physics/warehouse.h"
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
  double simulated = 0.0;  // physics seconds (MuJoCo worlds)
  const bool physical = env->physics_time() >= 0.0;
  std::vector<int> available;  // masked worlds: the available actions of one agent
  available.reserve(static_cast<std::size_t>(space.n()));
  for (;;) {
    for (int k = 0; k < 256; ++k) {
      for (int a = 0; a < agents; ++a) {
        if (const std::uint8_t* mask = env->action_mask(a)) {
          available.clear();
          for (int i = 0; i < space.n(); ++i)
            if (mask[i]) available.push_back(i);
          actions.ints()[a] = available[static_cast<std::size_t>(action_rng.below(available.size()))];
          continue;
        }
        for (int d = 0; d < dims; ++d) {
          const auto c = static_cast<std::size_t>(d);
          if (actions.is_float())  // uniform in the Box
            actions.floats()[a * dims + d] =
                static_cast<float>(space.low[c] + (space.high[c] - space.low[c]) * action_rng.uniform());
          else
            actions.ints()[a * dims + d] =
                static_cast<int>(action_rng.below(static_cast<std::uint64_t>(space.nvec[c])));
        }
      }
      const double before = env->physics_time();
      env->step(actions);
      if (physical) simulated += env->physics_time() - before;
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
    if (physical) {
      j["simulated_seconds"] = simulated;
      j["real_time_factor"] = simulated / secs;
    }
    std::cout << j.dump() << "\n";
  } else {
    std::cout << o.env << ": " << std::fixed << std::setprecision(0) << sps << " steps/s (" << steps
              << " steps, " << episodes << " episodes, " << std::setprecision(2) << secs
              << " s, 1 thread, " << agents << " agents, obs " << env->obs_size() << ")";
    if (physical)
      std::cout << "; real-time factor " << std::setprecision(0) << simulated / secs << " ("
                << std::setprecision(3) << simulated / static_cast<double>(steps) << " simulated s per step)";
    std::cout << "\n";
  }
}

struct BenchContentionOptions {
  std::string env;
  std::vector<std::string> env_args;
  int steps = 500;
  std::uint64_t seed = 0;
  bool json = false;
};

void run_bench_contention(const BenchContentionOptions& o) {
  if (o.steps < 1 || o.steps > 1000000)
    throw std::runtime_error("bench contention: --steps must be in [1, 1000000], got " + std::to_string(o.steps));
  auto env = sim::make_env(o.env, o.env_args);
  const auto* wh = dynamic_cast<const sim::MjRwareEnv*>(env.get());
  if (!wh)
    throw std::runtime_error("bench contention: " + o.env + " is not a physics warehouse (mj-rware-...)");
  nlohmann::json out = nlohmann::json::array();
  for (const bool crowded : {false, true}) {
    const sim::ContentionResult r = sim::measure_contention(wh->config(), o.steps, o.seed, crowded);
    const char* start = crowded ? "crowded" : "random";
    if (o.json) {
      out.push_back({{"env", o.env}, {"start", start}, {"steps", r.steps}, {"differing_steps", r.differing_steps},
                     {"step_fraction", r.step_fraction()}, {"robot_fraction", r.robot_fraction()},
                     {"macros_not_ok", r.macros_not_ok}, {"max_awake_shelves", r.max_awake},
                     {"pool_exhausted", r.pool_exhausted}, {"simulated_seconds", r.simulated_seconds},
                     {"wall_seconds", r.wall_seconds}});
    } else {
      std::cout << o.env << " (" << start << " starts): " << std::fixed << std::setprecision(2)
                << 100.0 * r.step_fraction() << "% of " << r.steps << " steps differ from rware ("
                << 100.0 * r.robot_fraction() << "% of robot-steps), " << r.macros_not_ok
                << " macros not ok, at most " << r.max_awake << " shelves awake (" << r.pool_exhausted
                << " wakes without a free body), " << std::setprecision(0) << r.steps / r.wall_seconds << " steps/s\n";
    }
  }
  if (o.json) std::cout << out.dump() << "\n";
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
  auto copts = std::make_shared<BenchContentionOptions>();
  auto* con = bench->add_subcommand(
      "contention", "Physics warehouse: share of discrete steps whose outcome differs from rware's (random and crowded starts)");
  con->add_option("--env", copts->env, "A physics warehouse id (mj-rware-...)")->required();
  con->add_option("--env-arg", copts->env_args, "key=value parameter override (repeatable)");
  con->add_option("--steps", copts->steps, "Steps per start")->capture_default_str();
  con->add_option("--seed", copts->seed, "Seed")->capture_default_str();
  con->add_flag("--json", copts->json, "Print one JSON array");
  con->callback([copts] { run_bench_contention(*copts); });
  return *bench;
}

}  // namespace seac::cli
