// Exact port of Level-Based Foraging, upstream `lbforaging` v3
// (uoe-agents/lb-foraging, lbforaging/foraging/environment.py, ForagingEnv).
//
// Rules, rewards and observations are upstream's, step for step, including its
// quirks (see shared/spec/env-state.md): a loader never finds food in row 0 or
// column 0 (upstream tests `row > 1` / `col > 1`); two players swapping cells
// both move; players may share a cell; near the top / left border a player
// sees other players up to 2 * sight cells away. Loading players are taken in
// ascending index order (upstream: arbitrary set order).
//
// Fixed or tightened where upstream crashes or is wrong:
// - a loader that finds no food does nothing (upstream crashes);
// - non-square fields: row coordinates are bounded by rows - 1 and column
//   coordinates by cols - 1 (upstream uses cols - 1 for both);
// - more foods in view than `max_num_food` (only possible from a hand-made
//   state): the first ones in row-major order are listed (upstream overwrites
//   them with the player entries, or crashes);
// - parameters for which upstream's reset always fails are rejected: a field
//   smaller than 3x3, more players than cells;
// - a min_food_level above the sum of the three lowest drawn player levels
//   (max_food_level null) makes upstream's reset raise; here that food gets
//   its min_food_level.
// Reset follows upstream's rules with the project's Rng (not numpy's
// streams): players avoid every player's current cell, including where the
// previous episode left players not yet placed; `seed()` forgets those cells
// so that `reset(seed)` always starts the same episode as a fresh environment.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"

namespace seac::sim {

// ForagingEnv's constructor parameters; names as upstream and as the "params"
// object of the state JSON.
struct LbfConfig {
  int players = 2;                        // number of players
  int rows = 8;                           // field_size[0]
  int cols = 8;                           // field_size[1]
  int max_num_food = 2;                   // foods placed at reset
  int sight = 8;                          // observation radius (cells)
  int max_episode_steps = 50;             // the environment's own end
  bool force_coop = false;                // food level = its max level
  std::vector<int> min_player_level;      // per player (scalars expand)
  std::vector<int> max_player_level;      // per player
  std::vector<int> min_food_level;        // per food
  std::optional<std::vector<int>> max_food_level;  // per food; null = sum of 3 lowest player levels
  bool normalize_reward = true;           // divide by group level * food spawned
  bool grid_observation = false;          // 3 x (2s+1) x (2s+1) layers instead of the vector
  bool observe_agent_levels = true;       // include levels in observations
  double penalty = 0.0;                   // subtracted from each loader of a failed load

  // Parses the "params" object (scalars or lists for the level bounds);
  // unknown keys and invalid values throw Error naming the field.
  static LbfConfig from_json(const nlohmann::json& params);
  nlohmann::json to_json() const;
  // Throws Error if the parameters are inconsistent.
  void validate() const;
};

class LbfEnv final : public Env {
 public:
  enum Action : int { kNone = 0, kNorth = 1, kSouth = 2, kWest = 3, kEast = 4, kLoad = 5 };

  explicit LbfEnv(LbfConfig config);

  std::string family() const override { return "lbf"; }
  void seed(std::uint64_t seed) override;
  void reset() override;
  using Env::reset;  // reset(seed)
  nlohmann::json state() const override;
  void set_state(const nlohmann::json& state) override;
  void write_observations() override;

  const LbfConfig& config() const { return config_; }

  struct Player {
    int row = 0, col = 0, level = 0;
    double score = 0.0;
    double reward = 0.0;
  };
  const std::vector<Player>& players() const { return players_; }
  // Food level at (row, col), 0 if none.
  int food(int row, int col) const { return field_[static_cast<std::size_t>(row) * config_.cols + col]; }
  int current_step() const { return current_step_; }
  int food_spawned() const { return food_spawned_; }

 protected:
  void step_discrete(const int* actions) override;

 private:
  LbfConfig config_;
  std::vector<Player> players_;
  std::vector<int> field_;  // rows * cols food levels
  int current_step_ = 0;
  int food_spawned_ = 0;

  // Derived from the config in the constructor.
  int food_level_bound_ = 0;    // upstream's max food level for the bounds
  int player_level_bound_ = 0;  // max(max_player_level)

  // The foods on the field in row-major order (mirrors `field_`);
  // capacity rows * cols, `num_foods_` used.
  struct Food {
    int cell = 0, row = 0, col = 0, level = 0;
  };
  std::vector<Food> foods_;
  int num_foods_ = 0;
  // Whether a player has had a position since the last seed(): upstream's
  // spawn_players avoids every player's current position, including the
  // previous episode's positions of players not yet placed.
  std::vector<char> has_position_;

  // Scratch, allocated once.
  std::vector<int> cell_count_;   // rows * cols, players targeting each cell (kept zero)
  std::vector<int> cell_level_;   // rows * cols, grid obs: level of the last player per cell
  std::vector<int> target_;       // per player: target cell of this step
  std::vector<int> target_row_, target_col_;
  std::vector<char> loading_;     // per player: LOAD still to be processed
  std::vector<int> group_;        // per player: members of one loading group
  std::vector<int> perm_;         // permutation scratch (players or foods)
  std::vector<int> food_min_, food_max_;  // per food bounds at reset

  void rebuild_foods();
  void remove_food(int cell);
  bool empty_at_reset(int row, int col) const;
  void spawn_players();
  void spawn_food();
  void write_vector_obs();
  void write_grid_obs();
};

}  // namespace seac::sim
