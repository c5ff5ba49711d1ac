// N copies of one environment stepped together, with automatic reset and the
// time-limit wrapper of SEAC's training setup.
//
// Copy `rank` is seeded `seed + rank` (as upstream's make_vec_envs). After a
// step that ends an episode, the copy is reset at once and its observation
// slot holds the first observation of the new episode, as gym's vector envs
// do; the step's rewards and end flags are those of the finished episode.
//
// Time limit (SEAC's `TimeLimit` wrapper): when `time_limit > 0` and a copy
// has taken that many steps, its episode ends; the end is `truncated`
// (bootstrapped by the learners) unless the environment itself ended the
// episode on that step, which is a true end. `time_limit = 0` leaves episode
// ends to the environment.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"

namespace seac::sim {

// Statistics of one finished episode.
struct EpisodeStats {
  int env = 0;                      // copy index
  int length = 0;                   // steps
  std::vector<float> returns;       // per agent
  float total() const {
    float t = 0;
    for (float r : returns) t += r;
    return t;
  }
};

class VectorEnv {
 public:
  // `envs` must be non-empty and all of one family and size (with masks in
  // all copies or in none).
  VectorEnv(std::vector<std::unique_ptr<Env>> envs, int time_limit);

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_agents() const { return envs_[0]->num_agents(); }
  int obs_size() const { return envs_[0]->obs_size(); }
  const ActionSpace& action_space() const { return envs_[0]->action_space(); }
  int time_limit() const { return time_limit_; }

  // Seeds copy i with seed + i and resets all; writes observations.
  void reset(std::uint64_t seed);
  // One joint action per copy, `[env][agent][dims]`: integers or floats as
  // the copies' action space takes (see Env::step), never copied.
  void step(Actions actions);

  // `[env][agent][feature]`, the observation to act on next.
  const float* obs() const { return obs_.data(); }
  // `[env][agent]` rewards of the last step.
  const float* rewards() const { return rewards_.data(); }
  // `[env][agent][feature]`: for a copy whose last step ended its episode,
  // that episode's last observation (before the automatic reset); other
  // copies' slots hold an earlier episode's or zeros. The Q-learners store it
  // as the transition's next state.
  const float* final_obs() const { return final_obs_.data(); }
  // `[env][agent][n]` available actions for obs() (1 = available,
  // n = action_space().n()); nullptr when the world has no masks.
  const std::uint8_t* action_mask() const { return masks_.empty() ? nullptr : masks_.data(); }
  // `[env][agent][n]`: for a copy whose last step ended its episode, that
  // episode's last mask (beside final_obs()); other copies' slots hold an
  // earlier episode's or all ones. nullptr when the world has no masks. The
  // Q-learners store it as the transition's next-state mask.
  const std::uint8_t* final_action_mask() const { return final_masks_.empty() ? nullptr : final_masks_.data(); }
  bool has_action_masks() const { return !masks_.empty(); }
  // `[env]`: 1 if the last step ended the copy's episode (by the env or the limit).
  const std::uint8_t* ended() const { return ended_.data(); }
  // `[env]`: 1 if the end was the time limit's, not the environment's (bootstrap).
  const std::uint8_t* truncated() const { return truncated_.data(); }
  // Episodes that finished during the last step.
  const std::vector<EpisodeStats>& finished() const { return finished_; }

  Env& env(int i) { return *envs_[static_cast<std::size_t>(i)]; }
  const Env& env(int i) const { return *envs_[static_cast<std::size_t>(i)]; }
  int episode_step(int i) const { return steps_[static_cast<std::size_t>(i)]; }
  // Running per-agent returns of copy i's current episode.
  const float* running_returns(int i) const {
    return returns_.data() + static_cast<std::size_t>(i) * num_agents();
  }

  // Checkpointing: every copy's state, generator and episode counters (the
  // masks are the environments' own after set_state).
  nlohmann::json save() const;
  void load(const nlohmann::json& j);

 private:
  void copy_obs(int i);

  std::vector<std::unique_ptr<Env>> envs_;
  int time_limit_;
  std::vector<float> obs_, final_obs_, rewards_, returns_;
  std::vector<std::uint8_t> ended_, truncated_;
  std::vector<std::uint8_t> masks_, final_masks_;  // empty without action masks
  std::vector<int> steps_;
  std::vector<EpisodeStats> finished_;
};

}  // namespace seac::sim
