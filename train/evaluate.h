// Evaluation of a learner's current policies on fresh environment copies.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/learner.h"
#include "sim/registry.h"

namespace seac::train {

struct EvalResult {
  int episodes = 0;
  double mean = 0;               // mean total episode return (sum over agents)
  double std = 0;                // population standard deviation of the totals
  std::vector<double> agent_means;  // per agent
  double mean_length = 0;
  std::vector<double> totals;    // one per episode, in copy order
};

// Runs `episodes` episodes, one on each of `episodes` copies of `spec` seeded
// `seed + i`, under the time limit, all stepped together; actions from
// `act_eval` (greedy: the mode, else sampled; for a world with action masks,
// among each state's available actions). Throws std::runtime_error if
// the environment does not fit the learner (agent count, observation size,
// action count).
EvalResult evaluate_policy(agents::Learner& learner, const sim::EnvSpec& spec, int time_limit, int episodes,
                           bool greedy, std::uint64_t seed);

// The learner shape for `env`'s agents: a Categorical policy for one
// Discrete action per agent, a Gaussian one for a Box; action_masks when
// the environment has available-action masks. Throws
// std::runtime_error (prefixed by `what`) for other action spaces.
agents::LearnerShape learner_shape_for(const sim::Env& env, int num_envs, const std::string& what);
// "3 agents, 16 observation features, Discrete(5)" (or "Box(2)").
std::string shape_text(const agents::LearnerShape& shape);
// Throws std::runtime_error, one line naming both shapes, unless the policy
// `shape` fits `env` (agents, observation size, action kind and size).
void check_env_fits(const sim::Env& env, const agents::LearnerShape& shape, const std::string& what);
// act_eval into a buffer of the environment's kind (ints or floats), the
// integer actions restricted to `mask` (`[n][agent][num_actions]`, the
// environment's available actions; nullptr: every action).
void act_eval(agents::Learner& learner, const float* obs, int n, sim::ActionBuffer& actions, bool greedy,
              const std::uint8_t* mask);

}  // namespace seac::train
