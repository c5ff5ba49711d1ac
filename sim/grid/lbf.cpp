// Level-Based Foraging, ported rule by rule from upstream lbforaging v3
// (lbforaging/foraging/environment.py, ForagingEnv). Comments name the
// upstream function each piece mirrors.
#include "sim/grid/lbf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace seac::sim {
namespace {

using nlohmann::json;

constexpr int kMaxSide = 10000;             // rows, cols
constexpr long long kMaxCells = 10000000;   // rows * cols
constexpr int kMaxPlayers = 10000;
constexpr int kMaxSight = 1000000;
constexpr long long kMaxObsFloats = 1 << 26;  // per environment
constexpr int kMaxLevel = 1000000000;
constexpr int kAttempts = 1000;  // upstream's placement attempts

const char* const kParamKeys[] = {"players",          "field_size",       "max_num_food",
                                  "sight",            "max_episode_steps", "force_coop",
                                  "min_player_level", "max_player_level", "min_food_level",
                                  "max_food_level",   "normalize_reward", "grid_observation",
                                  "observe_agent_levels", "penalty"};
const char* const kStateKeys[] = {"env", "params", "current_step", "food_spawned", "players", "field"};

std::string quoted(const std::string& key) { return "\"" + key + "\""; }

// An integer-valued JSON number (Python writes some integers as 11.0).
bool integer_value(const json& v, long long& out) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<long long>::max())) return false;
    out = static_cast<long long>(u);
    return true;
  }
  if (v.is_number_integer()) {
    out = v.get<long long>();
    return true;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > 9.0e15) return false;
    out = static_cast<long long>(d);
    return true;
  }
  return false;
}

// Integer in [lo, hi] or Error "<ctx> "<key>" must be <what>, got <value>".
int int_field(const json& v, const std::string& ctx, const std::string& key, long long lo,
              long long hi, const char* what) {
  long long x = 0;
  if (!integer_value(v, x) || x < lo)
    throw Error(ctx + quoted(key) + " must be " + what + ", got " + v.dump());
  if (x > hi)
    throw Error(ctx + quoted(key) + " must be at most " + std::to_string(hi) + ", got " + v.dump());
  return static_cast<int>(x);
}

bool bool_field(const json& v, const std::string& ctx, const std::string& key) {
  if (!v.is_boolean()) throw Error(ctx + quoted(key) + " must be true or false, got " + v.dump());
  return v.get<bool>();
}

double number_field(const json& v, const std::string& ctx, const std::string& key) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw Error(ctx + quoted(key) + " must be a finite number, got " + v.dump());
  return v.get<double>();
}

// A level bound: a scalar (expanded to n entries) or a list of n entries.
std::vector<int> levels_field(const json& v, const std::string& key, int n, const char* per) {
  const std::string ctx = "lbf params: ";
  const std::string what = "a positive integer or a list of " + std::to_string(n) +
                           " positive integers (one per " + per + ")";
  if (v.is_array()) {
    if (static_cast<int>(v.size()) != n)
      throw Error(ctx + quoted(key) + " must have " + std::to_string(n) + " entries (one per " + per +
                  "), got " + std::to_string(v.size()) + ": " + v.dump());
    std::vector<int> out;
    out.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      out.push_back(int_field(v[i], ctx, key + "[" + std::to_string(i) + "]", 1, kMaxLevel,
                              "a positive integer"));
    return out;
  }
  long long x = 0;
  if (!integer_value(v, x)) throw Error(ctx + quoted(key) + " must be " + what + ", got " + v.dump());
  const int level = int_field(v, ctx, key, 1, kMaxLevel, "a positive integer");
  return std::vector<int>(static_cast<std::size_t>(n), level);
}

std::string list_str(const std::vector<int>& v) { return json(v).dump(); }

// Sum of the (up to) three lowest values, as upstream's `sum(sorted(levels)[:3])`.
long long sum_three_lowest(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  long long s = 0;
  for (std::size_t i = 0; i < v.size() && i < 3; ++i) s += v[i];
  return s;
}

}  // namespace

// ------------------------------------------------------------------ config

LbfConfig LbfConfig::from_json(const json& p) {
  const std::string ctx = "lbf params: ";
  if (!p.is_object()) throw Error("lbf params: must be an object, got " + p.dump());
  for (auto it = p.begin(); it != p.end(); ++it) {
    bool known = false;
    for (const char* k : kParamKeys) known = known || it.key() == k;
    if (!known) {
      std::string list;
      for (const char* k : kParamKeys) list += (list.empty() ? "" : ", ") + std::string(k);
      throw Error(ctx + "unknown key " + quoted(it.key()) + " (known: " + list + ")");
    }
  }
  LbfConfig c;
  if (p.contains("players"))
    c.players = int_field(p["players"], ctx, "players", 1, kMaxPlayers, "a positive integer");
  if (p.contains("field_size")) {
    const json& fs = p["field_size"];
    if (!fs.is_array() || fs.size() != 2)
      throw Error(ctx + "\"field_size\" must be [rows, cols], got " + fs.dump());
    c.rows = int_field(fs[0], ctx, "field_size[0]", 1, kMaxSide, "a positive integer");
    c.cols = int_field(fs[1], ctx, "field_size[1]", 1, kMaxSide, "a positive integer");
  }
  if (p.contains("max_num_food"))
    c.max_num_food = int_field(p["max_num_food"], ctx, "max_num_food", 1, kMaxCells, "a positive integer");
  if (p.contains("sight")) c.sight = int_field(p["sight"], ctx, "sight", 1, kMaxSight, "a positive integer");
  if (p.contains("max_episode_steps"))
    c.max_episode_steps = int_field(p["max_episode_steps"], ctx, "max_episode_steps", 1,
                                    std::numeric_limits<int>::max(), "a positive integer");
  if (p.contains("force_coop")) c.force_coop = bool_field(p["force_coop"], ctx, "force_coop");
  if (p.contains("normalize_reward")) c.normalize_reward = bool_field(p["normalize_reward"], ctx, "normalize_reward");
  if (p.contains("grid_observation")) c.grid_observation = bool_field(p["grid_observation"], ctx, "grid_observation");
  if (p.contains("observe_agent_levels"))
    c.observe_agent_levels = bool_field(p["observe_agent_levels"], ctx, "observe_agent_levels");
  if (p.contains("penalty")) c.penalty = number_field(p["penalty"], ctx, "penalty");
  // Level bounds default to the registered ids' (players 1..2, food from 1).
  c.min_player_level = levels_field(p.value("min_player_level", json(1)), "min_player_level", c.players, "player");
  c.max_player_level = levels_field(p.value("max_player_level", json(2)), "max_player_level", c.players, "player");
  c.min_food_level = levels_field(p.value("min_food_level", json(1)), "min_food_level", c.max_num_food, "food");
  if (p.contains("max_food_level") && !p["max_food_level"].is_null())
    c.max_food_level = levels_field(p["max_food_level"], "max_food_level", c.max_num_food, "food");
  c.validate();
  return c;
}

json LbfConfig::to_json() const {
  json p = json::object();
  p["players"] = players;
  p["field_size"] = json::array({rows, cols});
  p["max_num_food"] = max_num_food;
  p["sight"] = sight;
  p["max_episode_steps"] = max_episode_steps;
  p["force_coop"] = force_coop;
  p["min_player_level"] = min_player_level;
  p["max_player_level"] = max_player_level;
  p["min_food_level"] = min_food_level;
  p["max_food_level"] = max_food_level ? json(*max_food_level) : json(nullptr);
  p["normalize_reward"] = normalize_reward;
  p["grid_observation"] = grid_observation;
  p["observe_agent_levels"] = observe_agent_levels;
  p["penalty"] = penalty;
  return p;
}

void LbfConfig::validate() const {
  const std::string ctx = "lbf params: ";
  auto positive = [&](const char* key, long long v, long long hi) {
    if (v < 1) throw Error(ctx + quoted(key) + " must be a positive integer, got " + std::to_string(v));
    if (v > hi) throw Error(ctx + quoted(key) + " must be at most " + std::to_string(hi) + ", got " + std::to_string(v));
  };
  positive("players", players, kMaxPlayers);
  positive("max_num_food", max_num_food, kMaxCells);
  positive("sight", sight, kMaxSight);
  positive("max_episode_steps", max_episode_steps, std::numeric_limits<int>::max());
  const std::string fs = "[" + std::to_string(rows) + ", " + std::to_string(cols) + "]";
  // Upstream's spawn_food draws rows and columns from [1, size - 1).
  if (rows < 3 || cols < 3)
    throw Error(ctx + "\"field_size\" must be at least [3, 3] (food spawns away from the border), got " + fs);
  if (rows > kMaxSide || cols > kMaxSide || static_cast<long long>(rows) * cols > kMaxCells)
    throw Error(ctx + "\"field_size\" is too large (at most " + std::to_string(kMaxCells) + " cells), got " + fs);
  if (static_cast<long long>(players) > static_cast<long long>(rows) * cols)
    throw Error(ctx + "\"players\" (" + std::to_string(players) + ") must fit on the " + fs + " field");
  if (max_num_food > static_cast<long long>(rows) * cols)
    throw Error(ctx + "\"max_num_food\" (" + std::to_string(max_num_food) + ") must fit on the " + fs + " field");
  if (!std::isfinite(penalty)) throw Error(ctx + "\"penalty\" must be a finite number, got " + std::to_string(penalty));

  auto check_levels = [&](const char* key, const std::vector<int>& v, int n, const char* per) {
    if (static_cast<int>(v.size()) != n)
      throw Error(ctx + quoted(key) + " must have " + std::to_string(n) + " entries (one per " + per +
                  "), got " + std::to_string(v.size()) + ": " + list_str(v));
    for (std::size_t i = 0; i < v.size(); ++i)
      if (v[i] < 1 || v[i] > kMaxLevel)
        throw Error(ctx + quoted(key) + " entries must be integers in 1.." + std::to_string(kMaxLevel) +
                    ", got " + list_str(v));
  };
  check_levels("min_player_level", min_player_level, players, "player");
  check_levels("max_player_level", max_player_level, players, "player");
  for (int i = 0; i < players; ++i)
    if (min_player_level[i] > max_player_level[i])
      throw Error(ctx + "\"min_player_level\" " + list_str(min_player_level) +
                  " must not exceed \"max_player_level\" " + list_str(max_player_level) + " (player " +
                  std::to_string(i) + ")");
  check_levels("min_food_level", min_food_level, max_num_food, "food");
  if (max_food_level) {
    check_levels("max_food_level", *max_food_level, max_num_food, "food");
    for (int i = 0; i < max_num_food; ++i)
      if (min_food_level[i] > (*max_food_level)[i])
        throw Error(ctx + "\"min_food_level\" " + list_str(min_food_level) +
                    " must not exceed \"max_food_level\" " + list_str(*max_food_level) + " (food " +
                    std::to_string(i) + ")");
  }
  if (grid_observation) {
    const long long side = 2LL * sight + 1;
    if (3 * side * side * players > kMaxObsFloats)
      throw Error(ctx + "\"sight\" " + std::to_string(sight) + " makes grid observations too large (" +
                  std::to_string(3 * side * side) + " floats per player)");
  } else if ((3LL * max_num_food + 3LL * players) * players > kMaxObsFloats) {
    throw Error(ctx + "\"max_num_food\" and \"players\" make observations too large");
  }
}

// --------------------------------------------------------------------- env

LbfEnv::LbfEnv(LbfConfig config) : config_(std::move(config)) {
  config_.validate();
  const int n = config_.players;
  const int cells = config_.rows * config_.cols;
  players_.assign(static_cast<std::size_t>(n), Player{});
  field_.assign(static_cast<std::size_t>(cells), 0);
  foods_.assign(static_cast<std::size_t>(cells), Food{});
  has_position_.assign(static_cast<std::size_t>(n), 0);
  cell_count_.assign(static_cast<std::size_t>(cells), 0);
  cell_level_.assign(static_cast<std::size_t>(cells), 0);
  target_.assign(static_cast<std::size_t>(n), 0);
  target_row_.assign(static_cast<std::size_t>(n), 0);
  target_col_.assign(static_cast<std::size_t>(n), 0);
  loading_.assign(static_cast<std::size_t>(n), 0);
  group_.assign(static_cast<std::size_t>(n), 0);
  perm_.assign(static_cast<std::size_t>(std::max(n, config_.max_num_food)), 0);
  food_min_.assign(static_cast<std::size_t>(config_.max_num_food), 0);
  food_max_.assign(static_cast<std::size_t>(config_.max_num_food), 0);

  // _get_observation_space
  player_level_bound_ = *std::max_element(config_.max_player_level.begin(), config_.max_player_level.end());
  food_level_bound_ = config_.max_food_level
                          ? *std::max_element(config_.max_food_level->begin(), config_.max_food_level->end())
                          : static_cast<int>(sum_three_lowest(config_.max_player_level));
  BoxSpace space;
  if (!config_.grid_observation) {
    // Upstream bounds both coordinates by the column count; rows - 1 bounds
    // row coordinates and cols - 1 column coordinates here (non-square fix).
    const auto rmax = static_cast<float>(config_.rows - 1);
    const auto cmax = static_cast<float>(config_.cols - 1);
    for (int i = 0; i < config_.max_num_food; ++i) {
      space.low.insert(space.low.end(), {-1.0f, -1.0f, 0.0f});
      space.high.insert(space.high.end(), {rmax, cmax, static_cast<float>(food_level_bound_)});
    }
    for (int i = 0; i < n; ++i) {
      space.low.insert(space.low.end(), {-1.0f, -1.0f});
      space.high.insert(space.high.end(), {rmax, cmax});
      if (config_.observe_agent_levels) {
        space.low.push_back(0.0f);
        space.high.push_back(static_cast<float>(player_level_bound_));
      }
    }
  } else {
    const int side = 2 * config_.sight + 1;
    const std::size_t layer = static_cast<std::size_t>(side) * side;
    space.low.assign(3 * layer, 0.0f);
    space.high.resize(3 * layer);
    std::fill(space.high.begin(), space.high.begin() + layer,
              config_.observe_agent_levels ? static_cast<float>(player_level_bound_) : 1.0f);
    std::fill(space.high.begin() + layer, space.high.begin() + 2 * layer, static_cast<float>(food_level_bound_));
    std::fill(space.high.begin() + 2 * layer, space.high.end(), 1.0f);
  }
  ActionSpace actions;
  actions.nvec = {6};
  init_buffers(n, std::move(space), std::move(actions));
  reset();
}

void LbfEnv::seed(std::uint64_t s) {
  rng_.reseed(s);
  // A reseeded environment places players as a fresh one does.
  std::fill(has_position_.begin(), has_position_.end(), 0);
}

void LbfEnv::rebuild_foods() {
  num_foods_ = 0;
  for (int r = 0; r < config_.rows; ++r)
    for (int c = 0; c < config_.cols; ++c) {
      const int cell = r * config_.cols + c;
      if (field_[cell] != 0) foods_[num_foods_++] = Food{cell, r, c, field_[cell]};
    }
}

void LbfEnv::remove_food(int cell) {
  field_[cell] = 0;
  int k = 0;
  while (k < num_foods_ && foods_[k].cell != cell) ++k;
  if (k == num_foods_) return;
  for (; k + 1 < num_foods_; ++k) foods_[k] = foods_[k + 1];
  --num_foods_;
}

// _is_empty_location: no food and no player's current position, where players
// not yet placed this episode still stand where the last episode left them.
bool LbfEnv::empty_at_reset(int row, int col) const {
  if (field_[static_cast<std::size_t>(row) * config_.cols + col] != 0) return false;
  for (std::size_t j = 0; j < players_.size(); ++j)
    if (has_position_[j] && players_[j].row == row && players_[j].col == col) return false;
  return true;
}

// spawn_players
void LbfEnv::spawn_players() {
  const int n = config_.players;
  for (int i = 0; i < n; ++i) perm_[i] = i;
  rng_.shuffle(perm_.data(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Player& p = players_[i];
    p.reward = 0.0;
    const int lo = config_.min_player_level[perm_[i]];
    const int hi = config_.max_player_level[perm_[i]];
    bool placed = false;
    for (int attempt = 0; attempt < kAttempts; ++attempt) {
      const auto row = static_cast<int>(rng_.integers(0, config_.rows));
      const auto col = static_cast<int>(rng_.integers(0, config_.cols));
      if (!empty_at_reset(row, col)) continue;
      p.row = row;
      p.col = col;
      p.level = static_cast<int>(rng_.integers(lo, static_cast<std::int64_t>(hi) + 1));
      p.score = 0.0;
      has_position_[i] = 1;
      placed = true;
      break;
    }
    // Upstream keeps the player's previous position, level and score.
    if (!placed && !has_position_[i])
      throw Error("lbf reset: could not place player " + std::to_string(i) + " in " +
                  std::to_string(kAttempts) + " attempts on the " + std::to_string(config_.rows) + "x" +
                  std::to_string(config_.cols) + " field");
  }
}

// spawn_food
void LbfEnv::spawn_food() {
  const int nf = config_.max_num_food;
  const int rows = config_.rows, cols = config_.cols;
  std::vector<int>& lo = food_min_;
  std::vector<int>& hi = food_max_;
  int sum3 = 0;
  if (!config_.max_food_level) {
    // sum of the three lowest player levels (at most 3 values, no allocation)
    int a = std::numeric_limits<int>::max(), b = a, c = a;
    for (const Player& p : players_) {
      const int v = p.level;
      if (v < a) { c = b; b = a; a = v; }
      else if (v < b) { c = b; b = v; }
      else if (v < c) { c = v; }
    }
    long long s = a;
    if (players_.size() > 1) s += b;
    if (players_.size() > 2) s += c;
    sum3 = static_cast<int>(std::min<long long>(s, std::numeric_limits<int>::max()));
  }
  for (int k = 0; k < nf; ++k) perm_[k] = k;
  rng_.shuffle(perm_.data(), static_cast<std::size_t>(nf));
  for (int k = 0; k < nf; ++k) {
    const int src = perm_[k];
    hi[k] = config_.max_food_level ? (*config_.max_food_level)[src] : sum3;
    lo[k] = config_.force_coop ? hi[k] : config_.min_food_level[src];
  }
  int count = 0;
  for (int attempts = 0; count < nf && attempts < kAttempts;) {
    ++attempts;
    const auto row = static_cast<int>(rng_.integers(1, rows - 1));
    const auto col = static_cast<int>(rng_.integers(1, cols - 1));
    // neighborhood(row, col): the 3x3 block around the cell
    bool blocked = false;
    for (int r = std::max(row - 1, 0); r < std::min(row + 2, rows) && !blocked; ++r)
      for (int c = std::max(col - 1, 0); c < std::min(col + 2, cols); ++c)
        if (field_[static_cast<std::size_t>(r) * cols + c] != 0) { blocked = true; break; }
    // neighborhood(row, col, distance=2, ignore_diag=True): the cross
    for (int r = std::max(row - 2, 0); r < std::min(row + 3, rows) && !blocked; ++r)
      if (field_[static_cast<std::size_t>(r) * cols + col] != 0) blocked = true;
    for (int c = std::max(col - 2, 0); c < std::min(col + 3, cols) && !blocked; ++c)
      if (field_[static_cast<std::size_t>(row) * cols + c] != 0) blocked = true;
    if (blocked || !empty_at_reset(row, col)) continue;
    const int cell = row * cols + col;
    // lo > hi (a min_food_level above the sum of the three lowest drawn
    // player levels) makes upstream's draw raise; the food gets lo.
    const int level = lo[count] >= hi[count]
                          ? lo[count]
                          : static_cast<int>(rng_.integers(lo[count], static_cast<std::int64_t>(hi[count]) + 1));
    field_[cell] = level;
    // keep the food list in row-major order (insertion)
    int k = num_foods_++;
    while (k > 0 && foods_[k - 1].cell > cell) {
      foods_[k] = foods_[k - 1];
      --k;
    }
    foods_[k] = Food{cell, row, col, level};
    ++count;
  }
  long long total = 0;
  for (int k = 0; k < num_foods_; ++k) total += foods_[k].level;
  food_spawned_ = static_cast<int>(std::min<long long>(total, std::numeric_limits<int>::max()));
}

void LbfEnv::reset() {
  // The food list mirrors the field: clearing its cells empties the field.
  for (int k = 0; k < num_foods_; ++k) field_[foods_[k].cell] = 0;
  num_foods_ = 0;
  spawn_players();
  spawn_food();
  current_step_ = 0;
  float* rew = rewards_mut();
  for (int i = 0; i < config_.players; ++i) rew[i] = 0.0f;
  set_done(false);
  set_truncated(false);
  write_observations();
}

void LbfEnv::step_discrete(const int* actions) {
  const int n = config_.players;
  const int rows = config_.rows, cols = config_.cols;
  for (int i = 0; i < n; ++i)
    if (actions[i] < kNone || actions[i] > kLoad)
      throw Error("lbf step: action of agent " + std::to_string(i) + " is out of range: " +
                  std::to_string(actions[i]) + " (valid 0..5)");
  ++current_step_;
  const int* field = field_.data();
  int* count = cell_count_.data();
  bool any_load = false;

  // Validity from the state before the step (_gen_valid_moves), invalid
  // actions become NONE; every player targets one cell (collisions dict).
  for (int i = 0; i < n; ++i) {
    Player& p = players_[i];
    p.reward = 0.0;
    const int r = p.row, c = p.col;
    const int here = r * cols + c;
    int tr = r, tc = c;
    char load = 0;
    switch (actions[i]) {
      case kNorth:
        if (r > 0 && field[here - cols] == 0) tr = r - 1;
        break;
      case kSouth:
        if (r < rows - 1 && field[here + cols] == 0) tr = r + 1;
        break;
      case kWest:
        if (c > 0 && field[here - 1] == 0) tc = c - 1;
        break;
      case kEast:
        if (c < cols - 1 && field[here + 1] == 0) tc = c + 1;
        break;
      case kLoad: {
        // adjacent_food, with upstream's clamped indices
        const int up = field[(r > 0 ? r - 1 : 0) * cols + c];
        const int down = field[(r < rows - 1 ? r + 1 : rows - 1) * cols + c];
        const int left = field[r * cols + (c > 0 ? c - 1 : 0)];
        const int right = field[r * cols + (c < cols - 1 ? c + 1 : cols - 1)];
        if (static_cast<long long>(up) + down + left + right > 0) load = 1;
        break;
      }
      default:
        break;
    }
    loading_[i] = load;
    any_load = any_load || load;
    const int target = tr * cols + tc;
    target_[i] = target;
    target_row_[i] = tr;
    target_col_[i] = tc;
    ++count[target];
  }
  // A cell targeted by more than one player: all of them stay.
  for (int i = 0; i < n; ++i) {
    if (count[target_[i]] == 1) {
      players_[i].row = target_row_[i];
      players_[i].col = target_col_[i];
    }
  }
  for (int i = 0; i < n; ++i) count[target_[i]] = 0;

  // Loading, players in ascending index order.
  if (any_load) {
    for (int i = 0; i < n; ++i) {
      if (!loading_[i]) continue;
      loading_[i] = 0;
      const int r = players_[i].row, c = players_[i].col;
      // adjacent_food_location: food in row 0 / column 0 is never found
      int fr = -1, fc = -1;
      if (r > 1 && field_[(r - 1) * cols + c] > 0) { fr = r - 1; fc = c; }
      else if (r < rows - 1 && field_[(r + 1) * cols + c] > 0) { fr = r + 1; fc = c; }
      else if (c > 1 && field_[r * cols + c - 1] > 0) { fr = r; fc = c - 1; }
      else if (c < cols - 1 && field_[r * cols + c + 1] > 0) { fr = r; fc = c + 1; }
      if (fr < 0) continue;  // upstream crashes here; the load does nothing
      const int food = field_[fr * cols + fc];
      // adjacent_players of the food that still load (or are this player)
      int members = 0;
      long long group_level = 0;
      for (int j = 0; j < n; ++j) {
        if (!(loading_[j] || j == i)) continue;
        const int dr = players_[j].row - fr, dc = players_[j].col - fc;
        if (((dr == 1 || dr == -1) && dc == 0) || ((dc == 1 || dc == -1) && dr == 0)) {
          group_[members++] = j;
          group_level += players_[j].level;
          loading_[j] = 0;
        }
      }
      if (group_level < food) {
        for (int m = 0; m < members; ++m) players_[group_[m]].reward -= config_.penalty;
        continue;
      }
      for (int m = 0; m < members; ++m) {
        Player& p = players_[group_[m]];
        p.reward = static_cast<double>(p.level) * static_cast<double>(food);
        if (config_.normalize_reward)
          p.reward = p.reward / (static_cast<double>(group_level) * static_cast<double>(food_spawned_));
      }
      remove_food(fr * cols + fc);
    }
  }

  set_done(num_foods_ == 0 || config_.max_episode_steps <= current_step_);
  float* rew = rewards_mut();
  for (int i = 0; i < n; ++i) {
    players_[i].score += players_[i].reward;
    rew[i] = static_cast<float>(players_[i].reward);
  }
  write_observations();
}

// _make_gym_obs
void LbfEnv::write_observations() {
  if (config_.grid_observation) {
    write_grid_obs();
  } else {
    write_vector_obs();
  }
}

// make_obs_array over _make_obs: foods of the clipped neighbourhood in
// row-major order, then self, then the other visible players in index order.
void LbfEnv::write_vector_obs() {
  const int n = config_.players;
  const int rows = config_.rows, cols = config_.cols, s = config_.sight;
  const int nf = config_.max_num_food;
  const int plen = config_.observe_agent_levels ? 3 : 2;
  const bool levels = config_.observe_agent_levels;
  for (int i = 0; i < n; ++i) {
    float* out = obs_mut(i);
    const int r = players_[i].row, c = players_[i].col;
    const int r0 = r > s ? r - s : 0, c0 = c > s ? c - s : 0;
    const int r1 = std::min(r + s + 1, rows), c1 = std::min(c + s + 1, cols);
    int k = 0;
    if (num_foods_ <= nf) {
      // Branch-free: every food is written at slot k, which only advances
      // when it is in view (k never passes nf, slot nf is overwritten below).
      for (int f = 0; f < num_foods_; ++f) {
        const Food& food = foods_[f];
        const int fr = food.row - r0, fc = food.col - c0;
        out[3 * k] = static_cast<float>(fr);
        out[3 * k + 1] = static_cast<float>(fc);
        out[3 * k + 2] = static_cast<float>(food.level);
        k += static_cast<int>((fr >= 0) & (food.row < r1) & (fc >= 0) & (food.col < c1));
      }
    } else {
      for (int f = 0; f < num_foods_ && k < nf; ++f) {
        const Food& food = foods_[f];
        if (food.row < r0 || food.row >= r1 || food.col < c0 || food.col >= c1) continue;
        out[3 * k] = static_cast<float>(food.row - r0);
        out[3 * k + 1] = static_cast<float>(food.col - c0);
        out[3 * k + 2] = static_cast<float>(food.level);
        ++k;
      }
    }
    for (; k < nf; ++k) {
      out[3 * k] = -1.0f;
      out[3 * k + 1] = -1.0f;
      out[3 * k + 2] = 0.0f;
    }
    float* po = out + 3 * nf;
    // self: _transform_to_neighborhood gives (r - r0, c - c0)
    po[0] = static_cast<float>(r - r0);
    po[1] = static_cast<float>(c - c0);
    if (levels) po[2] = static_cast<float>(players_[i].level);
    int seen = 1;
    const int span = 2 * s;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const int pr = players_[j].row - r0, pc = players_[j].col - c0;
      // visible iff min(rel) >= 0 and max(rel) <= 2 * sight (upstream's test,
      // which can see past the neighbourhood near the top / left border);
      // written branch-free at slot `seen`, which advances only if visible
      // (at most n - 1 others, so the slot stays inside this agent's part)
      float* q = po + plen * seen;
      q[0] = static_cast<float>(pr);
      q[1] = static_cast<float>(pc);
      if (levels) q[2] = static_cast<float>(players_[j].level);
      seen += static_cast<int>((pr >= 0) & (pc >= 0) & (pr <= span) & (pc <= span));
    }
    for (; seen < n; ++seen) {
      float* q = po + plen * seen;
      q[0] = -1.0f;
      q[1] = -1.0f;
      if (levels) q[2] = 0.0f;
    }
  }
}

// make_global_grid_arrays + the per-player windows: layers [agents, foods,
// access] of (2 * sight + 1)^2 around each player, C order.
void LbfEnv::write_grid_obs() {
  const int n = config_.players;
  const int rows = config_.rows, cols = config_.cols, s = config_.sight;
  const int side = 2 * s + 1;
  const std::size_t layer = static_cast<std::size_t>(side) * side;
  // Agents layer: a later player overwrites an earlier one on a shared cell.
  for (int j = 0; j < n; ++j)
    cell_level_[static_cast<std::size_t>(players_[j].row) * cols + players_[j].col] =
        config_.observe_agent_levels ? players_[j].level : 1;
  for (int i = 0; i < n; ++i) {
    float* agents = obs_mut(i);
    float* foods = agents + layer;
    float* access = foods + layer;
    const int top = players_[i].row - s, left = players_[i].col - s;
    for (int wr = 0; wr < side; ++wr) {
      const int r = top + wr;
      float* a = agents + static_cast<std::size_t>(wr) * side;
      float* f = foods + static_cast<std::size_t>(wr) * side;
      float* x = access + static_cast<std::size_t>(wr) * side;
      if (r < 0 || r >= rows) {
        std::fill(a, a + side, 0.0f);
        std::fill(f, f + side, 0.0f);
        std::fill(x, x + side, 0.0f);
        continue;
      }
      const int* frow = field_.data() + static_cast<std::size_t>(r) * cols;
      const int* lrow = cell_level_.data() + static_cast<std::size_t>(r) * cols;
      for (int wc = 0; wc < side; ++wc) {
        const int c = left + wc;
        if (c < 0 || c >= cols) {
          a[wc] = 0.0f;
          f[wc] = 0.0f;
          x[wc] = 0.0f;
          continue;
        }
        a[wc] = static_cast<float>(lrow[c]);
        f[wc] = static_cast<float>(frow[c]);
        x[wc] = (lrow[c] == 0 && frow[c] == 0) ? 1.0f : 0.0f;
      }
    }
  }
  for (int j = 0; j < n; ++j)
    cell_level_[static_cast<std::size_t>(players_[j].row) * cols + players_[j].col] = 0;
}

// ------------------------------------------------------------------- state

json LbfEnv::state() const {
  json s = json::object();
  s["env"] = "lbf";
  s["params"] = config_.to_json();
  s["current_step"] = current_step_;
  s["food_spawned"] = static_cast<double>(food_spawned_);
  json players = json::array();
  for (const Player& p : players_)
    players.push_back(json{{"position", json::array({p.row, p.col})}, {"level", p.level}, {"score", p.score}});
  s["players"] = std::move(players);
  json field = json::array();
  for (int r = 0; r < config_.rows; ++r) {
    json row = json::array();
    for (int c = 0; c < config_.cols; ++c) row.push_back(field_[static_cast<std::size_t>(r) * config_.cols + c]);
    field.push_back(std::move(row));
  }
  s["field"] = std::move(field);
  return s;
}

void LbfEnv::set_state(const json& s) {
  const std::string ctx = "lbf state: ";
  if (!s.is_object()) throw Error(ctx + "must be an object, got " + std::string(s.type_name()));
  for (auto it = s.begin(); it != s.end(); ++it) {
    bool known = false;
    for (const char* k : kStateKeys) known = known || it.key() == k;
    if (!known)
      throw Error(ctx + "unknown key " + quoted(it.key()) +
                  " (known: env, params, current_step, food_spawned, players, field)");
  }
  for (const char* k : kStateKeys)
    if (!s.contains(k)) throw Error(ctx + "missing field " + quoted(k));
  if (!s["env"].is_string() || s["env"].get<std::string>() != "lbf")
    throw Error(ctx + "\"env\" must be \"lbf\", got " + s["env"].dump());
  check_state_params(ctx, config_.to_json(), LbfConfig::from_json(s["params"]).to_json());
  const int n = config_.players, rows = config_.rows, cols = config_.cols;
  const int current_step =
      int_field(s["current_step"], ctx, "current_step", 0, std::numeric_limits<int>::max(), "a non-negative integer");
  const int food_spawned =
      int_field(s["food_spawned"], ctx, "food_spawned", 0, std::numeric_limits<int>::max(), "a non-negative integer");

  const json& jp = s["players"];
  if (!jp.is_array() || static_cast<int>(jp.size()) != n)
    throw Error(ctx + "\"players\" must be a list of " + std::to_string(n) + " players, got " +
                (jp.is_array() ? std::to_string(jp.size()) + " entries" : jp.dump()));
  std::vector<Player> players(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const json& p = jp[static_cast<std::size_t>(i)];
    const std::string name = "players[" + std::to_string(i) + "]";
    if (!p.is_object()) throw Error(ctx + quoted(name) + " must be an object, got " + p.dump());
    for (auto it = p.begin(); it != p.end(); ++it)
      if (it.key() != "position" && it.key() != "level" && it.key() != "score")
        throw Error(ctx + "unknown key " + quoted(name + "." + it.key()) + " (known: position, level, score)");
    for (const char* k : {"position", "level", "score"})
      if (!p.contains(k)) throw Error(ctx + "missing field " + quoted(name + "." + k));
    const json& pos = p["position"];
    long long pr = 0, pc = 0;
    if (!pos.is_array() || pos.size() != 2 || !integer_value(pos[0], pr) || !integer_value(pos[1], pc))
      throw Error(ctx + quoted(name + ".position") + " must be [row, col] integers, got " + pos.dump());
    if (pr < 0 || pr >= rows || pc < 0 || pc >= cols)
      throw Error(ctx + quoted(name + ".position") + " " + pos.dump() + " is off the " + std::to_string(rows) +
                  "x" + std::to_string(cols) + " field");
    players[i].row = static_cast<int>(pr);
    players[i].col = static_cast<int>(pc);
    players[i].level = int_field(p["level"], ctx, name + ".level", 1, kMaxLevel, "a positive integer");
    players[i].score = number_field(p["score"], ctx, name + ".score");
  }

  const json& jf = s["field"];
  if (!jf.is_array() || static_cast<int>(jf.size()) != rows)
    throw Error(ctx + "\"field\" must be " + std::to_string(rows) + " rows of " + std::to_string(cols) +
                " cells, got " + (jf.is_array() ? std::to_string(jf.size()) + " rows" : jf.dump()));
  std::vector<int> field(static_cast<std::size_t>(rows) * cols, 0);
  bool any_food = false;
  for (int r = 0; r < rows; ++r) {
    const json& row = jf[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<int>(row.size()) != cols)
      throw Error(ctx + "\"field[" + std::to_string(r) + "]\" must be a list of " + std::to_string(cols) +
                  " cells, got " + (row.is_array() ? std::to_string(row.size()) + " cells" : row.dump()));
    for (int c = 0; c < cols; ++c) {
      const int v = int_field(row[static_cast<std::size_t>(c)], ctx,
                              "field[" + std::to_string(r) + "][" + std::to_string(c) + "]", 0, kMaxLevel,
                              "a non-negative integer (food level)");
      field[static_cast<std::size_t>(r) * cols + c] = v;
      any_food = any_food || v > 0;
    }
  }
  if (config_.normalize_reward && any_food && food_spawned == 0)
    throw Error(ctx + "\"food_spawned\" must be positive while food is on the field (rewards are divided by it), got 0");

  // Commit.
  players_ = std::move(players);
  field_ = std::move(field);
  current_step_ = current_step;
  food_spawned_ = food_spawned;
  std::fill(has_position_.begin(), has_position_.end(), 1);
  rebuild_foods();
  float* rew = rewards_mut();
  for (int i = 0; i < n; ++i) rew[i] = 0.0f;
  set_done(false);
  set_truncated(false);
  write_observations();
}

}  // namespace seac::sim
