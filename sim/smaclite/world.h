// Exact port of SMAClite's world (uoe-agents/smaclite 0d6abbe: smaclite.py,
// units/, rvo2/ with the numpy velocity updater, util/).
//
// Everything upstream computes is computed here in the same order and in the
// same numpy types (np_ops.h): positions are float32 arrays, velocities
// float32 or float64 depending on how they were made, health and cooldowns
// Python floats. Neighbour queries reproduce scikit-learn's KDTree order
// (kd_tree.h) and the one random draw, the shuffle of the units in every
// game tick, numpy's PCG64 (np_random.h). docs: models/smaclite/README.md.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sim/smaclite/data.h"
#include "sim/smaclite/kd_tree.h"
#include "sim/smaclite/np_ops.h"
#include "sim/smaclite/np_random.h"

namespace seac::sim::smaclite {

// Upstream's constants (smaclite.py, unit.py).
constexpr double kGroupBuffer = 0.05;
constexpr int kAgentSightRange = 9;
constexpr int kAgentTargetRange = 6;
constexpr int kMoveAmount = 2;
constexpr int kStepMul = 8;
constexpr int kRewardWin = 200;
constexpr int kRewardKill = 10;
constexpr int kTicksPerSecond = 16;
constexpr double kGameTickTime = 1.0 / kTicksPerSecond;

enum class CommandKind : std::uint8_t { kNone, kNoop, kStop, kMove, kAttackUnit, kAttackMove };

struct Command {
  CommandKind kind = CommandKind::kNone;
  int target = -1;  // kAttackUnit: the unit's id
  Vec pos;          // kMove / kAttackMove: where to
};

struct Unit {
  int id = 0, id_in_faction = 0;
  int type = 0;  // index into MapInfo::types
  Faction faction = Faction::kAlly;
  double hp = 0, shield = 0, energy = 0, healing_available = 0;
  double cooldown = 0, shield_cooldown = 0;
  Vec pos{0, 0, true};
  Vec velocity{0, 0, true};
  Vec next_velocity, pref_velocity;
  Command command;
  int target = -1, prev_target = -1;
  bool attacking = false, hit = false;
  // In upstream's dicts of living units. A unit leaves them at the end of the
  // tick in which its hp is 0; a medivac that heals it later in that tick
  // leaves it outside with hp > 0 (upstream's behaviour, kept).
  bool alive = true;
  // (unit id, distance), as the attack-move script collects them per tick.
  std::vector<std::pair<int, double>> potential_targets, priority_targets;
};

// One NeighbourFinder (rvo2/neighbour_finder.py): a KD tree per plane over
// the positions of a set of units when it was last updated.
class NeighbourFinder {
 public:
  void update(const std::vector<Unit>& units, const std::vector<int>& ids, const MapInfo& map);
  // Upstream's query_radius for one unit, planes in enum order (GROUND, AIR,
  // COLOSSUS): appends (unit id, distance) to `out`.
  void query(const Unit& u, Plane u_plane, std::uint8_t u_targets, double r, bool same_plane_only,
             bool targetting_mode, std::vector<std::pair<int, double>>& out) const;
  // query_radius(batch, radii, return_distance=True, targetting_mode=True):
  // appends each batch unit's result to its potential_targets (or, with
  // `priority`, priority_targets). Upstream filters the radii to the units
  // that can target a plane but queries every unit for the COLOSSUS plane;
  // where those counts differ scikit-learn broadcasts a single radius or
  // raises, and so does this.
  void query_targeting(std::vector<Unit>& units, const MapInfo& map, const std::vector<int>& batch,
                       const std::vector<double>& radii, bool priority);

 private:
  std::array<std::vector<int>, kPlanes> lists_;
  std::array<KdTree, kPlanes> trees_;
  std::vector<double> xy_;
  mutable std::vector<std::pair<int, double>> scratch_;
};

// rvo2/static_obstacle.py: a rectangle of non-normal terrain and its four
// edges (corner, unit direction), counter-clockwise from the bottom left.
struct Obstacle {
  int id = 0;
  double x = 0, y = 0, width = 0, height = 0, cx = 0, cy = 0, half_width = 0, half_height = 0;
  Vec point[4], dir[4];
  bool within_range(const Unit& u, double radius, double radius_sq) const;
};

class World {
 public:
  explicit World(MapInfo map);

  const MapInfo& map() const { return map_; }
  int n_agents() const { return map_.num_allied_units; }
  int n_enemies() const { return map_.num_enemy_units; }
  int n_actions() const { return n_actions_; }
  int obs_size() const { return obs_size_; }
  int state_size() const { return state_size_; }
  NpRandom& np_random() { return rng_; }
  const NpRandom& np_random() const { return rng_; }

  // Upstream's reset without the seeding (the generator carries on).
  void reset();
  // Upstream's step: the joint action, then kStepMul game ticks. Returns the
  // scaled dense reward; throws Error for an unavailable action. `avail` is
  // avail_actions() of the current state if the caller has it (the Env's
  // mask), else the world computes it.
  double step(const int* actions, const std::uint8_t* avail = nullptr);
  bool all_enemies_dead() const { return alive_enemies_.empty(); }
  bool all_agents_dead() const { return alive_agents_.empty(); }

  // get_avail_actions(): n_agents * n_actions bytes.
  void avail_actions(std::uint8_t* out) const;
  // get_obs(): n_agents * obs_size floats; get_state(): state_size floats.
  void obs(float* out);
  void state_vector(float* out) const;

  // Every unit of the episode by id (the dead ones too).
  const std::vector<Unit>& units() const { return units_; }
  std::vector<Unit>& units_mut() { return units_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const std::vector<int>& alive_agents() const { return alive_agents_; }
  const std::vector<int>& alive_enemies() const { return alive_enemies_; }
  const std::vector<int>& agent_ids() const { return agent_ids_; }  // unit id of agent i
  const std::vector<int>& enemy_ids() const { return enemy_ids_; }
  const std::vector<int>& last_actions() const { return last_actions_; }  // -1 before any step
  std::vector<int>& last_actions_mut() { return last_actions_; }
  double max_reward() const { return max_reward_; }
  void set_max_reward(double r) { max_reward_ = r; }
  const UnitType& type_of(const Unit& u) const { return map_.types[static_cast<std::size_t>(u.type)]; }
  double max_unit_radius() const { return max_radius_; }

  // After units' fields were set from a state: alive lists (from
  // Unit::alive), commands of the enemies and the neighbour finders, as reset
  // leaves them.
  void rebuild_after_load();
  // The units as a fresh reset places them (for set_state's checks).
  std::vector<Unit> placed_units() const;

 private:
  struct Line {
    Vec direction, point;
  };

  void place_group(const Group& g, std::vector<Unit>& units, int& allies, int& enemies) const;
  void update_finders();
  double world_step();
  void update_deaths();
  Command command_for(const Unit& u, int action) const;
  bool can_move(const Unit& u, int direction) const;
  void agent_avail(const Unit& u, const std::vector<std::pair<int, double>>* targets, std::uint8_t* out) const;
  void agent_obs(const Unit& u, const std::vector<std::pair<int, double>>& allies,
                 const std::vector<std::pair<int, double>>& enemies, float* out);
  void unit_state(const Unit& u, bool ally, float* out) const;
  void type_one_hot(const Unit& u, float* out) const;

  // Commands (unit_command.py).
  void clean_up_target(Unit& u);
  Vec prepare_velocity(Unit& u);
  double execute(Unit& u);
  Vec move_velocity(const Unit& u, Vec to) const;
  Vec attack_unit_velocity(Unit& u, int target);
  double attack_unit_execute(Unit& u, int target);
  int pick_target_damage(const Unit& u, bool priority) const;
  int pick_target_healing(const Unit& u) const;
  double game_step(Unit& u);
  // Targeters and damage (targeter.py, unit.py).
  double target_with(Unit& origin, Unit& target);
  double deal_damage(Unit& origin, Unit& target);
  double take_damage(Unit& u, double amount) const;
  void heal(Unit& healer, Unit& target);
  const NeighbourFinder& targeter_finder(const Unit& u) const;

  // rvo2.py
  Vec compute_new_velocity(const Unit& u, const std::vector<std::pair<int, double>>& neighbours);
  void obstacle_lines(const Unit& u);
  // `max_velocity_sq` is max_velocity ** 2 (Python's pow), computed once per unit.
  bool lp1(const std::vector<Line>& lines, std::size_t line_no, double max_velocity_sq, Vec pref,
           bool optimize_direction, Vec& result) const;
  std::size_t lp2(const std::vector<Line>& lines, double max_velocity, double max_velocity_sq, Vec pref,
                  bool optimize_direction, Vec& result) const;
  Vec lp3(std::size_t num_obstacle_lines, std::size_t num_success, double max_velocity, double max_velocity_sq,
          Vec result);

  MapInfo map_;
  int n_actions_ = 0, obs_size_ = 0, state_size_ = 0;
  int enemy_feat_ = 0, ally_feat_ = 0, ally_state_feat_ = 0, enemy_state_feat_ = 0;
  double max_radius_ = 0;
  double cx_ = 0, cy_ = 0;
  NpRandom rng_;

  std::vector<Unit> units_;
  std::vector<int> agent_ids_, enemy_ids_;          // by id_in_faction
  std::vector<int> alive_all_, alive_agents_, alive_enemies_;  // unit ids, dict order
  std::vector<int> last_actions_;
  double max_reward_ = 1;
  NeighbourFinder finder_all_, finder_ally_, finder_enemy_;
  std::vector<Obstacle> obstacles_;

  // Scratch, allocated once.
  std::vector<int> shuffled_, batch_;
  std::vector<double> radii_;
  std::vector<std::pair<int, double>> neighbours_, neighbours2_;
  std::vector<std::pair<int, double>> visible_allies_, visible_enemies_;
  std::vector<Line> lines_, lp3_lines_;
  std::vector<std::uint8_t> avail_scratch_;
  mutable std::vector<std::uint8_t> avail_row_;
};

}  // namespace seac::sim::smaclite
