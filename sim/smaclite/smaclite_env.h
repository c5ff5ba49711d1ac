// SMAClite as a seac environment: `smaclite-<map>-v0`.
//
// The world (world.h) is upstream's SMACliteEnv step for step; this adds
// what a learner needs around it:
// - `reward=sparse` (default, the SEAC paper's SMAC setting): +1 for a won
//   battle, -1 for a lost one, 0 for a draw, at the last step only;
//   `reward=dense`: upstream's reward (damage dealt, kills, the win bonus,
//   scaled to at most 20 per episode). Every agent gets the team's reward.
// - `time_limit` (default SMAC's episode limit for the map, e.g. 60 for 3m;
//   0 for none, as upstream has): the step that reaches it ends the episode
//   as a truncation (done() false, truncated() true), bootstrapped like the
//   other worlds' time limits.
// - Available-action masks (Env::action_mask): upstream's get_avail_actions.
// - The generator is upstream's: numpy's PCG64 seeded as gymnasium seeds it;
//   reset(seed) then the same actions give upstream's trajectory.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"
#include "sim/smaclite/world.h"

namespace seac::sim {

enum class SmacReward { kSparse, kDense };

struct SmacliteConfig {
  std::string map = "3m";   // a map in models/smaclite/maps, by name (case-insensitive)
  std::string map_file;     // or a map file's path ("" = use `map`)
  SmacReward reward = SmacReward::kSparse;
  int time_limit = -1;      // -1: SMAC's limit for the map; 0: none

  static SmacliteConfig from_json(const nlohmann::json& params);
  nlohmann::json to_json() const;
};

class SmacliteEnv final : public Env {
 public:
  explicit SmacliteEnv(SmacliteConfig config);

  std::string family() const override { return "smaclite"; }
  void seed(std::uint64_t seed) override;
  void reset() override;
  using Env::reset;
  nlohmann::json state() const override;
  void set_state(const nlohmann::json& state) override;
  void write_observations() override;
  nlohmann::json step_info() const override;

  const SmacliteConfig& config() const { return config_; }
  const smaclite::World& world() const { return world_; }
  // The episode's steps so far, and the resolved time limit (0 = none).
  int steps() const { return steps_; }
  int time_limit() const { return time_limit_; }
  // The last step's dense reward (upstream's, scaled) whatever `reward` says.
  double dense_reward() const { return dense_reward_; }
  bool battle_won() const { return world_.all_enemies_dead(); }
  // get_state(): the global state vector (world().state_size() floats).
  void global_state(float* out) const { world_.state_vector(out); }

 protected:
  void step_discrete(const int* actions) override;

 private:
  SmacliteConfig config_;
  smaclite::World world_;
  int time_limit_ = 0;
  int steps_ = 0;
  double dense_reward_ = 0;
};

}  // namespace seac::sim
