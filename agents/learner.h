// The learner interface the training loop drives: the actor-critics (SEAC,
// IAC, SNAC; agents/learner.cpp) and the Q-learners (IQL, SEQL;
// agents/dqn_learner.cpp) are separate implementations behind it.
//
// One learner holds every agent of one task: their networks, optimisers,
// rollout storage and its own random generator (for sampling actions). It is
// driven in the order of upstream seac/train.py:
//
//   learner.start(obs, venv.action_mask());  // [env][agent][feature]
//   repeat:
//     for t in 0..num_steps-1:
//       learner.act(actions);                // samples for the current obs
//       venv.step(actions);
//       learner.observe(venv.obs(), venv.rewards(), venv.ended(), venv.truncated(),
//                       venv.final_obs(), venv.action_mask(), venv.final_action_mask());
//     stats = learner.update();              // returns, losses, optimiser steps
//
// Action masks (LearnerShape::action_masks, for worlds with available-action
// masks: sim::Env::action_mask): `[env][agent][num_actions]` bytes, 1 =
// available, in sim::VectorEnv's layout. A learner made with action_masks
// needs them in start() and observe() (every row with at least one available
// action) and stores them with its rollout or replay; one made without
// refuses them. Its policies never pick an unavailable action: the
// actor-critics sample from (and learn with) the softmax over the available
// actions only, the Q-learners take the argmax, explore and bootstrap over
// the available actions only. Acting for evaluation takes an optional mask
// with the same meaning, for any discrete learner.
//
// No LibTorch type appears in this header; implementations keep torch in
// their .cpp files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/hyperparams.h"

namespace seac::agents {

// Named scalars of one update (per agent where it says so). Losses are the
// unscaled terms (no value_coef / entropy_coef / lambda factors; see the
// comment block in agents/learner.cpp); the SEAC terms are summed over the
// other agents k != i.
struct UpdateStats {
  std::vector<float> policy_loss;   // per agent: own A2C policy loss
  std::vector<float> value_loss;    // per agent: own value loss
  std::vector<float> entropy;       // per agent: mean entropy of own policy
  std::vector<float> seac_policy_loss;  // per agent: other agents' weighted policy terms (0 for IAC)
  std::vector<float> seac_value_loss;   // per agent: other agents' weighted value terms (0 for IAC)
  std::vector<float> grad_norm;     // per agent: norm before clipping
  float importance_weight_mean = 0;  // over all (i, k != i) pairs and samples; 0 for IAC/SNAC
  float importance_weight_min = 0;
  float importance_weight_max = 0;
  float importance_weight_frac_above_10 = 0;  // fraction of those weights > 10 (before any is_clip)
  // False when the update took no optimiser step (a Q-learner before its
  // warm-up is done): the stats are then empty and not logged.
  bool optimised = true;
};
// IQL / SEQL fill value_loss (own transitions' mean squared TD error),
// seac_value_loss (SEQL: the other agents' transitions', unweighted; IQL 0)
// and grad_norm; their policy_loss, entropy and seac_policy_loss are empty.

// Exactly one of num_actions (a Categorical policy over Discrete(n)) and
// action_dim (a diagonal Gaussian policy over a Box of that many floats) is
// positive.
struct LearnerShape {
  int num_agents = 0;
  int obs_size = 0;
  int num_actions = 0;  // Discrete(n) per agent; 0 for a continuous learner
  int num_envs = 0;     // parallel environments in the rollout
  int action_dim = 0;   // Box dimensions per agent; 0 for a discrete learner (after num_envs, so
                        // that brace-initialised discrete shapes {N, D, A, E} keep their meaning)
  bool action_masks = false;  // the environment has available-action masks (discrete only)

  bool continuous() const { return action_dim > 0; }
  // Outputs of the policy head per agent: logits (discrete) or means (continuous).
  int head() const { return continuous() ? action_dim : num_actions; }
};

class Learner {
 public:
  virtual ~Learner() = default;

  // Builds the learner for `hp.algo` on `hp.backend`; the learner's generator
  // and network initialisation are seeded from `seed`. Throws
  // std::runtime_error for bad hyperparameters or shape (shape.num_envs must
  // equal hp.num_processes).
  static std::unique_ptr<Learner> create(const Hyperparams& hp, const LearnerShape& shape,
                                         std::uint64_t seed);

  virtual const LearnerShape& shape() const = 0;
  virtual const Hyperparams& hyperparams() const = 0;

  // Sets the first observations of the rollout (`[env][agent][feature]`) and,
  // for a learner with action_masks, their masks (`[env][agent][num_actions]`).
  virtual void start(const float* obs, const std::uint8_t* mask) = 0;
  void start(const float* obs) { start(obs, nullptr); }
  // Samples one action per env and agent from the current observations,
  // without autograd: `[env][agent]` integers for a discrete learner,
  // `[env][agent][action_dim]` floats for a continuous one (the unclipped
  // Gaussian sample; the environment clips it to its Box). Calling the
  // overload of the other kind throws std::runtime_error.
  virtual void act(int* actions) = 0;
  virtual void act(float* actions) = 0;
  // Records the step's result: next observations `[env][agent][feature]`,
  // rewards `[env][agent]`, `ended[env]` (episode over, by env or limit) and
  // `truncated[env]` (the end was a time limit: bootstrap). `final_obs`
  // `[env][agent][feature]` holds, for every env that ended, the episode's
  // last observation (before the automatic reset; sim::VectorEnv::final_obs):
  // the Q-learners store it as the transition's next state and throw
  // std::runtime_error without it; the actor-critics ignore it. With
  // action_masks, `next_mask` holds next_obs's masks and `final_mask` the
  // ended episodes' last masks (sim::VectorEnv::action_mask and
  // final_action_mask, `[env][agent][num_actions]`); both nullptr otherwise.
  virtual void observe(const float* next_obs, const float* rewards, const std::uint8_t* ended,
                       const std::uint8_t* truncated, const float* final_obs, const std::uint8_t* next_mask,
                       const std::uint8_t* final_mask) = 0;
  void observe(const float* next_obs, const float* rewards, const std::uint8_t* ended,
               const std::uint8_t* truncated, const float* final_obs) {
    observe(next_obs, rewards, ended, truncated, final_obs, nullptr, nullptr);
  }
  void observe(const float* next_obs, const float* rewards, const std::uint8_t* ended,
               const std::uint8_t* truncated) {
    observe(next_obs, rewards, ended, truncated, nullptr, nullptr, nullptr);
  }
  // After num_steps observe() calls: computes returns, updates every agent,
  // and makes the last observations the start of the next rollout.
  virtual UpdateStats update() = 0;

  // Acting for evaluation, outside any rollout: `obs` is `[n][agent][feature]`,
  // writes `[n][agent]`. Greedy takes the mode, else samples from the
  // evaluation generator, which only `seed_eval` sets: an evaluation's
  // randomness depends on the seed it is given, never on earlier evaluations
  // or on training.
  // The float overload writes `[n][agent][action_dim]`; greedy is the mean.
  // `mask` (`[n][agent][num_actions]`, nullptr: every action available)
  // restricts the int overload to the available actions, for any discrete
  // learner: greedy takes the best available one, sampling the policy
  // renormalised over them (Q-learners: exploration among them).
  virtual void act_eval(const float* obs, int n, int* actions, bool greedy, const std::uint8_t* mask) = 0;
  void act_eval(const float* obs, int n, int* actions, bool greedy) { act_eval(obs, n, actions, greedy, nullptr); }
  virtual void act_eval(const float* obs, int n, float* actions, bool greedy) = 0;
  virtual void seed_eval(std::uint64_t seed) = 0;
  // The networks' outputs for `obs` `[n][agent][feature]`: the policy head
  // `[n][agent][head()]` (logits, or Gaussian means) and values `[n][agent]`
  // (no autograd). No masks: the head is the networks' raw output.
  virtual void forward_eval(const float* obs, int n, float* head, float* values) = 0;
  // Q-learners: the head is the Q-values and the values are max_a Q.
  // Continuous learners: every agent's log standard deviations
  // `[agent][action_dim]` (state-independent parameters). Throws for a
  // discrete learner.
  virtual void log_std(float* out) const = 0;

  // Every agent's model and optimiser, the learner's generator and the
  // rollout storage position, to/from one file (written to a temporary file and
  // renamed). `load` throws std::runtime_error naming the mismatch (agent count,
  // sizes, algorithm) and leaves the learner unchanged on error. The file
  // format does not depend on the backend (a fast checkpoint loads into the
  // torch reference); hyperparameters other than the sizes are the loading
  // learner's own.
  virtual void save(const std::string& path) const = 0;
  virtual void load(const std::string& path) = 0;
  // The same file as bytes (the trainer writes them itself, with a manifest
  // and fsync). `name` is the file name that errors mention.
  virtual std::string to_bytes() const = 0;
  virtual void from_bytes(const std::string& bytes, const std::string& name) = 0;
};

}  // namespace seac::agents
