// Exact port of the particle world of OpenAI's multi-agent particle
// environments and its `simple_tag` scenario (openai/multiagent-particle-envs
// at 83ba4d1: multiagent/core.py World, multiagent/environment.py
// MultiAgentEnv, multiagent/scenarios/simple_tag.py), in float64 as upstream
// computes it with numpy, checked against upstream's own Python
// (tests/data/conform-mpe). What it shares with mj-predator-prey-v1 (the
// `reward` and `prey` parameters, actions, resets, observations, rewards,
// the state schema) is implemented once, in sim/mpe/tag_common.h.
//
// World (simple_tag's make_world): `num_adversaries` predators (radius 0.075,
// accel 3.0, max speed 1.0), then `num_good` prey (radius 0.05, accel 4.0,
// max speed 1.3), then `num_obstacles` landmarks (radius 0.2, not movable).
// Everything collides; every mass is 1. One step, as upstream:
// - action -> force (environment.py `_set_action`, discrete action space,
//   one-hot input): 0 none, 1 +x, 2 -x, 3 +y, 4 -y, times the agent's accel;
//   no action noise;
// - soft contact (core.py `get_collision_force`) for every pair a < b in
//   entity order (agents, then landmarks):
//   penetration = logaddexp(0, -(dist - dist_min) / 1e-3) * 1e-3,
//   force = 1e2 * delta / dist * penetration, added to each movable side;
// - integration (core.py `integrate_state`), dt 0.1, damping 0.25:
//   v *= 0.75; v += F / m * dt; v clipped to max speed by its norm;
//   p += v * dt.
// Observation of agent i (simple_tag's `observation`): own velocity, own
// position, every landmark's position relative to it, every other agent's
// position relative to it (in agent order), every other *prey*'s velocity:
// 16 floats for a predator and 14 for the prey with the default sizes.
//
// Agents of this Env (`learners`):
// - predators (default, the SEAC paper's task): the learners control the
//   predators only (num_agents() == num_adversaries, obs_size() == a
//   predator's observation). The prey are part of the world: their actions
//   come from the `prey` parameter (sim/mpe/prey.h: trained, the default;
//   scripted; random, a uniform action from the env's own Rng every step;
//   still) or from a PreyPolicy set with set_prey_policy, and their
//   observations (computed exactly as upstream, never padded) are kept in
//   their own float64 buffer (world_obs).
// - all (for training a prey against learning predators, scripts/train-prey):
//   every agent is a learner, predators first. The Env interface has one
//   observation size, a predator's; a prey's row holds its own observation
//   (world_obs) followed by zeros up to that size, and those trailing inputs
//   are constant, so a network trained on them ignores them (the exported
//   prey keeps only the real inputs: seac export --inputs). `prey` is unused.
//   Each agent's reward is its own simple_tag reward (`reward` applies to
//   the predators; the prey's is always the dense one).
// Rewards (simple_tag's `reward`) with `reward`:
// - dense: upstream's. Each predator gets +10 for every (prey, predator)
//   pair in collision (shared by all predators); each prey gets -10 per
//   predator touching it and minus bound(|x|) + bound(|y|) of its position,
//   bound(x) = 0 below 0.9, 10 (x - 0.9) below 1, else min(exp(2x - 2), 10).
// - sparse (the SEAC paper's predator-prey): each predator gets +1 for every
//   prey touched by at least two predators in the step, minus its own
//   map-leaving penalty bound(|x|) + bound(|y|) with upstream's `bound`
//   applied to the predator's own position (the soft wall upstream puts
//   around the prey, from |x| = 0.9 on); nothing else. The prey's reward is
//   the dense one in both modes (it is what a prey would be trained on).
// "Touching" is upstream's is_collision: centre distance < sum of radii
// after the step.
//
// Episode end: upstream's env never ends (done() stays false, as upstream's
// `done`). The state counts steps; the step that reaches `max_cycles` (25,
// the SEAC paper's 25-step episodes) sets truncated(), a time limit that the
// learners bootstrap, and the state format's `done` (seac conform) is true
// from then on. Stepping on beyond it is allowed and keeps truncated() set.
//
// Reset (simple_tag's reset_world): agent positions uniform in [-1, 1)^2,
// landmark positions uniform in [-0.9, 0.9)^2, zero velocities, drawn from
// the env's own Rng (sim/rng.h) in entity order, x before y.
//
// State JSON ("env": "mpe-simple-tag", shared/spec/env-state.md):
//   {"env", "params", "step", "agents": [{"p_pos": [x, y], "p_vel": [x, y]}, ...
//    predators first, then prey], "landmarks": [{"p_pos": [x, y]}, ...]}
// numbers as float64 with full precision.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"
#include "sim/mpe/prey.h"
#include "sim/mpe/tag_common.h"

namespace seac::sim {

// Who the learners are: the predators (the SEAC paper's task) or every agent.
enum class MpeLearners { kPredators, kAll };

// Parameters; names as the "params" object of the state JSON.
struct MpeTagConfig {
  int num_adversaries = 3;  // predators: the learners (simple_tag's num_adversaries)
  int num_good = 1;         // prey (num_good_agents)
  int num_obstacles = 2;    // landmarks (num_landmarks)
  int max_cycles = 25;      // steps per episode; the step reaching it sets truncated()
  MpeReward reward = MpeReward::kSparse;  // "sparse" | "dense"
  PreyKind prey = PreyKind::kTrained;     // "trained" | "scripted" | "random" | "still" (sim/mpe/prey.h)
  MpeLearners learners = MpeLearners::kPredators;  // "predators" | "all"

  // Parses the "params" object (every key optional, defaults above);
  // unknown keys and bad values throw Error naming the field.
  static MpeTagConfig from_json(const nlohmann::json& params);
  nlohmann::json to_json() const;
  void validate() const;
};

class MpeSimpleTagEnv final : public Env {
 public:
  // Upstream's constants (core.py World, simple_tag.py make_world).
  static constexpr double kDt = 0.1;
  static constexpr double kDamping = 0.25;
  static constexpr double kContactForce = 1e2;
  static constexpr double kContactMargin = 1e-3;
  static constexpr double kMass = 1.0;
  static constexpr double kAdversarySize = 0.075, kAdversaryAccel = 3.0, kAdversaryMaxSpeed = 1.0;
  static constexpr double kGoodSize = 0.05, kGoodAccel = 4.0, kGoodMaxSpeed = 1.3;
  static constexpr double kLandmarkSize = 0.2;
  static constexpr int kActions = kMpeActions;  // none, +x, -x, +y, -y

  explicit MpeSimpleTagEnv(MpeTagConfig config);

  std::string family() const override { return "mpe-simple-tag"; }
  void seed(std::uint64_t seed) override;
  void reset() override;
  using Env::reset;
  // One action per predator; the prey act by the `prey` parameter / policy.
  nlohmann::json state() const override;
  void set_state(const nlohmann::json& state) override;
  void write_observations() override;

  // Every agent of the world, upstream's order (predators, then prey).
  // step_all takes one action per world agent; the prey's come from
  // `actions` whatever `prey` says (seac conform uses it).
  void step_all(const int* actions);
  int num_world_agents() const { return rules_.num_agents(); }
  // Float64 observation of world agent i (world_obs_size(i) values) and the
  // float64 rewards of the last step, one per world agent.
  const double* world_obs(int i) const { return rules_.obs(i); }
  int world_obs_size(int i) const { return rules_.obs_size(i); }
  const double* world_rewards() const { return rules_.rewards(); }
  // The state format's `done`: the episode reached max_cycles.
  bool episode_over() const { return step_ >= config_.max_cycles; }

  // Replaces the built-in prey behaviour (nullptr restores it).
  void set_prey_policy(std::shared_ptr<PreyPolicy> policy) { prey_policy_ = std::move(policy); }
  // The prey's observation layout (for PreyPolicy implementations).
  PreyObsLayout prey_layout() const { return rules_.prey_layout(); }

  const MpeTagConfig& config() const { return config_; }
  int steps() const { return step_; }
  // Entity e: agents 0..n_agents-1, then landmarks. Positions / velocities (x, y).
  const double* pos(int e) const { return pos_.data() + 2 * static_cast<std::size_t>(e); }
  const double* vel(int e) const { return vel_.data() + 2 * static_cast<std::size_t>(e); }
  double size(int e) const { return size_[static_cast<std::size_t>(e)]; }

  // simple_tag's `bound` (the soft wall penalty of one |coordinate|).
  static double bound(double x) { return TagRules::bound(x); }

 protected:
  void step_discrete(const int* actions) override;

 private:
  void advance();  // the world's step with actions_ set, then rewards and observations
  void write_rewards();
  void restart(int step);  // rewards cleared, not done or truncated, observations written

  MpeTagConfig config_;
  TagRules rules_;  // observations and rewards (sim/mpe/tag_common.h)
  int n_agents_ = 0, n_entities_ = 0;
  int step_ = 0;
  std::shared_ptr<PreyPolicy> prey_policy_;      // set_prey_policy's, else
  std::unique_ptr<PreyPolicy> builtin_prey_;     // the `prey` parameter's (nullptr: still)

  // Per entity (agents, then landmarks).
  std::vector<double> pos_, vel_;  // 2 each (landmark velocities stay 0)
  std::vector<double> size_, accel_, max_speed_;
  // Scratch and outputs, allocated once.
  std::vector<double> force_;              // 2 per agent
  std::vector<int> actions_;               // per agent
};

}  // namespace seac::sim
