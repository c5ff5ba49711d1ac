// The resolved configuration of one training run, as written to the run
// directory's config.json.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/hyperparams.h"

namespace seac::train {

struct TrainConfig {
  std::string preset;                 // preset name, empty when given by --env
  std::string env_id;                 // registry id, e.g. "Foraging-8x8-2p-1f-v3"
  std::vector<std::string> env_args;  // registry overrides "key=value"
  int time_limit = 0;                 // SEAC TimeLimit wrapper steps (0: none)
  agents::Hyperparams hp;             // learner hyperparameters (hp.algo is the algorithm)
  std::uint64_t seed = 0;             // env copy i gets seed + i; learner seeded with seed
  std::int64_t steps = 0;             // budget in timesteps summed over env copies
  // Trainer keys (settable with --set like hyperparameters), in timesteps.
  // An event happens after the first update whose timestep count reaches the
  // next multiple of its interval, and always after the last update.
  std::int64_t log_interval = 40'000;     // metrics.csv / TensorBoard row (upstream: 2000 updates)
  std::int64_t eval_interval = 1'000'000; // evaluation (0: never)
  int eval_episodes = 8;                  // episodes per evaluation (upstream episodes_per_eval)
  std::int64_t save_interval = 1'000'000; // checkpoint (0: only the last)

  // Timesteps per update: num_processes * num_steps.
  std::int64_t steps_per_update() const;
  // floor(steps / steps_per_update()), as upstream.
  std::int64_t num_updates() const;

  // Sets a trainer key or a hyperparameter from a command-line string; throws
  // std::runtime_error for an unknown key or a bad value.
  void set(const std::string& key, const std::string& value);
  // Fills what depends on the budget: an IQL/SEQL epsilon_steps of 0 becomes
  // the run's act() calls, steps / num_processes (upstream anneals epsilon
  // over its whole run).
  void resolve_defaults();
  // Throws std::runtime_error naming the field and value.
  void validate() const;

  // Resolved config: includes the environment's complete parameters.
  nlohmann::json to_json() const;
  // Inverse of to_json; unknown keys or wrong types throw std::runtime_error.
  static TrainConfig from_json(const nlohmann::json& j);
};

// Names of the trainer keys accepted by TrainConfig::set.
const std::vector<std::string>& trainer_keys();

// Parses an integer field ("1000", "1e6"); throws naming `field` and `value`.
std::int64_t parse_int_field(const std::string& field, const std::string& value);

}  // namespace seac::train
