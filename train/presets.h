// Named tasks: the paper's (environment id, time-limit wrapper and step
// budget, taken from upstream uoe-agents/seac, seac/configs/*.yaml and
// README, with the ids of the current upstream registrations: lbforaging v3,
// rware v2), and this project's continuous-control tasks on the MuJoCo
// worlds (see the notes in presets.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace seac::train {

struct Preset {
  std::string name;         // e.g. "lbf-10x10-3p-3f"
  std::string env_id;       // e.g. "Foraging-10x10-3p-3f-v3"
  int time_limit = 0;       // steps of SEAC's TimeLimit wrapper (0: env's own end only)
  std::int64_t steps = 0;   // training budget in environment timesteps (all copies)
  std::string note;         // where the numbers come from
  std::vector<std::string> env_args;  // environment overrides (before the user's --env-arg)
  std::vector<std::string> sets;      // hyperparameters (before the user's --set)
  // IQL / SEQL on the paper's tasks (upstream seac/seql): their budget in
  // timesteps (0: `steps`) and hyperparameters after `sets`.
  std::int64_t q_steps = 0;
  std::vector<std::string> q_sets;
};

const std::vector<Preset>& presets();
// Throws std::runtime_error naming the unknown preset and listing the valid ones.
const Preset& find_preset(const std::string& name);

}  // namespace seac::train
