#include "sim/smaclite/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/env.h"

namespace seac::sim::smaclite {

namespace {

// Upstream's Direction: NORTH, SOUTH, EAST, WEST and their (dx, dy).
constexpr int kDx[4] = {0, 0, 1, -1};
constexpr int kDy[4] = {1, -1, 0, 0};
constexpr double kTau = 1;         // rvo2.py TAU, TAU_OBST
constexpr double kInvTau = 1.0;    // INV_TIME_HORIZON(_OBST) = 1 / TAU
constexpr double kShieldPerTick = 2.0 / kTicksPerSecond;
constexpr double kEnergyPerTick = 0.5625 / kTicksPerSecond;
constexpr double kHealPerTick = 9.0 / kTicksPerSecond;
constexpr double kHealPerEnergy = 3;
constexpr double kInf = std::numeric_limits<double>::infinity();

const Vec kZeros{0, 0, false};  // np.zeros(2)

// util/__init__.py point_inside_circle.
bool point_inside_circle(Vec point, Vec center, double radius) {
  const Vec d = vabs(point - center);
  if (d.x > radius || d.y > radius) return false;
  if (sum(d).v <= radius) return true;
  return inner(d, d).v <= pow2(radius);
}

int priority(CombatType c) { return c == CombatType::kDamage ? 1 : 0; }

// The order upstream concatenates per-plane neighbours in: its ALL_PLANES is
// set(Plane), iterated in the order of the names' string hashes, which
// Python seeds per process. The reference trajectories were made with
// PYTHONHASHSEED=0, which gives GROUND, COLOSSUS, AIR; the order only
// matters for exact ties in distance between units of different planes.
constexpr int kQueryPlanes[kPlanes] = {static_cast<int>(Plane::kGround), static_cast<int>(Plane::kColossus),
                                       static_cast<int>(Plane::kAir)};

}  // namespace

bool Obstacle::within_range(const Unit& u, double radius, double radius_sq) const {
  const double dx = std::max(0.0, std::fabs(u.pos.x - cx) - half_width);
  if (dx > radius) return false;
  const double dy = std::max(0.0, std::fabs(u.pos.y - cy) - half_height);
  if (dy > radius) return false;
  return dx + dy <= radius ? true : pow2(dx) + pow2(dy) <= radius_sq;
}

// ---------------------------------------------------------------------------
// NeighbourFinder

void NeighbourFinder::update(const std::vector<Unit>& units, const std::vector<int>& ids, const MapInfo& map) {
  if (ids.empty()) return;  // upstream keeps its old trees when the dict is empty
  for (auto& l : lists_) l.clear();
  for (int id : ids) {
    const Unit& u = units[static_cast<std::size_t>(id)];
    lists_[static_cast<std::size_t>(map.types[static_cast<std::size_t>(u.type)].plane)].push_back(id);
  }
  for (int p = 0; p < kPlanes; ++p) {
    const auto& l = lists_[static_cast<std::size_t>(p)];
    if (l.empty()) continue;
    xy_.resize(2 * l.size());
    for (std::size_t i = 0; i < l.size(); ++i) {
      const Unit& u = units[static_cast<std::size_t>(l[i])];
      xy_[2 * i] = u.pos.x;
      xy_[2 * i + 1] = u.pos.y;
    }
    trees_[static_cast<std::size_t>(p)].build(xy_.data(), static_cast<int>(l.size()));
  }
}

void NeighbourFinder::query(const Unit& u, Plane u_plane, std::uint8_t u_targets, double r, bool same_plane_only,
                            bool targetting_mode, std::vector<std::pair<int, double>>& out) const {
  for (int p : kQueryPlanes) {
    const auto& l = lists_[static_cast<std::size_t>(p)];
    if (l.empty()) continue;
    const bool valid = (!same_plane_only && !targetting_mode) ||
                       (same_plane_only && static_cast<int>(u_plane) == p) ||
                       (targetting_mode && (((u_targets >> p) & 1U) || p == static_cast<int>(Plane::kColossus)));
    if (!valid) continue;
    auto& s = scratch_;
    s.clear();
    trees_[static_cast<std::size_t>(p)].query_radius(u.pos.x, u.pos.y, r, s);
    for (const auto& [idx, d] : s) out.emplace_back(l[static_cast<std::size_t>(idx)], d);
  }
}

void NeighbourFinder::query_targeting(std::vector<Unit>& units, const MapInfo& map, const std::vector<int>& batch,
                                      const std::vector<double>& radii, bool priority) {
  for (int p : kQueryPlanes) {
    const auto& l = lists_[static_cast<std::size_t>(p)];
    if (l.empty()) continue;
    std::size_t valid = 0, with_radius = 0;
    double first_radius = 0;
    for (std::size_t k = 0; k < batch.size(); ++k) {
      const UnitType& t = map.types[static_cast<std::size_t>(units[static_cast<std::size_t>(batch[k])].type)];
      if (t.targets(static_cast<Plane>(p))) {
        if (with_radius == 0) first_radius = radii[k];
        ++with_radius;
      }
      if (t.targets(static_cast<Plane>(p)) || p == static_cast<int>(Plane::kColossus)) ++valid;
    }
    if (valid == 0) continue;
    const bool broadcast = with_radius != valid;
    if (broadcast && with_radius != 1)
      throw Error("smaclite: " + std::to_string(valid) + " units query the " + plane_name(static_cast<Plane>(p)) +
                  " plane with " + std::to_string(with_radius) + " radii (upstream's KDTree query raises here)");
    for (std::size_t k = 0; k < batch.size(); ++k) {
      Unit& u = units[static_cast<std::size_t>(batch[k])];
      const UnitType& t = map.types[static_cast<std::size_t>(u.type)];
      if (!t.targets(static_cast<Plane>(p)) && p != static_cast<int>(Plane::kColossus)) continue;
      scratch_.clear();
      trees_[static_cast<std::size_t>(p)].query_radius(u.pos.x, u.pos.y, broadcast ? first_radius : radii[k], scratch_);
      auto& out = priority ? u.priority_targets : u.potential_targets;
      for (const auto& [idx, d] : scratch_) out.emplace_back(l[static_cast<std::size_t>(idx)], d);
    }
  }
}

// ---------------------------------------------------------------------------
// World

World::World(MapInfo map) : map_(std::move(map)) {
  int healers = 0;
  for (const auto& g : map_.groups) {
    for (const auto& [t, count] : g.units) {
      max_radius_ = std::max(max_radius_, map_.types[static_cast<std::size_t>(t)].radius());
      if (g.faction == Faction::kAlly && map_.types[static_cast<std::size_t>(t)].combat_type == CombatType::kHealing)
        healers += count;
    }
  }
  const int na = n_agents(), ne = n_enemies();
  const int target_actions = healers ? std::max(na - healers, ne) : ne;
  n_actions_ = 6 + target_actions;
  const int nut = map_.num_unit_types;
  enemy_feat_ = 5 + map_.enemy_has_shields + nut;
  ally_feat_ = 5 + map_.ally_has_shields + nut;
  obs_size_ = 4 + ne * enemy_feat_ + (na - 1) * ally_feat_ + 1 + map_.ally_has_shields + nut;
  ally_state_feat_ = 4 + map_.ally_has_shields + nut;
  enemy_state_feat_ = 3 + map_.enemy_has_shields + nut;
  state_size_ = na * ally_state_feat_ + ne * enemy_state_feat_ + na * n_actions_;
  cx_ = map_.width / 2.0;
  cy_ = map_.height / 2.0;
  last_actions_.assign(static_cast<std::size_t>(na), -1);

  // StaticObstacle.from_terrain, with its bookkeeping of visited cells.
  const auto& terrain = map_.terrain;
  const int h = static_cast<int>(terrain.size());
  const int w = static_cast<int>(terrain.front().size());
  std::vector<std::uint8_t> visited(static_cast<std::size_t>(w) * h, 0);
  auto normal = [&](int x, int y) { return terrain[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)] == Terrain::kNormal; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      auto& v = visited[static_cast<std::size_t>(y) * w + x];
      if (v) continue;
      v = 1;
      if (normal(x, y)) continue;
      int x_end = x + 1;
      for (int x2 = x + 1; x2 < w; ++x2) {
        if (normal(x2, y)) break;
        x_end = x2 + 1;
        visited[static_cast<std::size_t>(y) * w + x2] = 1;
      }
      int y_end = y + 1;
      for (int y2 = y + 1; y2 < h; ++y2) {
        bool any_normal = false;
        for (int x2 = x; x2 < x_end; ++x2) any_normal = any_normal || normal(x2, y2);
        if (any_normal) break;
        y_end = y2 + 1;
        for (int x2 = x; x2 < x_end; ++x2) visited[static_cast<std::size_t>(y2) * w + x2] = 1;
      }
      Obstacle o;
      o.id = static_cast<int>(obstacles_.size());
      o.x = x;
      o.y = y;
      o.width = x_end - x;
      o.height = y_end - y;
      o.cx = o.x + o.width / 2;
      o.cy = o.y + o.height / 2;
      o.half_width = o.width / 2;
      o.half_height = o.height / 2;
      o.point[0] = vec64(o.x, o.y);
      o.dir[0] = vec64(1, 0);  // EAST
      o.point[1] = vec64(o.x + o.width, o.y);
      o.dir[1] = vec64(0, 1);  // NORTH
      o.point[2] = vec64(o.x + o.width, o.y + o.height);
      o.dir[2] = vec64(-1, 0);  // WEST
      o.point[3] = vec64(o.x, o.y + o.height);
      o.dir[3] = vec64(0, -1);  // SOUTH
      obstacles_.push_back(o);
    }
  }
  reset();
}

void World::place_group(const Group& g, std::vector<Unit>& units, int& allies, int& enemies) const {
  std::vector<int> all_types;
  for (const auto& [t, count] : g.units)
    for (int i = 0; i < count; ++i) all_types.push_back(t);
  const int group_size = static_cast<int>(all_types.size());
  if (group_size == 0) return;
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(group_size))));
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(side), std::vector<int>(static_cast<std::size_t>(side), -1));
  int a = 0, b = 0;
  for (int t : all_types) {
    grid[static_cast<std::size_t>(b)][static_cast<std::size_t>(a)] = t;
    if (++a == side) {
      a = 0;
      ++b;
    }
  }
  auto type = [&](int t) -> const UnitType& { return map_.types[static_cast<std::size_t>(t)]; };
  std::vector<double> row_radii;
  double sum_radii = 0;  // Python's sum, from 0, left to right
  double group_width = 0;
  for (const auto& row : grid) {
    double r = 0, width = 0;
    bool first = true;
    for (int t : row) {
      const double ur = t >= 0 ? type(t).radius() : 0;
      r = first ? ur : std::max(r, ur);
      first = false;
      width += t >= 0 ? type(t).size : 0;
    }
    row_radii.push_back(r);
    sum_radii += r;
    group_width = row_radii.size() == 1 ? width : std::max(group_width, width);
  }
  const double group_height = 2 * sum_radii + (side - 1) * kGroupBuffer;
  const double m = g.faction == Faction::kAlly ? 1 : -1;
  const double x0 = g.x - m * group_width / 2;
  double y = g.y - m * group_height / 2;
  double prev_row_height = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    double x = x0;
    y += m * (prev_row_height + row_radii[i]);
    prev_row_height = row_radii[i];
    double prev_unit_width = 0;
    for (int t : grid[i]) {
      if (t < 0) continue;
      x += m * (prev_unit_width + type(t).radius());
      prev_unit_width = type(t).radius();
      Unit u;
      u.id = static_cast<int>(units.size());
      u.faction = g.faction;
      u.id_in_faction = g.faction == Faction::kAlly ? allies++ : enemies++;
      u.type = t;
      u.hp = type(t).hp;
      u.shield = type(t).shield;
      u.energy = type(t).starting_energy;
      u.pos = vec32(x, y);
      units.push_back(std::move(u));
      x += m * kGroupBuffer;
    }
    y += m * kGroupBuffer;
  }
}

std::vector<Unit> World::placed_units() const {
  std::vector<Unit> units;
  int allies = 0, enemies = 0;
  for (const auto& g : map_.groups) place_group(g, units, allies, enemies);
  return units;
}

void World::reset() {
  units_ = placed_units();
  agent_ids_.clear();
  enemy_ids_.clear();
  for (const auto& u : units_) (u.faction == Faction::kAlly ? agent_ids_ : enemy_ids_).push_back(u.id);
  if (static_cast<int>(agent_ids_.size()) != n_agents() || static_cast<int>(enemy_ids_.size()) != n_enemies())
    throw Error("smaclite: map " + map_.name + " places " + std::to_string(agent_ids_.size()) + " allies and " +
                std::to_string(enemy_ids_.size()) + " enemies");
  double enemy_total = 0;
  for (int id : enemy_ids_) {
    const Unit& e = units_[static_cast<std::size_t>(id)];
    enemy_total += e.hp + e.shield;
  }
  max_reward_ = n_enemies() * kRewardKill + kRewardWin + enemy_total;
  rebuild_after_load();
}

void World::rebuild_after_load() {
  alive_all_.clear();
  alive_agents_.clear();
  alive_enemies_.clear();
  for (int id : agent_ids_)
    if (units_[static_cast<std::size_t>(id)].alive) alive_agents_.push_back(id);
  for (int id : enemy_ids_)
    if (units_[static_cast<std::size_t>(id)].alive) alive_enemies_.push_back(id);
  for (const auto& u : units_)
    if (u.alive) alive_all_.push_back(u.id);
  // __enemy_attack: every living enemy attack-moves to the attack point.
  for (int id : enemy_ids_) {
    Unit& e = units_[static_cast<std::size_t>(id)];
    if (!e.alive) continue;
    e.command.kind = CommandKind::kAttackMove;
    e.command.pos = vec64(map_.attack_x, map_.attack_y);
  }
  update_finders();
  shuffled_.reserve(units_.size());
  avail_scratch_.resize(static_cast<std::size_t>(n_agents()) * n_actions_);
  avail_row_.resize(static_cast<std::size_t>(n_actions_));
}

void World::update_finders() {
  finder_all_.update(units_, alive_all_, map_);
  finder_ally_.update(units_, alive_agents_, map_);
  finder_enemy_.update(units_, alive_enemies_, map_);
}

double World::step(const int* actions, const std::uint8_t* avail) {
  if (avail == nullptr) {
    avail_actions(avail_scratch_.data());
    avail = avail_scratch_.data();
  }
  for (int i = 0; i < n_agents(); ++i) {
    const int a = actions[i];
    Unit& u = units_[static_cast<std::size_t>(agent_ids_[static_cast<std::size_t>(i)])];
    if (a < 0 || a >= n_actions_) throw Error("smaclite: action " + std::to_string(a) + " of agent " + std::to_string(i) + " is outside 0.." + std::to_string(n_actions_ - 1));
    if (!u.alive) {
      if (a != 0) throw Error("smaclite: agent " + std::to_string(i) + " is dead; its only action is 0, got " + std::to_string(a));
      continue;
    }
    if (!avail[static_cast<std::size_t>(i) * n_actions_ + a])
      throw Error("smaclite: invalid action for agent " + std::to_string(i) + ": " + std::to_string(a));
  }
  for (int i = 0; i < n_agents(); ++i) last_actions_[static_cast<std::size_t>(i)] = actions[i];
  for (int i = 0; i < n_agents(); ++i) {
    Unit& u = units_[static_cast<std::size_t>(agent_ids_[static_cast<std::size_t>(i)])];
    if (u.alive) u.command = command_for(u, actions[i]);
  }
  double reward = 0;
  for (int t = 0; t < kStepMul; ++t) reward += world_step();
  if (alive_enemies_.empty()) reward += kRewardWin;
  reward /= max_reward_ / 20;
  return reward;
}

Command World::command_for(const Unit& u, int action) const {
  Command c;
  if (action == 0) {
    c.kind = CommandKind::kNoop;
  } else if (action == 1) {
    c.kind = CommandKind::kStop;
  } else if (action <= 5) {
    c.kind = CommandKind::kMove;
    c.pos = u.pos + vec64(kDx[action - 2] * kMoveAmount, kDy[action - 2] * kMoveAmount);
  } else {
    c.kind = CommandKind::kAttackUnit;
    const bool healer = type_of(u).combat_type == CombatType::kHealing;
    const auto& ids = healer ? agent_ids_ : enemy_ids_;
    c.target = ids[static_cast<std::size_t>(action - 6)];
  }
  return c;
}

double World::world_step() {
  for (int id : alive_all_) clean_up_target(units_[static_cast<std::size_t>(id)]);

  // Attack-moving enemies collect the allies they could target.
  auto collect = [&](auto&& pick) {
    batch_.clear();
    radii_.clear();
    for (int id : alive_enemies_) {
      const Unit& e = units_[static_cast<std::size_t>(id)];
      if (!pick(e)) continue;
      batch_.push_back(id);
      radii_.push_back(type_of(e).minimum_scan_range + max_radius_);
    }
    return !batch_.empty();
  };
  if (collect([&](const Unit& e) { return type_of(e).combat_type == CombatType::kDamage && e.target < 0; })) {
    finder_ally_.query_targeting(units_, map_, batch_, radii_, false);
    for (int id : alive_agents_) {
      const Unit& a = units_[static_cast<std::size_t>(id)];
      if (a.target < 0) continue;
      Unit& target = units_[static_cast<std::size_t>(a.target)];
      if (type_of(target).targets(type_of(a).plane)) target.potential_targets.emplace_back(a.id, 2e9);
    }
  }
  if (collect([&](const Unit& e) { return type_of(e).combat_type == CombatType::kHealing && e.target < 0; }))
    finder_enemy_.query_targeting(units_, map_, batch_, radii_, false);
  bool ally_healer = false;
  for (int id : alive_agents_)
    ally_healer = ally_healer || type_of(units_[static_cast<std::size_t>(id)]).combat_type == CombatType::kHealing;
  if (ally_healer && collect([&](const Unit& e) {
        return type_of(e).combat_type == CombatType::kDamage && e.target >= 0 &&
               type_of(units_[static_cast<std::size_t>(e.target)]).combat_type != CombatType::kHealing;
      }))
    finder_ally_.query_targeting(units_, map_, batch_, radii_, true);

  for (int id : alive_all_) {
    Unit& u = units_[static_cast<std::size_t>(id)];
    u.pref_velocity = prepare_velocity(u);
  }
  for (int id : alive_all_) {
    Unit& u = units_[static_cast<std::size_t>(id)];
    const UnitType& t = type_of(u);
    neighbours_.clear();
    finder_all_.query(u, t.plane, t.valid_targets, max_radius_ + t.radius(), true, false, neighbours_);
    u.next_velocity = compute_new_velocity(u, neighbours_);
  }

  shuffled_.assign(alive_all_.begin(), alive_all_.end());
  rng_.shuffle(shuffled_.data(), shuffled_.size());
  double reward = 0;
  for (int id : shuffled_) reward += game_step(units_[static_cast<std::size_t>(id)]);
  update_deaths();
  update_finders();
  return reward;
}

void World::update_deaths() {
  for (int id : alive_all_) {
    Unit& u = units_[static_cast<std::size_t>(id)];
    if (u.hp == 0) u.alive = false;
  }
  auto dead = [&](int id) { return !units_[static_cast<std::size_t>(id)].alive; };
  alive_agents_.erase(std::remove_if(alive_agents_.begin(), alive_agents_.end(), dead), alive_agents_.end());
  alive_enemies_.erase(std::remove_if(alive_enemies_.begin(), alive_enemies_.end(), dead), alive_enemies_.end());
  alive_all_.erase(std::remove_if(alive_all_.begin(), alive_all_.end(), dead), alive_all_.end());
}

// ---------------------------------------------------------------------------
// Commands

void World::clean_up_target(Unit& u) {
  u.hit = false;
  u.potential_targets.clear();
  u.priority_targets.clear();
  u.prev_target = u.target;
  switch (u.command.kind) {
    case CommandKind::kAttackUnit:
      u.target = units_[static_cast<std::size_t>(u.command.target)].hp > 0 ? u.command.target : -1;
      break;
    case CommandKind::kMove:
    case CommandKind::kStop:
    case CommandKind::kNoop:
      u.target = -1;
      break;
    case CommandKind::kAttackMove: {
      if (u.target < 0) return;
      const Unit& t = units_[static_cast<std::size_t>(u.target)];
      if (t.hp == 0) {
        u.target = -1;
        return;
      }
      if (t.target == u.id) return;
      const double radius = type_of(u).attack_range + type_of(t).radius() + type_of(u).radius();
      if (!point_inside_circle(u.pos, t.pos, radius)) u.target = -1;
      break;
    }
    case CommandKind::kNone:
      throw Error("smaclite: unit " + std::to_string(u.id) + " has no command (upstream's None)");
  }
}

Vec World::move_velocity(const Unit& u, Vec to) const {
  const UnitType& t = type_of(u);
  if (t.speed == 0) return kZeros;
  double max_velocity = t.speed;
  if (t.combat_type == CombatType::kHealing) {
    // healers shouldn't overtake allies: min over potential targets, default own
    bool first = true;
    for (const auto& [id, d] : u.potential_targets) {
      const double s = type_of(units_[static_cast<std::size_t>(id)]).speed;
      if (first || s < max_velocity) max_velocity = s;
      first = false;
    }
  }
  const Vec dpos = to - u.pos;
  const Num distance = norm(dpos);
  if (distance.v == 0) return kZeros;
  return dpos * f64(max_velocity) / distance;
}

Vec World::attack_unit_velocity(Unit& u, int target) {
  const Unit& t = units_[static_cast<std::size_t>(target)];
  const UnitType& ut = type_of(u);
  const double radius = ut.attack_range + type_of(t).radius() + ut.radius();
  if (!point_inside_circle(u.pos, t.pos, radius) || !ut.targets(type_of(t).plane)) return move_velocity(u, t.pos);
  u.attacking = true;
  return kZeros;
}

int World::pick_target_damage(const Unit& u, bool priority_list) const {
  const auto& list = priority_list ? u.priority_targets : u.potential_targets;
  int best = -1;
  int best_p = 0;
  double best_d = 0;
  const double scan = type_of(u).minimum_scan_range;
  for (const auto& [id, d] : list) {
    const Unit& c = units_[static_cast<std::size_t>(id)];
    if (!(c.hp > 0 && (d < scan + type_of(c).radius() || c.target == u.id))) continue;
    const int p = priority(type_of(c).combat_type);
    if (best < 0 || p < best_p || (p == best_p && d < best_d)) {
      best = id;
      best_p = p;
      best_d = d;
    }
  }
  return best;
}

int World::pick_target_healing(const Unit& u) const {
  int best = -1;
  double best_hp = 0;
  const double scan = type_of(u).minimum_scan_range;
  for (const auto& [id, d] : u.potential_targets) {
    const Unit& c = units_[static_cast<std::size_t>(id)];
    if (!(c.hp > 0 && d < scan + type_of(c).radius() && (c.hp < type_of(c).hp || c.target >= 0))) continue;
    if (best < 0 || c.hp < best_hp) {
      best = id;
      best_hp = c.hp;
    }
  }
  return best;
}

Vec World::prepare_velocity(Unit& u) {
  switch (u.command.kind) {
    case CommandKind::kAttackUnit:
      return attack_unit_velocity(u, u.command.target);
    case CommandKind::kMove:
      return move_velocity(u, u.command.pos);
    case CommandKind::kAttackMove: {
      const bool damage = type_of(u).combat_type == CombatType::kDamage;
      if (u.target < 0) {
        const int closest = damage ? pick_target_damage(u, false) : pick_target_healing(u);
        if (closest < 0) return move_velocity(u, u.command.pos);
        u.target = closest;
      } else if (damage && !u.priority_targets.empty()) {
        const int p = pick_target_damage(u, true);
        if (p >= 0) u.target = p;
      }
      return attack_unit_velocity(u, u.target);
    }
    case CommandKind::kStop:
    case CommandKind::kNoop:
      return kZeros;
    case CommandKind::kNone:
      break;
  }
  throw Error("smaclite: unit " + std::to_string(u.id) + " has no command (upstream's None)");
}

double World::attack_unit_execute(Unit& u, int target) {
  if (!u.attacking) return 0;
  u.attacking = false;
  if (u.cooldown > 0) return 0;
  u.cooldown = type_of(u).cooldown;
  return target_with(u, units_[static_cast<std::size_t>(target)]);
}

double World::execute(Unit& u) {
  switch (u.command.kind) {
    case CommandKind::kStop:
      u.target = -1;
      return 0;
    case CommandKind::kMove:
      return 0;
    case CommandKind::kAttackUnit:
      return attack_unit_execute(u, u.command.target);
    case CommandKind::kAttackMove:
      if (u.target < 0) return 0;
      return attack_unit_execute(u, u.target);
    case CommandKind::kNoop:
      throw Error("smaclite: living unit " + std::to_string(u.id) + " executed a no-op (upstream asserts)");
    case CommandKind::kNone:
      break;
  }
  throw Error("smaclite: unit " + std::to_string(u.id) + " has no command (upstream's None)");
}

double World::game_step(Unit& u) {
  if (u.hp == 0) return 0;
  const UnitType& t = type_of(u);
  u.velocity = u.next_velocity;
  // self.pos += self.velocity * GAME_TICK_TIME, in place into float32
  const Vec delta = u.velocity * f64(kGameTickTime);
  u.pos = vec32(u.pos.x + delta.x, u.pos.y + delta.y);
  if (u.cooldown > 0) u.cooldown = std::max(0.0, u.cooldown - kGameTickTime);
  if (u.shield_cooldown > 0) u.shield_cooldown = std::max(u.shield_cooldown - kGameTickTime, 0.0);
  if (u.shield_cooldown == 0 && u.shield < t.shield) u.shield = std::min(u.shield + kShieldPerTick, t.shield);
  if (u.energy < t.energy) u.energy = std::min(u.energy + kEnergyPerTick, t.energy);
  if (t.hp_regen != 0 && u.hp < t.hp) u.hp = std::min(u.hp + t.hp_regen / kTicksPerSecond, t.hp);
  return execute(u);
}

const NeighbourFinder& World::targeter_finder(const Unit& u) const {
  const bool is_ally = u.faction == Faction::kAlly;
  const bool is_healer = type_of(u).combat_type == CombatType::kHealing;
  return (is_ally != is_healer) ? finder_enemy_ : finder_ally_;
}

double World::target_with(Unit& origin, Unit& target) {
  const UnitType& t = type_of(origin);
  switch (t.targeter) {
    case TargeterKind::kStandard:
      return deal_damage(origin, target);
    case TargeterKind::kHeal:
      heal(origin, target);
      return 0;
    case TargeterKind::kKamikaze: {
      const double bonus = origin.faction == Faction::kAlly ? 0 : origin.hp;
      origin.hp = 0;
      neighbours2_.clear();
      targeter_finder(origin).query(origin, t.plane, t.valid_targets, t.kamikaze_radius + max_radius_, false, false, neighbours2_);
      double reward = 0;
      for (const auto& [id, d] : neighbours2_) {
        Unit& n = units_[static_cast<std::size_t>(id)];
        if (point_inside_circle(n.pos, origin.pos, t.kamikaze_radius + type_of(n).radius()))
          reward += deal_damage(origin, n);
      }
      return reward + bonus;
    }
    case TargeterKind::kLaserBeam: {
      // A line perpendicular to origin -> target, width x height around the target.
      const double beam_radius = std::hypot(t.beam_width, t.beam_height) / 2;
      neighbours2_.clear();
      const UnitType& tt = type_of(target);
      targeter_finder(origin).query(target, tt.plane, tt.valid_targets, beam_radius, false, false, neighbours2_);
      const Vec diff = target.pos - origin.pos;
      const Num ratio = diff[1] / diff[0];
      const double theta = std::atan(-1.0 / ratio.v);
      const double c = std::cos(theta), s = std::sin(theta);
      // np.dot(x, [[c, -s], [s, c]]): plain for the target's (2,) @ (2, 2)
      // and for a single neighbour; OpenBLAS's dgemm for two or more
      // neighbours' (n, 2) @ (2, 2), which fuses the second product.
      auto transform = [&](Vec p) { return vec64(p.x * c + p.y * s, p.x * -s + p.y * c); };
      auto transform_gemm = [&](Vec p) { return vec64(std::fma(p.y, s, p.x * c), std::fma(p.y, c, p.x * -s)); };
      const Vec tt_pos = transform(target.pos);
      const bool gemm = neighbours2_.size() >= 2;
      double reward = 0;
      for (const auto& [id, d] : neighbours2_) {
        Unit& n = units_[static_cast<std::size_t>(id)];
        const Vec tp = gemm ? transform_gemm(n.pos) : transform(n.pos);
        const double dx = std::max(std::fabs(-tp.x + tt_pos.x) - t.beam_width / 2, 0.0);
        const double dy = std::max(std::fabs(-tp.y + tt_pos.y) - t.beam_height / 2, 0.0);
        const double r = type_of(n).radius();
        if (dx * dx + dy * dy <= pow2(r)) reward += deal_damage(origin, n);
      }
      return reward;
    }
  }
  return 0;
}

double World::deal_damage(Unit& origin, Unit& target) {
  const UnitType& t = type_of(origin);
  double damage = t.damage;
  for (const auto& [attr, amount] : t.bonuses)
    if (type_of(target).has(attr)) damage += amount;
  double reward = 0;
  for (int i = 0; i < t.attacks; ++i) reward += take_damage(target, damage);
  return reward;
}

double World::take_damage(Unit& u, double amount) const {
  const UnitType& t = type_of(u);
  u.hit = true;
  if (u.hp == 0) return 0;
  if (t.shield > 0) u.shield_cooldown = 10;
  double reward = 0;
  if (u.shield > 0) {
    const double shielded = std::min(amount, u.shield);
    u.shield -= shielded;
    amount -= shielded;
    reward += shielded;
  }
  const double dealt = std::max(0.0, std::min(amount - t.armor, u.hp));
  u.hp -= dealt;
  reward += dealt;
  if (u.faction == Faction::kAlly) return 0;  // no rewards for allies taking damage
  if (u.hp == 0) reward += kRewardKill;
  return reward;
}

void World::heal(Unit& h, Unit& target) {
  const UnitType& tt = type_of(target);
  if ((h.prev_target != h.target && h.energy < 5) || target.hp == tt.hp) {
    h.target = -1;
    return;
  }
  const double missing = tt.hp - target.hp;
  const double desired = std::min(missing, kHealPerTick);
  if (h.healing_available < desired) {
    const double spent = std::min(1.0, h.energy);
    h.energy -= spent;
    h.healing_available += spent * kHealPerEnergy;
  }
  const double amount = std::min(desired, h.healing_available);
  h.healing_available -= amount;
  target.hp += amount;
}

// ---------------------------------------------------------------------------
// Observations, state, available actions

bool World::can_move(const Unit& u, int direction) const {
  const Vec n = u.pos + vec64(kDx[direction] * (kMoveAmount / 2.0), kDy[direction] * (kMoveAmount / 2.0));
  if (!(0 <= n.y && n.y < map_.width && 0 <= n.x && n.x < map_.height)) return false;
  const auto row = static_cast<std::size_t>(n.y);
  const auto col = static_cast<std::size_t>(n.x);
  if (row >= map_.terrain.size() || col >= map_.terrain[row].size())
    throw Error("smaclite: map " + map_.name + ": upstream reads terrain[" + std::to_string(row) + "][" +
                std::to_string(col) + "] outside the terrain");
  return map_.terrain[row][col] == Terrain::kNormal;
}

void World::agent_avail(const Unit& u, const std::vector<std::pair<int, double>>* targets, std::uint8_t* out) const {
  std::fill(out, out + n_actions_, 0);
  out[1] = 1;
  for (int d = 0; d < 4; ++d) out[2 + d] = can_move(u, d) ? 1 : 0;
  auto set = [&](const Unit& t, const double* distance) {
    if (t.id == u.id) return;
    const int slot = 6 + t.id_in_faction;
    if (slot >= n_actions_)
      throw Error("smaclite: map " + map_.name + ": target action " + std::to_string(slot) + " outside the " +
                  std::to_string(n_actions_) + " actions (upstream raises IndexError)");
    bool ok;
    if (t.hp == 0 || u.hp == 0) ok = false;
    else if (distance != nullptr) ok = *distance <= kAgentTargetRange;
    else ok = point_inside_circle(t.pos, u.pos, kAgentTargetRange);
    out[slot] = ok ? 1 : 0;
  };
  if (targets != nullptr) {
    for (const auto& [id, d] : *targets) set(units_[static_cast<std::size_t>(id)], &d);
  } else if (type_of(u).combat_type == CombatType::kDamage) {
    for (int id : alive_enemies_) set(units_[static_cast<std::size_t>(id)], nullptr);
  } else {
    for (int id : alive_agents_) {
      const Unit& a = units_[static_cast<std::size_t>(id)];
      if (type_of(a).combat_type != CombatType::kHealing) set(a, nullptr);
    }
  }
}

void World::avail_actions(std::uint8_t* out) const {
  for (int i = 0; i < n_agents(); ++i) {
    std::uint8_t* row = out + static_cast<std::size_t>(i) * n_actions_;
    const Unit& u = units_[static_cast<std::size_t>(agent_ids_[static_cast<std::size_t>(i)])];
    if (!u.alive) {
      std::fill(row, row + n_actions_, 0);
      row[0] = 1;
    } else {
      agent_avail(u, nullptr, row);
    }
  }
}

void World::type_one_hot(const Unit& u, float* out) const {
  if (map_.num_unit_types == 0) return;
  std::fill(out, out + map_.num_unit_types, 0.0f);
  out[map_.unit_type_ids[static_cast<std::size_t>(u.type)]] = 1.0f;
}

void World::agent_obs(const Unit& u, const std::vector<std::pair<int, double>>& allies,
                      const std::vector<std::pair<int, double>>& enemies, float* obs) {
  const bool damage = type_of(u).combat_type == CombatType::kDamage;
  std::uint8_t* avail = avail_row_.data();
  agent_avail(u, damage ? &enemies : &allies, avail);
  std::fill(obs, obs + obs_size_, 0.0f);
  for (int d = 0; d < 4; ++d) obs[d] = avail[2 + d];
  auto features = [&](const Unit& o, double distance, float* f, bool shields, float first) {
    const Vec dpos = o.pos - u.pos;
    f[0] = first;
    f[1] = static_cast<float>(distance / kAgentSightRange);
    f[2] = static_cast<float>(dpos.x / kAgentSightRange);
    f[3] = static_cast<float>(dpos.y / kAgentSightRange);
    f[4] = static_cast<float>(o.hp / type_of(o).hp);
    int b = 5;
    if (shields) {
      if (type_of(o).shield == 0) throw Error("smaclite: map " + map_.name + ": unit " + type_of(o).key + " has no shield (upstream divides by zero)");
      f[b++] = static_cast<float>(o.shield / type_of(o).shield);
    }
    type_one_hot(o, f + b);
  };
  for (const auto& [id, d] : enemies) {
    const Unit& e = units_[static_cast<std::size_t>(id)];
    if (e.hp == 0) continue;
    features(e, d, obs + 4 + static_cast<std::size_t>(e.id_in_faction) * enemy_feat_, map_.enemy_has_shields,
             avail[6 + e.id_in_faction]);
  }
  const int ally_base = 4 + n_enemies() * enemy_feat_;
  for (const auto& [id, d] : allies) {
    const Unit& a = units_[static_cast<std::size_t>(id)];
    if (a.id == u.id || a.hp == 0) continue;
    const int slot = a.id_in_faction - (a.id_in_faction > u.id_in_faction ? 1 : 0);
    features(a, d, obs + ally_base + static_cast<std::size_t>(slot) * ally_feat_, map_.ally_has_shields, 1.0f);
  }
  float* own = obs + ally_base + (n_agents() - 1) * ally_feat_;
  own[0] = static_cast<float>(u.hp / type_of(u).hp);
  int b = 1;
  if (map_.ally_has_shields) {
    if (type_of(u).shield == 0) throw Error("smaclite: map " + map_.name + ": unit " + type_of(u).key + " has no shield (upstream divides by zero)");
    own[b++] = static_cast<float>(u.shield / type_of(u).shield);
  }
  type_one_hot(u, own + b);
}

void World::obs(float* out) {
  for (int i = 0; i < n_agents(); ++i) {
    const Unit& u = units_[static_cast<std::size_t>(agent_ids_[static_cast<std::size_t>(i)])];
    float* o = out + static_cast<std::size_t>(i) * obs_size_;
    if (!u.alive) {
      std::fill(o, o + obs_size_, 0.0f);
      continue;
    }
    visible_allies_.clear();
    visible_enemies_.clear();
    const UnitType& t = type_of(u);
    finder_ally_.query(u, t.plane, t.valid_targets, kAgentSightRange, false, false, visible_allies_);
    finder_enemy_.query(u, t.plane, t.valid_targets, kAgentSightRange, false, false, visible_enemies_);
    agent_obs(u, visible_allies_, visible_enemies_, o);
  }
}

void World::unit_state(const Unit& u, bool ally, float* f) const {
  const int len = ally ? ally_state_feat_ : enemy_state_feat_;
  std::fill(f, f + len, 0.0f);
  if (u.hp == 0) return;
  const UnitType& t = type_of(u);
  f[0] = static_cast<float>(u.hp / t.hp);
  const int a = ally ? 1 : 0;
  if (ally) {
    const double denom = t.combat_type != CombatType::kHealing ? t.cooldown : t.energy;
    if (denom == 0) throw Error("smaclite: map " + map_.name + ": unit " + t.key + " has a zero " + (t.combat_type != CombatType::kHealing ? "cooldown" : "energy") + " (upstream divides by zero)");
    f[1] = static_cast<float>((t.combat_type != CombatType::kHealing ? u.cooldown : u.energy) / denom);
  }
  f[1 + a] = static_cast<float>((u.pos.x - cx_) / map_.width);
  f[2 + a] = static_cast<float>((u.pos.y - cy_) / map_.height);
  int base = 3 + a;
  if (ally ? map_.ally_has_shields : map_.enemy_has_shields) {
    if (t.shield == 0) throw Error("smaclite: map " + map_.name + ": unit " + t.key + " has no shield (upstream divides by zero)");
    f[base++] = static_cast<float>(u.shield / t.shield);
  }
  type_one_hot(u, f + base);
}

void World::state_vector(float* out) const {
  std::fill(out, out + state_size_, 0.0f);
  for (int id : alive_agents_) {
    const Unit& u = units_[static_cast<std::size_t>(id)];
    unit_state(u, true, out + static_cast<std::size_t>(u.id_in_faction) * ally_state_feat_);
  }
  float* enemies = out + static_cast<std::size_t>(n_agents()) * ally_state_feat_;
  for (int id : alive_enemies_) {
    const Unit& u = units_[static_cast<std::size_t>(id)];
    unit_state(u, false, enemies + static_cast<std::size_t>(u.id_in_faction) * enemy_state_feat_);
  }
  float* actions = enemies + static_cast<std::size_t>(n_enemies()) * enemy_state_feat_;
  for (int i = 0; i < n_agents(); ++i) {
    const int a = last_actions_[static_cast<std::size_t>(i)];
    if (a >= 0) actions[static_cast<std::size_t>(i) * n_actions_ + a] = 1.0f;
  }
}

// ---------------------------------------------------------------------------
// rvo2.py

Vec World::compute_new_velocity(const Unit& u, const std::vector<std::pair<int, double>>& neighbours) {
  if (!u.pref_velocity.any()) return u.pref_velocity;
  if (u.hp == 0) return u.pref_velocity;
  const UnitType& ut = type_of(u);
  const double radius = ut.radius();
  const double radius_sq = pow2(radius);
  const double max_velocity = ut.speed;
  lines_.clear();
  if (ut.plane == Plane::kGround) {
    const double r = radius + kTau * max_velocity;
    for (const Obstacle& o : obstacles_)
      if (o.within_range(u, r, pow2(r))) {
        // the obstacle lines of o (below)
        for (int i = 0; i < 4; ++i) {
          int i1 = i, i2 = (i + 1) % 4;
          if (!(det(o.point[i1] - u.pos, o.point[i2] - o.point[i1]).v < 0)) continue;  // left_of
          const Vec rel1 = o.point[i1] - u.pos;
          const Vec rel2 = o.point[i2] - u.pos;
          bool covered = false;
          for (const Line& l : lines_) {
            if ((det(rel1 * f64(kInvTau) - l.point, l.direction) - f64(kInvTau * radius)).v >= -1e-5 &&
                (det(rel2 * f64(kInvTau) - l.point, l.direction) - f64(kInvTau * radius)).v >= -1e-5) {
              covered = true;
              break;
            }
          }
          if (covered) continue;
          const Num dist_sq_1 = inner(rel1, rel1);
          const Num dist_sq_2 = inner(rel2, rel2);
          const Vec obstacle_vector = o.point[i2] - o.point[i1];
          const Num s = inner(-rel1, obstacle_vector) / inner(obstacle_vector, obstacle_vector);
          const Vec off = -rel1 - obstacle_vector * s;
          const Num dist_sq_line = inner(off, off);
          Line line;
          if (s.v < 0 && dist_sq_1.v < radius_sq) {
            line.point = kZeros;
            line.direction = normalize(make_vec(-rel1[1], rel1[0]));
            lines_.push_back(line);
            continue;
          } else if (s.v > 1 && dist_sq_2.v <= radius_sq) {
            if (det(rel2, o.dir[i2]).v < 0) continue;
            line.point = kZeros;
            line.direction = normalize(make_vec(-rel2[1], rel2[0]));
            lines_.push_back(line);
            continue;
          } else if (s.v > 0 && s.v < 1 && dist_sq_line.v <= radius_sq) {
            line.point = kZeros;
            line.direction = -o.dir[i1];
            lines_.push_back(line);
            continue;
          }
          const Num r_ = f64(radius);
          auto leg_left = [&](Vec rel, Num leg, Num dsq) {
            return make_vec(rel[0] * leg - rel[1] * r_, rel[0] * r_ + rel[1] * leg) / dsq;
          };
          auto leg_right = [&](Vec rel, Num leg, Num dsq) {
            return make_vec(rel[0] * leg + rel[1] * r_, -rel[0] * r_ + rel[1] * leg) / dsq;
          };
          Vec left_leg, right_leg;
          if (s.v < 0 && dist_sq_line.v <= radius_sq) {
            i2 = i1;
            const Num leg1 = sqrt(dist_sq_1 - f64(radius_sq));
            left_leg = leg_left(rel1, leg1, dist_sq_1);
            right_leg = leg_right(rel1, leg1, dist_sq_1);
          } else if (s.v > 1 && dist_sq_line.v <= radius_sq) {
            i1 = i2;
            const Num leg2 = sqrt(dist_sq_2 - f64(radius_sq));
            left_leg = leg_left(rel2, leg2, dist_sq_2);
            right_leg = leg_right(rel2, leg2, dist_sq_2);
          } else {
            const Num leg1 = sqrt(dist_sq_1 - f64(radius_sq));
            left_leg = leg_left(rel1, leg1, dist_sq_1);
            const Num leg2 = sqrt(dist_sq_2 - f64(radius_sq));
            right_leg = leg_right(rel2, leg2, dist_sq_2);
          }
          const bool same = i1 == i2;
          const Vec left_neighbour_dir = o.dir[(i + 3) % 4];  // o.lines[i - 1]
          bool left_foreign = false, right_foreign = false;
          if (det(left_leg, -left_neighbour_dir).v >= 0) {
            left_leg = -left_neighbour_dir;
            left_foreign = true;
          }
          if (det(right_leg, o.dir[i2]).v <= 0) {
            right_leg = o.dir[i2];
            right_foreign = true;
          }
          const Vec left_cutoff = f64(kInvTau) * (o.point[i1] - u.pos);
          const Vec right_cutoff = f64(kInvTau) * (o.point[i2] - u.pos);
          const Vec cutoff_vector = right_cutoff - left_cutoff;
          const Num t = same ? f64(0.5) : inner(u.velocity - left_cutoff, cutoff_vector) / inner(cutoff_vector, cutoff_vector);
          const Num t_left = inner(u.velocity - left_cutoff, left_leg);
          const Num t_right = inner(u.velocity - right_cutoff, right_leg);
          const Num r_inv = f64(radius * kInvTau);
          if ((t.v < 0 && t_left.v < 0) || (same && t_left.v < 0 && t_right.v < 0)) {
            const Vec w = normalize(u.velocity - left_cutoff);
            line.direction = make_vec(w[1], -w[0]);
            line.point = left_cutoff + r_inv * w;
            lines_.push_back(line);
            continue;
          } else if (t.v > 1 && t_right.v < 0) {
            const Vec w = normalize(u.velocity - right_cutoff);
            line.direction = make_vec(w[1], -w[0]);
            line.point = right_cutoff + r_inv * w;
            lines_.push_back(line);
            continue;
          }
          auto len_sq = [](Vec v) { return inner(v, v).v; };
          const double dist_sq_cutoff =
              (t.v < 0 || t.v > 1 || same) ? kInf : len_sq(u.velocity - (left_cutoff + t * cutoff_vector));
          const double dist_sq_left = t_left.v < 0 ? kInf : len_sq(u.velocity - (left_cutoff + t_left * left_leg));
          const double dist_sq_right = t_right.v < 0 ? kInf : len_sq(u.velocity - (right_cutoff + t_right * right_leg));
          // Upstream writes np.array(-d[1], d[0]): a 0-d array of -d[1] (d[0] is
          // read as its dtype), which the cutoff adds to both coordinates.
          auto shifted = [&](Vec cutoff, Vec d) { return cutoff + (r_inv * (-d[1])); };
          if (dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right) {
            line.direction = -o.dir[i1];
            line.point = shifted(left_cutoff, line.direction);
            lines_.push_back(line);
          } else if (dist_sq_left <= dist_sq_right) {
            if (left_foreign) continue;
            line.direction = left_leg;
            line.point = shifted(left_cutoff, line.direction);
            lines_.push_back(line);
          } else {
            if (right_foreign) continue;
            line.direction = -right_leg;
            line.point = shifted(right_cutoff, line.direction);
            lines_.push_back(line);
          }
        }
      }
  }
  const std::size_t num_obstacle_lines = lines_.size();

  for (const auto& [other_id, distance] : neighbours) {
    const Unit& other = units_[static_cast<std::size_t>(other_id)];
    if (other.id == u.id || other.hp == 0) continue;
    const Vec relative_position = other.pos - u.pos;
    const Vec relative_velocity = u.velocity - other.velocity;
    const Num distance_sq = f64(pow2(distance));
    const Num combined_radius = f64(radius + type_of(other).radius());
    const Num combined_radius_sq = f64(pow2(combined_radius.v));
    const Num multiplier = f64(other.pref_velocity.any() ? 0.5 : 1);
    Line line;
    Vec uvec;
    if (distance_sq.v > combined_radius_sq.v) {
      const Vec w = relative_velocity - f64(kInvTau) * relative_position;
      const Num w_length_sq = inner(w, w);
      const Num dot_product_1 = inner(w, relative_position);
      if (dot_product_1.v < 0 && sq(dot_product_1).v > (combined_radius_sq * w_length_sq).v) {
        const Num w_length = sqrt(w_length_sq);
        const Vec unit_w = w / w_length;
        line.direction = make_vec(unit_w[1], -unit_w[0]);
        uvec = (combined_radius * f64(kInvTau) - w_length) * unit_w;
      } else {
        const Num leg = sqrt(distance_sq - combined_radius_sq);
        const Vec& rp = relative_position;
        if (det(relative_position, w).v > 0) {
          line.direction = make_vec(rp[0] * leg - rp[1] * combined_radius, rp[0] * combined_radius + rp[1] * leg) / distance_sq;
        } else {
          line.direction = make_vec(-rp[0] * leg - rp[1] * combined_radius, rp[0] * combined_radius - rp[1] * leg) / distance_sq;
        }
        const Num dot_product_2 = inner(relative_velocity, line.direction);
        uvec = dot_product_2 * line.direction - relative_velocity;
      }
    } else {
      const Num inv_time_step = f64(kTicksPerSecond);
      const Vec w = relative_velocity - inv_time_step * relative_position;
      const Num w_length = norm(w);
      const Vec unit_w = w / w_length;
      line.direction = make_vec(unit_w[1], -unit_w[0]);
      uvec = (combined_radius * inv_time_step - w_length) * unit_w;
    }
    line.point = u.velocity + multiplier * uvec;
    lines_.push_back(line);
  }

  Vec result;
  const double max_velocity_sq = pow2(max_velocity);
  const std::size_t ok = lp2(lines_, max_velocity, max_velocity_sq, u.pref_velocity, false, result);
  if (ok < lines_.size()) result = lp3(num_obstacle_lines, ok, max_velocity, max_velocity_sq, result);
  return result;
}

bool World::lp1(const std::vector<Line>& lines, std::size_t line_no, double max_velocity_sq, Vec pref,
                bool optimize_direction, Vec& result) const {
  const Line& line = lines[line_no];
  const Num dot_product = inner(line.point, line.direction);
  const Num discriminant = sq(dot_product) + f64(max_velocity_sq) - inner(line.point, line.point);
  if (discriminant.v < 0) return false;
  const Num sqrt_discriminant = sqrt(discriminant);
  Num t_left = -dot_product - sqrt_discriminant;
  Num t_right = -dot_product + sqrt_discriminant;
  for (std::size_t k = 0; k < line_no; ++k) {
    const Line& other = lines[k];
    const Num denominator = det(line.direction, other.direction);
    const Num numerator = det(other.direction, line.point - other.point);
    if (std::fabs(denominator.v) < 1e-5) {
      if (numerator.v < 0) return false;
      continue;
    }
    const Num t = numerator / denominator;
    if (denominator.v >= 0) t_right = py_min(t_right, t);
    else t_left = py_max(t_left, t);
    if (t_left.v > t_right.v) return false;
  }
  if (optimize_direction) {
    result = inner(pref, line.direction).v > 0 ? line.point + t_right * line.direction
                                               : line.point + t_left * line.direction;
    return true;
  }
  const Num t = inner(line.direction, pref - line.point);
  if (t.v < t_left.v) result = line.point + t_left * line.direction;
  else if (t.v > t_right.v) result = line.point + t_right * line.direction;
  else result = line.point + t * line.direction;
  return true;
}

std::size_t World::lp2(const std::vector<Line>& lines, double max_velocity, double max_velocity_sq, Vec pref,
                       bool optimize_direction, Vec& result) const {
  if (optimize_direction) result = pref * f64(max_velocity);
  else if (inner(pref, pref).v > max_velocity_sq) result = normalize(pref) * f64(max_velocity);
  else result = pref;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (det(lines[i].direction, lines[i].point - result).v <= 0) continue;  // already outside
    Vec r;
    if (!lp1(lines, i, max_velocity_sq, pref, optimize_direction, r)) return i;
    result = r;
  }
  return lines.size();
}

Vec World::lp3(std::size_t num_obstacle_lines, std::size_t num_success, double max_velocity, double max_velocity_sq,
               Vec result) {
  Num distance = f64(0.0);
  for (std::size_t i = num_success; i < lines_.size(); ++i) {
    const Line line = lines_[i];
    if (det(line.direction, line.point - result).v <= distance.v) continue;
    lp3_lines_.assign(lines_.begin(), lines_.begin() + static_cast<std::ptrdiff_t>(num_obstacle_lines));
    for (std::size_t k = num_obstacle_lines; k < i; ++k) {
      const Line& other = lines_[k];
      Line nl;
      const Num determinant = det(line.direction, other.direction);
      if (std::fabs(determinant.v) <= 1e-5) {
        if (inner(line.direction, other.direction).v > 0) continue;
        nl.point = f64(0.5) * (line.point + other.point);
      } else {
        nl.point = line.point + (det(other.direction, line.point - other.point) / determinant) * line.direction;
      }
      nl.direction = normalize(other.direction - line.direction);
      lp3_lines_.push_back(nl);
    }
    const Vec tmp = result;
    const std::size_t ok =
        lp2(lp3_lines_, max_velocity, max_velocity_sq, make_vec(-line.direction[1], line.direction[0]), true, result);
    if (ok < lp3_lines_.size()) result = tmp;
    distance = det(line.direction, line.point - result);
  }
  return result;
}

}  // namespace seac::sim::smaclite
