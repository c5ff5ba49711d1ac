// Exact port of upstream rware v2 (rware/warehouse.py, Warehouse); see rware.h.
//
// Collision resolution. Upstream builds a networkx DiGraph with one edge per
// agent (start cell -> requested cell, a self-loop for an agent that stays) in
// agent order and resolves every weakly connected component on its own:
//   * a component with a cycle commits the agents on the cycle, except a
//     two-agent swap, which commits nobody;
//   * otherwise the component is a tree directed at one free cell (its sink)
//     and the agents on `dag_longest_path` move.
// Every agent has out-degree <= 1, so each component has at most one cycle and
// a cycle-free component has exactly one sink; `dag_longest_path` then walks
// back from the sink, at each node taking the first predecessor (in the
// predecessor order of the component's copied subgraph) whose longest incoming
// path is maximal. That predecessor order is G's node insertion order, except
// when the component has fewer than half of G's nodes: networkx's filtered
// views then iterate the component's node *set*, whose order is CPython's set
// table order for tuple keys. `tie_break` reproduces both (it only runs when
// two predecessors tie).
#include "sim/grid/rware.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace seac::sim {
namespace {

using nlohmann::json;

constexpr int kNumActions = 5;
constexpr std::int64_t kMaxCells = std::int64_t{1} << 22;
constexpr const char* kDirNames[4] = {"up", "down", "left", "right"};
constexpr const char* kLayerNames[7] = {"shelves", "requests", "agents", "agent_direction",
                                        "agent_load", "goals", "accessible"};

std::string where(const std::string& field) { return "rware params: " + field; }

int get_int(const std::string& field, const json& v, const std::string& ctx) {
  if (!v.is_number_integer())
    throw Error(ctx + field + " must be an integer, got " + v.dump());
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
      throw Error(ctx + field + " is out of range: " + v.dump());
    return static_cast<int>(u);
  }
  const auto s = v.get<std::int64_t>();
  if (s < std::numeric_limits<int>::min() || s > std::numeric_limits<int>::max())
    throw Error(ctx + field + " is out of range: " + v.dump());
  return static_cast<int>(s);
}

bool get_bool(const std::string& field, const json& v, const std::string& ctx) {
  if (!v.is_boolean()) throw Error(ctx + field + " must be true or false, got " + v.dump());
  return v.get<bool>();
}

const char* reward_name(RwareReward r) {
  switch (r) {
    case RwareReward::kGlobal: return "global";
    case RwareReward::kIndividual: return "individual";
    case RwareReward::kTwoStage: return "two_stage";
  }
  return "individual";
}

const char* obs_name(RwareObs o) {
  switch (o) {
    case RwareObs::kDict: return "dict";
    case RwareObs::kFlattened: return "flattened";
    case RwareObs::kImage: return "image";
    case RwareObs::kImageDict: return "image_dict";
  }
  return "flattened";
}

// Python's str.isspace() for the ASCII range (what str.strip() removes).
bool py_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f' ||
         (c >= '\x1c' && c <= '\x1f');
}

struct Layout {
  int rows = 0, cols = 0;
  std::vector<unsigned char> highways;      // rows * cols
  std::vector<std::pair<int, int>> goals;   // (x, y)
};

// Warehouse._make_layout_from_params / _make_layout_from_str.
Layout make_layout(const RwareConfig& c) {
  Layout l;
  if (!c.layout || c.layout->empty()) {  // upstream: `if not layout`
    if (c.shelf_columns < 1) throw Error(where("shelf_columns must be >= 1, got ") + std::to_string(c.shelf_columns));
    if (c.shelf_columns % 2 != 1)
      throw Error(where("shelf_columns must be odd, got ") + std::to_string(c.shelf_columns));
    if (c.column_height < 1) throw Error(where("column_height must be >= 1, got ") + std::to_string(c.column_height));
    if (c.shelf_rows < 1) throw Error(where("shelf_rows must be >= 1, got ") + std::to_string(c.shelf_rows));
    const std::int64_t rows = (static_cast<std::int64_t>(c.column_height) + 1) * c.shelf_rows + 2;
    const std::int64_t cols = 3 * static_cast<std::int64_t>(c.shelf_columns) + 1;
    if (rows * cols > kMaxCells)
      throw Error(where("grid of ") + std::to_string(rows) + " x " + std::to_string(cols) + " cells is too large");
    l.rows = static_cast<int>(rows);
    l.cols = static_cast<int>(cols);
    l.goals = {{l.cols / 2 - 1, l.rows - 1}, {l.cols / 2, l.rows - 1}};
    l.highways.assign(static_cast<std::size_t>(rows * cols), 0);
    const int h1 = c.column_height + 1;
    for (int y = 0; y < l.rows; ++y) {
      for (int x = 0; x < l.cols; ++x) {
        const bool vertical = x % 3 == 0;
        const bool horizontal = y % h1 == 0;
        const bool delivery = y == l.rows - 1;
        const bool queue = y > l.rows - (c.column_height + 3) && (x == l.cols / 2 - 1 || x == l.cols / 2);
        l.highways[static_cast<std::size_t>(y) * l.cols + x] = (vertical || horizontal || delivery || queue) ? 1 : 0;
      }
    }
    return l;
  }
  // strip(), then drop spaces, then one row per line.
  const std::string& raw = *c.layout;
  std::size_t b = 0, e = raw.size();
  while (b < e && py_space(raw[b])) ++b;
  while (e > b && py_space(raw[e - 1])) --e;
  std::string s;
  for (std::size_t i = b; i < e; ++i)
    if (raw[i] != ' ') s.push_back(raw[i]);
  std::vector<std::string> lines(1);
  for (char ch : s) {
    if (ch == '\n') lines.emplace_back();
    else lines.back().push_back(ch);
  }
  const std::size_t width = lines[0].size();
  for (std::size_t y = 0; y < lines.size(); ++y)
    if (lines[y].size() != width)
      throw Error(where("layout must be rectangular: row ") + std::to_string(y) + " has " +
                  std::to_string(lines[y].size()) + " cells, row 0 has " + std::to_string(width));
  if (static_cast<std::int64_t>(width) * static_cast<std::int64_t>(lines.size()) > kMaxCells)
    throw Error(where("layout is too large"));
  l.rows = static_cast<int>(lines.size());
  l.cols = static_cast<int>(width);
  l.highways.assign(static_cast<std::size_t>(l.rows) * l.cols, 0);
  for (int y = 0; y < l.rows; ++y) {
    for (int x = 0; x < l.cols; ++x) {
      const char ch = lines[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)];
      const char lc = (ch >= 'A' && ch <= 'Z') ? static_cast<char>(ch - 'A' + 'a') : ch;
      if (lc == 'g') {
        l.goals.emplace_back(x, y);
        l.highways[static_cast<std::size_t>(y) * l.cols + x] = 1;
      } else if (lc == '.') {
        l.highways[static_cast<std::size_t>(y) * l.cols + x] = 1;
      } else if (lc != 'x') {
        std::string shown = (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7f)
                                ? "\\x" + std::to_string(static_cast<unsigned char>(ch))
                                : std::string(1, ch);
        throw Error(where("layout has invalid character '") + shown + "' at row " + std::to_string(y) +
                    ", column " + std::to_string(x) + " (allowed: x X . g G, spaces)");
      }
    }
  }
  if (l.goals.empty()) throw Error(where("layout needs at least one goal ('g'), got none"));
  return l;
}

// ---- CPython emulation for networkx's node-set order -----------------------

// hash((x, y)) for small non-negative ints (CPython >= 3.8 tuplehash, 64-bit).
std::uint64_t py_pair_hash(std::uint64_t a, std::uint64_t b) {
  constexpr std::uint64_t p1 = 11400714785074694791ULL;
  constexpr std::uint64_t p2 = 14029467366897019727ULL;
  constexpr std::uint64_t p5 = 2870177450012600261ULL;
  std::uint64_t acc = p5;
  for (std::uint64_t lane : {a, b}) {
    acc += lane * p2;
    acc = (acc << 31) | (acc >> 33);
    acc *= p1;
  }
  acc += 2ULL ^ (p5 ^ 3527539ULL);
  if (acc == ~0ULL) return 1546275796ULL;
  return acc;
}

// A CPython set (setobject.c: open addressing, 9 linear probes, perturbed
// probing, growth to > 4 * used when fill * 5 >= mask * 3) holding int keys
// with given hashes, built only by insertion of distinct keys. Works in
// caller-provided buffers of `cap` slots (no allocation).
class PySetSim {
 public:
  PySetSim(int* key, std::uint64_t* hash, int* tmp_key, std::uint64_t* tmp_hash)
      : key_(key), hash_(hash), tmp_key_(tmp_key), tmp_hash_(tmp_hash) {
    for (std::size_t i = 0; i < 8; ++i) key_[i] = -1;
  }
  void add(int k, std::uint64_t h) {
    std::size_t i = static_cast<std::size_t>(h) & mask_;
    std::size_t perturb = static_cast<std::size_t>(h);
    while (true) {
      std::size_t probes = (i + kLinearProbes <= mask_) ? kLinearProbes : 0;
      std::size_t e = i;
      while (true) {
        if (key_[e] < 0) {
          key_[e] = k;
          hash_[e] = h;
          ++fill_;
          if (fill_ * 5 >= mask_ * 3) resize(fill_ > 50000 ? fill_ * 2 : fill_ * 4);
          return;
        }
        ++e;
        if (probes-- == 0) break;
      }
      perturb >>= 5;
      i = (i * 5 + 1 + perturb) & mask_;
    }
  }
  std::size_t slots() const { return mask_ + 1; }
  int at(std::size_t slot) const { return key_[slot]; }

  // Table slots needed for `n` insertions.
  static std::size_t capacity_for(std::size_t n) {
    std::size_t mask = 7, fill = 0;
    for (std::size_t k = 0; k < n; ++k) {
      ++fill;
      if (fill * 5 >= mask * 3) {
        const std::size_t minused = fill > 50000 ? fill * 2 : fill * 4;
        std::size_t size = 8;
        while (size <= minused) size <<= 1;
        mask = size - 1;
      }
    }
    return mask + 1;
  }

 private:
  static constexpr std::size_t kLinearProbes = 9;
  void resize(std::size_t minused) {
    std::size_t size = 8;
    while (size <= minused) size <<= 1;
    const std::size_t old = mask_ + 1;
    for (std::size_t i = 0; i < old; ++i) {
      tmp_key_[i] = key_[i];
      tmp_hash_[i] = hash_[i];
    }
    mask_ = size - 1;
    for (std::size_t i = 0; i < size; ++i) key_[i] = -1;
    for (std::size_t j = 0; j < old; ++j)
      if (tmp_key_[j] >= 0) insert_clean(tmp_key_[j], tmp_hash_[j]);
  }
  void insert_clean(int k, std::uint64_t h) {
    std::size_t i = static_cast<std::size_t>(h) & mask_;
    std::size_t perturb = static_cast<std::size_t>(h);
    while (true) {
      if (key_[i] < 0) break;
      if (i + kLinearProbes <= mask_) {
        bool found = false;
        for (std::size_t j = 1; j <= kLinearProbes; ++j) {
          if (key_[i + j] < 0) {
            i += j;
            found = true;
            break;
          }
        }
        if (found) break;
      }
      perturb >>= 5;
      i = (i * 5 + 1 + perturb) & mask_;
    }
    key_[i] = k;
    hash_[i] = h;
  }

  int* key_;
  std::uint64_t* hash_;
  int* tmp_key_;
  std::uint64_t* tmp_hash_;
  std::size_t mask_ = 7;
  std::size_t fill_ = 0;
};

}  // namespace

// =============================================================== config

RwareConfig RwareConfig::from_json(const json& p) {
  if (!p.is_object()) throw Error("rware params: expected a JSON object, got " + p.dump());
  const std::string ctx = "rware params: ";
  RwareConfig c;
  for (auto it = p.begin(); it != p.end(); ++it) {
    const std::string& k = it.key();
    const json& v = it.value();
    if (k == "shelf_columns") c.shelf_columns = get_int(k, v, ctx);
    else if (k == "column_height") c.column_height = get_int(k, v, ctx);
    else if (k == "shelf_rows") c.shelf_rows = get_int(k, v, ctx);
    else if (k == "n_agents") c.n_agents = get_int(k, v, ctx);
    else if (k == "msg_bits") c.msg_bits = get_int(k, v, ctx);
    else if (k == "sensor_range") c.sensor_range = get_int(k, v, ctx);
    else if (k == "request_queue_size") c.request_queue_size = get_int(k, v, ctx);
    else if (k == "max_inactivity_steps") {
      if (v.is_null()) c.max_inactivity_steps.reset();
      else c.max_inactivity_steps = get_int(k, v, ctx);
    } else if (k == "max_steps") {
      if (v.is_null()) c.max_steps.reset();
      else c.max_steps = get_int(k, v, ctx);
    } else if (k == "reward_type") {
      if (!v.is_string()) throw Error(ctx + "reward_type must be a string, got " + v.dump());
      const std::string s = v.get<std::string>();
      if (s == "global") c.reward_type = RwareReward::kGlobal;
      else if (s == "individual") c.reward_type = RwareReward::kIndividual;
      else if (s == "two_stage") c.reward_type = RwareReward::kTwoStage;
      else throw Error(ctx + "reward_type must be global, individual or two_stage, got " + v.dump());
    } else if (k == "layout") {
      if (v.is_null()) c.layout.reset();
      else if (v.is_string()) c.layout = v.get<std::string>();
      else throw Error(ctx + "layout must be null or a string, got " + v.dump());
    } else if (k == "observation_type") {
      if (!v.is_string()) throw Error(ctx + "observation_type must be a string, got " + v.dump());
      const std::string s = v.get<std::string>();
      if (s == "flattened") c.observation_type = RwareObs::kFlattened;
      else if (s == "dict") c.observation_type = RwareObs::kDict;
      else if (s == "image") c.observation_type = RwareObs::kImage;
      else if (s == "image_dict") c.observation_type = RwareObs::kImageDict;
      else throw Error(ctx + "observation_type must be flattened, dict, image or image_dict, got " + v.dump());
    } else if (k == "image_observation_layers") {
      if (!v.is_array()) throw Error(ctx + "image_observation_layers must be a list, got " + v.dump());
      c.image_observation_layers.clear();
      for (const json& e : v) {
        int found = -1;
        if (e.is_string())
          for (int li = 0; li < 7; ++li)
            if (e.get<std::string>() == kLayerNames[li]) found = li;
        if (found < 0)
          throw Error(ctx + "image_observation_layers has unknown layer " + e.dump() +
                      " (known: shelves, requests, agents, agent_direction, agent_load, goals, accessible)");
        c.image_observation_layers.push_back(static_cast<RwareLayer>(found));
      }
    } else if (k == "image_observation_directional") {
      c.image_observation_directional = get_bool(k, v, ctx);
    } else if (k == "normalised_coordinates") {
      c.normalised_coordinates = get_bool(k, v, ctx);
    } else {
      throw Error(ctx + "unknown key \"" + k + "\"");
    }
  }
  c.validate();
  return c;
}

json RwareConfig::to_json() const {
  json j;
  j["shelf_columns"] = shelf_columns;
  j["column_height"] = column_height;
  j["shelf_rows"] = shelf_rows;
  j["n_agents"] = n_agents;
  j["msg_bits"] = msg_bits;
  j["sensor_range"] = sensor_range;
  j["request_queue_size"] = request_queue_size;
  j["max_inactivity_steps"] = max_inactivity_steps ? json(*max_inactivity_steps) : json(nullptr);
  j["max_steps"] = max_steps ? json(*max_steps) : json(nullptr);
  j["reward_type"] = reward_name(reward_type);
  j["layout"] = layout ? json(*layout) : json(nullptr);
  j["observation_type"] = obs_name(observation_type);
  json layers = json::array();
  for (RwareLayer l : image_observation_layers) layers.push_back(kLayerNames[static_cast<int>(l)]);
  j["image_observation_layers"] = std::move(layers);
  j["image_observation_directional"] = image_observation_directional;
  j["normalised_coordinates"] = normalised_coordinates;
  return j;
}

void RwareConfig::validate() const {
  if (n_agents < 1) throw Error(where("n_agents must be >= 1, got ") + std::to_string(n_agents));
  if (msg_bits < 0 || msg_bits > 64) throw Error(where("msg_bits must be in 0..64, got ") + std::to_string(msg_bits));
  if (sensor_range < 0 || sensor_range > 64)
    throw Error(where("sensor_range must be in 0..64, got ") + std::to_string(sensor_range));
  if (request_queue_size < 0)
    throw Error(where("request_queue_size must be >= 0, got ") + std::to_string(request_queue_size));
  if (max_inactivity_steps && *max_inactivity_steps < 0)
    throw Error(where("max_inactivity_steps must be null or >= 0, got ") + std::to_string(*max_inactivity_steps));
  if (max_steps && *max_steps < 0)
    throw Error(where("max_steps must be null or >= 0, got ") + std::to_string(*max_steps));
  if (image_observation_layers.empty()) throw Error(where("image_observation_layers must not be empty"));
  for (RwareLayer l : image_observation_layers)
    if (static_cast<int>(l) < 0 || static_cast<int>(l) > 6)
      throw Error(where("image_observation_layers has an invalid layer ") + std::to_string(static_cast<int>(l)));
  const Layout l = make_layout(*this);
  const std::int64_t cells = static_cast<std::int64_t>(l.rows) * l.cols;
  std::int64_t shelves = 0;
  for (unsigned char h : l.highways) shelves += h ? 0 : 1;
  if (n_agents > cells)
    throw Error(where("n_agents must be at most the ") + std::to_string(cells) + " grid cells, got " +
                std::to_string(n_agents));
  if (request_queue_size > shelves)
    throw Error(where("request_queue_size must be at most the ") + std::to_string(shelves) +
                " shelves, got " + std::to_string(request_queue_size));
}

// =============================================================== env

RwareEnv::RwareEnv(RwareConfig config) : config_(std::move(config)) {
  config_.validate();
  build_layout();
  const int n = config_.n_agents;
  const int s = config_.sensor_range;
  window_ = 2 * s + 1;
  const int locations = window_ * window_;
  const float inf = std::numeric_limits<float>::infinity();

  BoxSpace space;
  const int nl = static_cast<int>(config_.image_observation_layers.size());
  auto image_bounds = [&](BoxSpace& b) {
    for (RwareLayer l : config_.image_observation_layers) {
      const float hi = l == RwareLayer::kAgentDirection ? 4.0f : 1.0f;
      for (int k = 0; k < locations; ++k) {
        b.low.push_back(0.0f);
        b.high.push_back(hi);
      }
    }
  };
  switch (config_.observation_type) {
    case RwareObs::kFlattened: {
      const int size = 8 + locations * (7 + config_.msg_bits);
      space.low.assign(static_cast<std::size_t>(size), -inf);
      space.high.assign(static_cast<std::size_t>(size), inf);
      break;
    }
    case RwareObs::kDict: {
      // gymnasium.spaces.flatten_space of the Dict space: the location Box,
      // then MultiBinary / one-hot Discrete entries in [0, 1].
      const int size = 8 + locations * (7 + config_.msg_bits);
      space.low.assign(static_cast<std::size_t>(size), 0.0f);
      space.high.assign(static_cast<std::size_t>(size), 1.0f);
      if (!config_.normalised_coordinates) {
        const float hi = static_cast<float>(std::max(rows_, cols_));
        space.high[0] = hi;
        space.high[1] = hi;
      }
      break;
    }
    case RwareObs::kImage:
      image_bounds(space);
      break;
    case RwareObs::kImageDict:
      for (int k = 0; k < 6; ++k) {
        space.low.push_back(-inf);
        space.high.push_back(inf);
      }
      image_bounds(space);
      break;
  }
  ActionSpace actions;
  actions.nvec.push_back(kNumActions);
  for (int b = 0; b < config_.msg_bits; ++b) actions.nvec.push_back(2);
  init_buffers(n, std::move(space), std::move(actions));

  const std::size_t cells = static_cast<std::size_t>(rows_) * cols_;
  agents_.assign(static_cast<std::size_t>(n), Agent{});
  for (Agent& a : agents_) a.message.assign(static_cast<std::size_t>(config_.msg_bits), 0);
  shelves_.assign(static_cast<std::size_t>(n_shelves_), Shelf{});
  request_queue_.assign(static_cast<std::size_t>(config_.request_queue_size), 0);
  agent_grid_.assign(cells, 0);
  shelf_grid_.assign(cells, 0);
  requested_.assign(static_cast<std::size_t>(n_shelves_), 0);
  carrier_.assign(static_cast<std::size_t>(n_shelves_), -1);

  const auto un = static_cast<std::size_t>(n);
  for (auto* v : {&req_action_, &start_, &target_, &next_, &walk_state_, &comp_, &path_pos_, &depth_,
                  &height_, &path_, &order_})
    v->assign(un, 0);
  bucket_.assign(un + 2, 0);
  committed_.assign(un, 0);
  comp_kind_.assign(un, 0);
  comp_cell_.assign(un, 0);
  comp_size_.assign(un, 0);
  best_pred_.assign(2 * un, -1);
  best_height_.assign(2 * un, -1);
  best_tie_.assign(2 * un, 0);
  sink_stamp_.assign(cells, 0);
  sink_comp_.assign(cells, 0);
  ins_order_.assign(cells, 0);
  ins_stamp_.assign(cells, 0);
  node_rank_.assign(cells, 0);
  bfs_.assign(2 * un + 1, 0);
  node_order_.assign(2 * un + 1, 0);
  const std::size_t cap = PySetSim::capacity_for(2 * un + 1);
  tbl_key_.assign(cap, -1);
  tbl_key2_.assign(cap, -1);
  tbl_tmp_.assign(cap, -1);
  tbl_hash_.assign(cap, 0);
  tbl_hash2_.assign(cap, 0);
  tbl_tmp_hash_.assign(cap, 0);
  if (config_.observation_type == RwareObs::kImage || config_.observation_type == RwareObs::kImageDict)
    img_layers_.assign(static_cast<std::size_t>(nl) * (rows_ + 2 * s) * (cols_ + 2 * s), 0.0f);
  shelf_perm_.assign(static_cast<std::size_t>(n_shelves_), 0);
  cell_perm_.assign(cells, 0);

  reset();
}

void RwareEnv::build_layout() {
  Layout l = make_layout(config_);
  rows_ = l.rows;
  cols_ = l.cols;
  highways_ = std::move(l.highways);
  goals_ = std::move(l.goals);
  n_shelves_ = 0;
  shelf_home_.clear();
  for (int cell = 0; cell < rows_ * cols_; ++cell)
    if (!highways_[static_cast<std::size_t>(cell)]) shelf_home_.push_back(cell);
  n_shelves_ = static_cast<int>(shelf_home_.size());
}

void RwareEnv::seed(std::uint64_t s) { rng_.reseed(s); }

void RwareEnv::reset() {
  const int n = num_agents();
  cur_steps_ = 0;
  cur_inactive_steps_ = 0;
  for (int k = 0; k < n_shelves_; ++k) {
    const int cell = shelf_home_[static_cast<std::size_t>(k)];
    shelves_[static_cast<std::size_t>(k)] = Shelf{cell % cols_, cell / cols_};
  }
  // Agent cells: drawn without replacement over the whole grid.
  const int cells = rows_ * cols_;
  for (int k = 0; k < cells; ++k) cell_perm_[static_cast<std::size_t>(k)] = k;
  for (int i = 0; i < n; ++i) {
    const int j = i + static_cast<int>(rng_.below(static_cast<std::uint64_t>(cells - i)));
    std::swap(cell_perm_[static_cast<std::size_t>(i)], cell_perm_[static_cast<std::size_t>(j)]);
  }
  for (int i = 0; i < n; ++i) {
    Agent& a = agents_[static_cast<std::size_t>(i)];
    const int cell = cell_perm_[static_cast<std::size_t>(i)];
    a.x = cell % cols_;
    a.y = cell / cols_;
    a.carrying_shelf = -1;
    a.has_delivered = false;
    std::fill(a.message.begin(), a.message.end(), 0);
  }
  for (int i = 0; i < n; ++i) agents_[static_cast<std::size_t>(i)].dir = static_cast<int>(rng_.below(4));
  // Requests: drawn without replacement from the shelves.
  for (int k = 0; k < n_shelves_; ++k) shelf_perm_[static_cast<std::size_t>(k)] = k;
  const int q = config_.request_queue_size;
  for (int i = 0; i < q; ++i) {
    const int j = i + static_cast<int>(rng_.below(static_cast<std::uint64_t>(n_shelves_ - i)));
    std::swap(shelf_perm_[static_cast<std::size_t>(i)], shelf_perm_[static_cast<std::size_t>(j)]);
    request_queue_[static_cast<std::size_t>(i)] = shelf_perm_[static_cast<std::size_t>(i)];
  }
  recalc_grid();
  float* r = rewards_mut();
  for (int i = 0; i < n; ++i) r[i] = 0.0f;
  set_done(false);
  set_truncated(false);
  write_observations();
}

void RwareEnv::recalc_grid() {
  std::fill(agent_grid_.begin(), agent_grid_.end(), 0);
  std::fill(shelf_grid_.begin(), shelf_grid_.end(), 0);
  std::fill(requested_.begin(), requested_.end(), 0);
  std::fill(carrier_.begin(), carrier_.end(), -1);
  for (int k = 0; k < n_shelves_; ++k) {
    const Shelf& s = shelves_[static_cast<std::size_t>(k)];
    shelf_grid_[static_cast<std::size_t>(s.y) * cols_ + s.x] = k + 1;
  }
  for (int i = 0; i < num_agents(); ++i) {
    const Agent& a = agents_[static_cast<std::size_t>(i)];
    agent_grid_[static_cast<std::size_t>(a.y) * cols_ + a.x] = i + 1;
    if (a.carrying_shelf >= 0) carrier_[static_cast<std::size_t>(a.carrying_shelf)] = i;
  }
  for (int id : request_queue_) requested_[static_cast<std::size_t>(id)] = 1;
}

// ------------------------------------------------------------------ step

void RwareEnv::step_discrete(const int* actions) {
  const int n = num_agents();
  const int dims = 1 + config_.msg_bits;
  for (int i = 0; i < n; ++i) {
    const int a = actions[i * dims];
    if (a < 0 || a >= kNumActions)
      throw Error("rware: action of agent " + std::to_string(i) + " is out of range: " + std::to_string(a) +
                  " (valid 0..4)");
    for (int b = 1; b < dims; ++b) {
      const int bit = actions[i * dims + b];
      if (bit != 0 && bit != 1)
        throw Error("rware: message bit " + std::to_string(b - 1) + " of agent " + std::to_string(i) +
                    " must be 0 or 1, got " + std::to_string(bit));
    }
  }
  for (int i = 0; i < n; ++i) {
    Agent& ag = agents_[static_cast<std::size_t>(i)];
    req_action_[static_cast<std::size_t>(i)] = actions[i * dims];
    for (int b = 1; b < dims; ++b) ag.message[static_cast<std::size_t>(b - 1)] = actions[i * dims + b];
  }

  // Requested cells; a carrier facing a standing shelf stays (NOOP).
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const Agent& ag = agents_[ui];
    const int s = ag.y * cols_ + ag.x;
    int t = s;
    if (req_action_[ui] == kForward) {
      switch (ag.dir) {
        case kUp: t = (ag.y > 0 ? ag.y - 1 : 0) * cols_ + ag.x; break;
        case kDown: t = (ag.y < rows_ - 1 ? ag.y + 1 : rows_ - 1) * cols_ + ag.x; break;
        case kLeftDir: t = ag.y * cols_ + (ag.x > 0 ? ag.x - 1 : 0); break;
        default: t = ag.y * cols_ + (ag.x < cols_ - 1 ? ag.x + 1 : cols_ - 1); break;
      }
    }
    if (ag.carrying_shelf >= 0 && t != s && shelf_grid_[static_cast<std::size_t>(t)] != 0) {
      const int other = agent_grid_[static_cast<std::size_t>(t)];
      if (!(other != 0 && agents_[static_cast<std::size_t>(other - 1)].carrying_shelf >= 0)) {
        req_action_[ui] = kNoop;
        t = s;
      }
    }
    start_[ui] = s;
    target_[ui] = t;
  }

  resolve_moves();

  float* rewards = rewards_mut();
  for (int i = 0; i < n; ++i) rewards[i] = 0.0f;
  // Execute. The shelf under a toggling agent cannot change this step (it
  // stays, so nobody enters its cell), so the grids are updated afterwards.
  int movers = 0;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    Agent& ag = agents_[ui];
    const int act = req_action_[ui];
    if (act == kForward) {
      const int t = target_[ui];
      ag.x = t % cols_;
      ag.y = t / cols_;
      if (ag.carrying_shelf >= 0) shelves_[static_cast<std::size_t>(ag.carrying_shelf)] = Shelf{ag.x, ag.y};
      if (t != start_[ui]) order_[static_cast<std::size_t>(movers++)] = i;
    } else if (act == kLeft) {
      // UP -> LEFT -> DOWN -> RIGHT -> UP (upstream's wrap list, backwards)
      static constexpr int left_of[4] = {kLeftDir, kRightDir, kDown, kUp};
      ag.dir = left_of[ag.dir];
    } else if (act == kRight) {
      static constexpr int right_of[4] = {kRightDir, kLeftDir, kUp, kDown};
      ag.dir = right_of[ag.dir];
    } else if (act == kToggleLoad) {
      const int s = start_[ui];
      if (ag.carrying_shelf < 0) {
        const int sid = shelf_grid_[static_cast<std::size_t>(s)];
        if (sid) {
          ag.carrying_shelf = sid - 1;
          carrier_[static_cast<std::size_t>(sid - 1)] = i;
        }
      } else if (!highways_[static_cast<std::size_t>(s)]) {
        carrier_[static_cast<std::size_t>(ag.carrying_shelf)] = -1;
        ag.carrying_shelf = -1;
        if (ag.has_delivered && config_.reward_type == RwareReward::kTwoStage) rewards[i] += 0.5f;
        ag.has_delivered = false;
      }
    }
  }
  // _recalc_grid for the agents that moved (and their shelves).
  for (int k = 0; k < movers; ++k) {
    const auto ui = static_cast<std::size_t>(order_[static_cast<std::size_t>(k)]);
    agent_grid_[static_cast<std::size_t>(start_[ui])] = 0;
    if (agents_[ui].carrying_shelf >= 0) shelf_grid_[static_cast<std::size_t>(start_[ui])] = 0;
  }
  for (int k = 0; k < movers; ++k) {
    const int i = order_[static_cast<std::size_t>(k)];
    const auto ui = static_cast<std::size_t>(i);
    agent_grid_[static_cast<std::size_t>(target_[ui])] = i + 1;
    if (agents_[ui].carrying_shelf >= 0)
      shelf_grid_[static_cast<std::size_t>(target_[ui])] = agents_[ui].carrying_shelf + 1;
  }

  // Deliveries, in goal order.
  bool delivered = false;
  const int q = static_cast<int>(request_queue_.size());
  for (const auto& g : goals_) {
    const int cell = g.second * cols_ + g.first;
    const int sid = shelf_grid_[static_cast<std::size_t>(cell)];
    if (!sid || !requested_[static_cast<std::size_t>(sid - 1)]) continue;
    delivered = true;
    const int free_count = n_shelves_ - q;
    if (free_count > 0) {
      // Uniform over the shelves not in the queue, in id order.
      int pick = static_cast<int>(rng_.below(static_cast<std::uint64_t>(free_count)));
      int chosen = -1;
      for (int k = 0; k < n_shelves_; ++k) {
        if (requested_[static_cast<std::size_t>(k)]) continue;
        if (pick-- == 0) {
          chosen = k;
          break;
        }
      }
      for (int slot = 0; slot < q; ++slot) {
        if (request_queue_[static_cast<std::size_t>(slot)] == sid - 1) {
          request_queue_[static_cast<std::size_t>(slot)] = chosen;
          break;
        }
      }
      requested_[static_cast<std::size_t>(sid - 1)] = 0;
      requested_[static_cast<std::size_t>(chosen)] = 1;
    }
    // Upstream indexes rewards[agent_id - 1]: no agent on the goal (a
    // standing shelf) rewards the last agent, as Python's index -1 does.
    const int aid = agent_grid_[static_cast<std::size_t>(cell)];
    const int who = aid ? aid - 1 : n - 1;
    switch (config_.reward_type) {
      case RwareReward::kGlobal:
        for (int i = 0; i < n; ++i) rewards[i] += 1.0f;
        break;
      case RwareReward::kIndividual:
        rewards[who] += 1.0f;
        break;
      case RwareReward::kTwoStage:
        agents_[static_cast<std::size_t>(who)].has_delivered = true;
        rewards[who] += 0.5f;
        break;
    }
  }
  if (delivered) cur_inactive_steps_ = 0;
  else ++cur_inactive_steps_;
  ++cur_steps_;
  const bool inactive_end = config_.max_inactivity_steps && *config_.max_inactivity_steps != 0 &&
                            cur_inactive_steps_ >= *config_.max_inactivity_steps;
  const bool steps_end = config_.max_steps && *config_.max_steps != 0 && cur_steps_ >= *config_.max_steps;
  set_done(inactive_end || steps_end);
  set_truncated(false);
  write_observations();
}

int RwareEnv::node_cell(int node) const {
  const int n = num_agents();
  return node < n ? start_[static_cast<std::size_t>(node)] : comp_cell_[static_cast<std::size_t>(node - n)];
}

void RwareEnv::resolve_moves() {
  const int n = num_agents();
  if (stamp_ > std::numeric_limits<int>::max() - 2 * n - 8) {  // tie_break adds 2 per call
    stamp_ = 0;
    std::fill(sink_stamp_.begin(), sink_stamp_.end(), 0);
    std::fill(ins_stamp_.begin(), ins_stamp_.end(), 0);
    std::fill(node_rank_.begin(), node_rank_.end(), 0);
  }
  ++stamp_;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const int t = target_[ui];
    if (t == start_[ui]) next_[ui] = i;
    else next_[ui] = agent_grid_[static_cast<std::size_t>(t)] - 1;  // -1: a free cell (sink)
    walk_state_[ui] = 0;
    committed_[ui] = 0;
    best_pred_[ui] = -1;
    best_height_[ui] = -1;
    best_tie_[ui] = 0;
    height_[ui] = 0;
  }
  // Components: follow next pointers; a walk ends at a sink cell, a cycle or
  // an agent already classified. Sink components get depths (agents to sink).
  int ncomp = 0;
  for (int i = 0; i < n; ++i) {
    if (walk_state_[static_cast<std::size_t>(i)]) continue;
    int len = 0;
    int j = i;
    int comp = -1;
    int base = 0;
    bool sink = false;
    while (true) {
      const auto uj = static_cast<std::size_t>(j);
      walk_state_[uj] = 1;
      path_pos_[uj] = len;
      path_[static_cast<std::size_t>(len++)] = j;
      const int nx = next_[uj];
      if (nx < 0) {
        const auto cell = static_cast<std::size_t>(target_[uj]);
        if (sink_stamp_[cell] != stamp_) {
          sink_stamp_[cell] = stamp_;
          sink_comp_[cell] = ncomp;
          const auto uc = static_cast<std::size_t>(ncomp);
          comp_kind_[uc] = 0;
          comp_cell_[uc] = static_cast<int>(cell);
          comp_size_[uc] = 1;
          best_pred_[static_cast<std::size_t>(n + ncomp)] = -1;
          best_height_[static_cast<std::size_t>(n + ncomp)] = -1;
          best_tie_[static_cast<std::size_t>(n + ncomp)] = 0;
          ++ncomp;
        }
        comp = sink_comp_[cell];
        sink = true;
        base = 0;
        break;
      }
      const auto unx = static_cast<std::size_t>(nx);
      if (walk_state_[unx] == 1) {
        comp = ncomp++;
        const int from = path_pos_[unx];
        const int cycle_len = len - from;
        comp_kind_[static_cast<std::size_t>(comp)] = 1;
        comp_cell_[static_cast<std::size_t>(comp)] = cycle_len;
        comp_size_[static_cast<std::size_t>(comp)] = 0;
        if (cycle_len != 2)  // a two-agent swap is impossible: nobody moves
          for (int k = from; k < len; ++k) committed_[static_cast<std::size_t>(path_[static_cast<std::size_t>(k)])] = 1;
        break;
      }
      if (walk_state_[unx] == 2) {
        comp = comp_[unx];
        sink = comp_kind_[static_cast<std::size_t>(comp)] == 0;
        base = sink ? depth_[unx] : 0;
        break;
      }
      j = nx;
    }
    for (int k = len - 1; k >= 0; --k) {
      const auto ua = static_cast<std::size_t>(path_[static_cast<std::size_t>(k)]);
      walk_state_[ua] = 2;
      comp_[ua] = comp;
      ++comp_size_[static_cast<std::size_t>(comp)];
      if (sink) depth_[ua] = ++base;
    }
  }

  // Longest incoming paths (heights) of agents in sink components, deepest
  // first (counting sort on depth), and each node's best predecessor.
  std::fill(bucket_.begin(), bucket_.end(), 0);
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (comp_kind_[static_cast<std::size_t>(comp_[static_cast<std::size_t>(i)])] != 0) continue;
    ++bucket_[static_cast<std::size_t>(depth_[static_cast<std::size_t>(i)])];
    ++m;
  }
  if (m > 0) {
    // positions: deepest first
    int pos = 0;
    for (int d = n; d >= 1; --d) {
      const int c = bucket_[static_cast<std::size_t>(d)];
      bucket_[static_cast<std::size_t>(d)] = pos;
      pos += c;
    }
    for (int i = 0; i < n; ++i) {
      if (comp_kind_[static_cast<std::size_t>(comp_[static_cast<std::size_t>(i)])] != 0) continue;
      order_[static_cast<std::size_t>(bucket_[static_cast<std::size_t>(depth_[static_cast<std::size_t>(i)])]++)] = i;
    }
    for (int k = 0; k < m; ++k) {
      const int a = order_[static_cast<std::size_t>(k)];
      const auto ua = static_cast<std::size_t>(a);
      const int nx = next_[ua];
      const int v = nx < 0 ? n + comp_[ua] : nx;
      const auto uv = static_cast<std::size_t>(v);
      const int h = height_[ua];
      if (nx >= 0 && h + 1 > height_[uv]) height_[uv] = h + 1;
      if (h > best_height_[uv]) {
        best_height_[uv] = h;
        best_pred_[uv] = a;
        best_tie_[uv] = 0;
      } else if (h == best_height_[uv]) {
        best_tie_[uv] = 1;
      }
    }
    for (int c = 0; c < ncomp; ++c) {
      if (comp_kind_[static_cast<std::size_t>(c)] != 0) continue;
      int v = n + c;
      while (best_pred_[static_cast<std::size_t>(v)] >= 0) {
        const auto uv = static_cast<std::size_t>(v);
        const int p = best_tie_[uv] ? tie_break(c, v, best_height_[uv]) : best_pred_[uv];
        committed_[static_cast<std::size_t>(p)] = 1;
        v = p;
      }
    }
  }
  for (int i = 0; i < n; ++i)
    if (!committed_[static_cast<std::size_t>(i)]) req_action_[static_cast<std::size_t>(i)] = kNoop;
}

// The predecessor of `node` (in sink component `comp`) with longest incoming
// path `best_h` that networkx's dag_longest_path takes: the first in the
// predecessor order of `G.subgraph(component).copy()`.
int RwareEnv::tie_break(int comp, int node, int best_h) {
  const int n = num_agents();
  const int node_cell_id = node_cell(node);
  // G's node insertion order: start, then target, agent by agent.
  int gsize = 0;
  ++stamp_;
  const int ins = stamp_;
  auto insert = [&](int cell) {
    const auto uc = static_cast<std::size_t>(cell);
    if (ins_stamp_[uc] != ins) {
      ins_stamp_[uc] = ins;
      ins_order_[uc] = gsize++;
    }
  };
  for (int i = 0; i < n; ++i) {
    insert(start_[static_cast<std::size_t>(i)]);
    insert(target_[static_cast<std::size_t>(i)]);
  }
  auto is_candidate = [&](int a) {
    const auto ua = static_cast<std::size_t>(a);
    return target_[ua] == node_cell_id && start_[ua] != node_cell_id && height_[ua] == best_h &&
           comp_[ua] == comp;
  };
  const int m = comp_size_[static_cast<std::size_t>(comp)];
  if (2 * m >= gsize) {
    int best = -1;
    for (int a = 0; a < n; ++a)
      if (is_candidate(a) && (best < 0 || ins_order_[static_cast<std::size_t>(start_[static_cast<std::size_t>(a)])] <
                                              ins_order_[static_cast<std::size_t>(start_[static_cast<std::size_t>(best)])]))
        best = a;
    return best;
  }
  // Small component: order of the node set built from the BFS set of
  // weakly_connected_components (source: the component's first node in G).
  const int sink_cell = comp_cell_[static_cast<std::size_t>(comp)];
  int source = sink_cell;
  for (int a = 0; a < n; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    if (comp_[ua] == comp && ins_order_[static_cast<std::size_t>(start_[ua])] <
                                 ins_order_[static_cast<std::size_t>(source)])
      source = start_[ua];
  }
  ++stamp_;
  const int seen = stamp_;
  int count = 0;
  bfs_[static_cast<std::size_t>(count++)] = source;
  node_rank_[static_cast<std::size_t>(source)] = seen;
  for (int head = 0; head < count; ++head) {
    const int v = bfs_[static_cast<std::size_t>(head)];
    const int av = agent_grid_[static_cast<std::size_t>(v)];
    if (av) {  // successor
      const int w = target_[static_cast<std::size_t>(av - 1)];
      if (node_rank_[static_cast<std::size_t>(w)] != seen) {
        node_rank_[static_cast<std::size_t>(w)] = seen;
        bfs_[static_cast<std::size_t>(count++)] = w;
      }
    }
    for (int a = 0; a < n; ++a) {  // predecessors, in edge (agent) order
      const auto ua = static_cast<std::size_t>(a);
      if (target_[ua] != v || start_[ua] == v) continue;
      const int w = start_[ua];
      if (node_rank_[static_cast<std::size_t>(w)] != seen) {
        node_rank_[static_cast<std::size_t>(w)] = seen;
        bfs_[static_cast<std::size_t>(count++)] = w;
      }
    }
  }
  auto hash_of = [&](int cell) {
    return py_pair_hash(static_cast<std::uint64_t>(cell % cols_), static_cast<std::uint64_t>(cell / cols_));
  };
  PySetSim bfs_set(tbl_key_.data(), tbl_hash_.data(), tbl_tmp_.data(), tbl_tmp_hash_.data());
  for (int k = 0; k < count; ++k) bfs_set.add(bfs_[static_cast<std::size_t>(k)], hash_of(bfs_[static_cast<std::size_t>(k)]));
  PySetSim node_set(tbl_key2_.data(), tbl_hash2_.data(), tbl_tmp_.data(), tbl_tmp_hash_.data());
  for (std::size_t slot = 0; slot < bfs_set.slots(); ++slot) {
    const int cell = bfs_set.at(slot);
    if (cell >= 0) node_set.add(cell, hash_of(cell));
  }
  for (std::size_t slot = 0; slot < node_set.slots(); ++slot) {
    const int cell = node_set.at(slot);
    if (cell < 0) continue;
    const int a = agent_grid_[static_cast<std::size_t>(cell)] - 1;
    if (a >= 0 && is_candidate(a)) return a;
  }
  return best_pred_[static_cast<std::size_t>(node)];  // not reached
}

// ------------------------------------------------------------ observations

void RwareEnv::write_observations() {
  const int n = num_agents();
  if (config_.observation_type == RwareObs::kFlattened || config_.observation_type == RwareObs::kDict) {
    for (int i = 0; i < n; ++i) write_flat_obs(i, obs_mut(i));
    return;
  }
  build_image_layers();
  for (int i = 0; i < n; ++i) write_image_obs(i, obs_mut(i));
}

void RwareEnv::write_flat_obs(int i, float* o) const {
  const Agent& ag = agents_[static_cast<std::size_t>(i)];
  const int s = config_.sensor_range;
  const int msg = config_.msg_bits;
  if (config_.normalised_coordinates) {
    const double nx = static_cast<double>(ag.x) / static_cast<double>(cols_ - 1);
    const double ny = static_cast<double>(ag.y) / static_cast<double>(rows_ - 1);
    if (config_.observation_type == RwareObs::kDict) {
      // np.array([x, y], dtype=np.int32) truncates the normalised values.
      o[0] = std::isfinite(nx) ? static_cast<float>(static_cast<int>(nx)) : 0.0f;
      o[1] = std::isfinite(ny) ? static_cast<float>(static_cast<int>(ny)) : 0.0f;
    } else {
      o[0] = static_cast<float>(nx);
      o[1] = static_cast<float>(ny);
    }
  } else {
    o[0] = static_cast<float>(ag.x);
    o[1] = static_cast<float>(ag.y);
  }
  o[2] = ag.carrying_shelf >= 0 ? 1.0f : 0.0f;
  o[3] = o[4] = o[5] = o[6] = 0.0f;
  o[3 + ag.dir] = 1.0f;
  o[7] = highways_[static_cast<std::size_t>(ag.y) * cols_ + ag.x] ? 1.0f : 0.0f;
  float* w = o + 8;
  for (int y = ag.y - s; y <= ag.y + s; ++y) {
    const bool row_in = y >= 0 && y < rows_;
    for (int x = ag.x - s; x <= ag.x + s; ++x) {
      int aid = 0, sid = 0;
      if (row_in && x >= 0 && x < cols_) {
        const std::size_t cell = static_cast<std::size_t>(y) * cols_ + x;
        aid = agent_grid_[cell];
        sid = shelf_grid_[cell];
      }
      if (aid == 0) {
        w[0] = 0.0f;
        w[1] = 1.0f;
        w[2] = w[3] = w[4] = 0.0f;
        for (int b = 0; b < msg; ++b) w[5 + b] = 0.0f;
      } else {
        const Agent& other = agents_[static_cast<std::size_t>(aid - 1)];
        w[0] = 1.0f;
        w[1] = w[2] = w[3] = w[4] = 0.0f;
        w[1 + other.dir] = 1.0f;
        for (int b = 0; b < msg; ++b) w[5 + b] = static_cast<float>(other.message[static_cast<std::size_t>(b)]);
      }
      w += 5 + msg;
      if (sid == 0) {
        w[0] = 0.0f;
        w[1] = 0.0f;
      } else {
        w[0] = 1.0f;
        w[1] = requested_[static_cast<std::size_t>(sid - 1)] ? 1.0f : 0.0f;
      }
      w += 2;
    }
  }
}

void RwareEnv::build_image_layers() {
  const int s = config_.sensor_range;
  const int pw = cols_ + 2 * s;
  const int ph = rows_ + 2 * s;
  const std::size_t plane = static_cast<std::size_t>(pw) * ph;
  std::fill(img_layers_.begin(), img_layers_.end(), 0.0f);
  auto at = [&](std::size_t l, int x, int y) -> float& {
    return img_layers_[l * plane + static_cast<std::size_t>(y + s) * pw + (x + s)];
  };
  for (std::size_t l = 0; l < config_.image_observation_layers.size(); ++l) {
    switch (config_.image_observation_layers[l]) {
      case RwareLayer::kShelves:
        for (int y = 0; y < rows_; ++y)
          for (int x = 0; x < cols_; ++x)
            if (shelf_grid_[static_cast<std::size_t>(y) * cols_ + x] > 0) at(l, x, y) = 1.0f;
        break;
      case RwareLayer::kRequests:
        for (int id : request_queue_) {
          const Shelf& sh = shelves_[static_cast<std::size_t>(id)];
          at(l, sh.x, sh.y) = 1.0f;
        }
        break;
      case RwareLayer::kAgents:
        for (const Agent& a : agents_) at(l, a.x, a.y) = 1.0f;
        break;
      case RwareLayer::kAgentDirection:  // upstream writes [x, y]; fixed to [y, x]
        for (const Agent& a : agents_) at(l, a.x, a.y) = static_cast<float>(a.dir + 1);
        break;
      case RwareLayer::kAgentLoad:  // upstream writes [x, y]; fixed to [y, x]
        for (const Agent& a : agents_)
          if (a.carrying_shelf >= 0) at(l, a.x, a.y) = 1.0f;
        break;
      case RwareLayer::kGoals:
        for (const auto& g : goals_) at(l, g.first, g.second) = 1.0f;
        break;
      case RwareLayer::kAccessible:
        for (int y = 0; y < rows_; ++y)
          for (int x = 0; x < cols_; ++x) at(l, x, y) = 1.0f;
        for (const Agent& a : agents_) at(l, a.x, a.y) = 0.0f;
        break;
    }
  }
}

void RwareEnv::write_image_obs(int i, float* o) const {
  const Agent& ag = agents_[static_cast<std::size_t>(i)];
  if (config_.observation_type == RwareObs::kImageDict) {
    o[0] = o[1] = o[2] = o[3] = 0.0f;
    o[ag.dir] = 1.0f;
    o[4] = highways_[static_cast<std::size_t>(ag.y) * cols_ + ag.x] ? 1.0f : 0.0f;
    o[5] = ag.carrying_shelf >= 0 ? 1.0f : 0.0f;
    o += 6;
  }
  const int s = config_.sensor_range;
  const int pw = cols_ + 2 * s;
  const int ph = rows_ + 2 * s;
  const std::size_t plane = static_cast<std::size_t>(pw) * ph;
  const int W = window_;
  // Window A[r][c] = padded[ag.y + r][ag.x + c]; np.rot90 on axes (1, 2):
  // DOWN k=2, LEFT k=3, RIGHT k=1.
  int dir = config_.image_observation_directional ? ag.dir : kUp;
  for (std::size_t l = 0; l < config_.image_observation_layers.size(); ++l) {
    const float* base = img_layers_.data() + l * plane + static_cast<std::size_t>(ag.y) * pw + ag.x;
    for (int r = 0; r < W; ++r) {
      for (int c = 0; c < W; ++c) {
        int sr = r, sc = c;
        switch (dir) {
          case kDown: sr = W - 1 - r; sc = W - 1 - c; break;
          case kLeftDir: sr = W - 1 - c; sc = r; break;
          case kRightDir: sr = c; sc = W - 1 - r; break;
          default: break;
        }
        *o++ = base[static_cast<std::size_t>(sr) * pw + sc];
      }
    }
  }
}

// ------------------------------------------------------------------ state

json RwareEnv::state() const {
  json j;
  j["env"] = "rware";
  j["params"] = config_.to_json();
  j["cur_steps"] = cur_steps_;
  j["cur_inactive_steps"] = cur_inactive_steps_;
  json agents = json::array();
  for (const Agent& a : agents_) {
    json aj;
    aj["x"] = a.x;
    aj["y"] = a.y;
    aj["dir"] = kDirNames[a.dir];
    aj["carrying_shelf"] = a.carrying_shelf >= 0 ? json(a.carrying_shelf + 1) : json(nullptr);
    aj["has_delivered"] = a.has_delivered;
    aj["message"] = a.message;
    agents.push_back(std::move(aj));
  }
  j["agents"] = std::move(agents);
  json shelves = json::array();
  for (const Shelf& s : shelves_) shelves.push_back(json{{"x", s.x}, {"y", s.y}});
  j["shelves"] = std::move(shelves);
  json queue = json::array();
  for (int id : request_queue_) queue.push_back(id + 1);
  j["request_queue"] = std::move(queue);
  return j;
}

void RwareEnv::set_state(const json& st) {
  const std::string ctx = "rware state: ";
  if (!st.is_object()) throw Error(ctx + "expected a JSON object, got " + std::string(st.type_name()));
  static const char* const keys[] = {"env", "params", "cur_steps", "cur_inactive_steps",
                                     "agents", "shelves", "request_queue"};
  for (auto it = st.begin(); it != st.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) throw Error(ctx + "unknown key \"" + it.key() + "\"");
  }
  for (const char* k : keys)
    if (!st.contains(k)) throw Error(ctx + "missing field \"" + k + "\"");
  if (!st["env"].is_string() || st["env"].get<std::string>() != "rware")
    throw Error(ctx + "env must be \"rware\", got " + st["env"].dump());
  {
    const RwareConfig other = RwareConfig::from_json(st["params"]);
    if (other.to_json() != config_.to_json())
      throw Error(ctx + "params differ from this environment's: " + st["params"].dump());
  }
  const int cur_steps = get_int("cur_steps", st["cur_steps"], ctx);
  const int cur_inactive = get_int("cur_inactive_steps", st["cur_inactive_steps"], ctx);
  if (cur_steps < 0) throw Error(ctx + "cur_steps must be >= 0, got " + std::to_string(cur_steps));
  if (cur_inactive < 0) throw Error(ctx + "cur_inactive_steps must be >= 0, got " + std::to_string(cur_inactive));

  const int n = num_agents();
  const json& ja = st["agents"];
  if (!ja.is_array()) throw Error(ctx + "agents must be a list, got " + std::string(ja.type_name()));
  if (static_cast<int>(ja.size()) != n)
    throw Error(ctx + "agents has " + std::to_string(ja.size()) + " entries, expected n_agents = " + std::to_string(n));
  const json& js = st["shelves"];
  if (!js.is_array()) throw Error(ctx + "shelves must be a list, got " + std::string(js.type_name()));
  if (static_cast<int>(js.size()) != n_shelves_)
    throw Error(ctx + "shelves has " + std::to_string(js.size()) + " entries, expected " + std::to_string(n_shelves_));
  const json& jq = st["request_queue"];
  if (!jq.is_array()) throw Error(ctx + "request_queue must be a list, got " + std::string(jq.type_name()));
  if (static_cast<int>(jq.size()) != config_.request_queue_size)
    throw Error(ctx + "request_queue has " + std::to_string(jq.size()) + " entries, expected request_queue_size = " +
                std::to_string(config_.request_queue_size));

  std::vector<Shelf> shelves(static_cast<std::size_t>(n_shelves_));
  std::vector<int> shelf_at(static_cast<std::size_t>(rows_) * cols_, 0);
  for (int k = 0; k < n_shelves_; ++k) {
    const json& e = js[static_cast<std::size_t>(k)];
    const std::string f = "shelves[" + std::to_string(k) + "]";
    if (!e.is_object()) throw Error(ctx + f + " must be an object {x, y}, got " + e.dump());
    for (auto it = e.begin(); it != e.end(); ++it)
      if (it.key() != "x" && it.key() != "y") throw Error(ctx + f + " has unknown key \"" + it.key() + "\"");
    if (!e.contains("x") || !e.contains("y")) throw Error(ctx + f + " needs x and y, got " + e.dump());
    const int x = get_int(f + ".x", e["x"], ctx);
    const int y = get_int(f + ".y", e["y"], ctx);
    if (x < 0 || x >= cols_ || y < 0 || y >= rows_)
      throw Error(ctx + f + " (shelf id " + std::to_string(k + 1) + ") is off the " + std::to_string(cols_) + " x " +
                  std::to_string(rows_) + " grid: (" + std::to_string(x) + ", " + std::to_string(y) + ")");
    int& slot = shelf_at[static_cast<std::size_t>(y) * cols_ + x];
    if (slot)
      throw Error(ctx + f + ": shelves " + std::to_string(slot) + " and " + std::to_string(k + 1) +
                  " are both in cell (" + std::to_string(x) + ", " + std::to_string(y) + ")");
    slot = k + 1;
    shelves[static_cast<std::size_t>(k)] = Shelf{x, y};
  }

  std::vector<Agent> agents(static_cast<std::size_t>(n));
  std::vector<int> agent_at(static_cast<std::size_t>(rows_) * cols_, 0);
  std::vector<int> carried_by(static_cast<std::size_t>(n_shelves_), -1);
  for (int i = 0; i < n; ++i) {
    const json& e = ja[static_cast<std::size_t>(i)];
    const std::string f = "agents[" + std::to_string(i) + "]";
    if (!e.is_object()) throw Error(ctx + f + " must be an object, got " + e.dump());
    static const char* const akeys[] = {"x", "y", "dir", "carrying_shelf", "has_delivered", "message"};
    for (auto it = e.begin(); it != e.end(); ++it) {
      bool known = false;
      for (const char* k : akeys) known = known || it.key() == k;
      if (!known) throw Error(ctx + f + " has unknown key \"" + it.key() + "\"");
    }
    for (const char* k : akeys)
      if (!e.contains(k)) throw Error(ctx + f + " is missing field \"" + k + "\"");
    Agent a;
    a.x = get_int(f + ".x", e["x"], ctx);
    a.y = get_int(f + ".y", e["y"], ctx);
    if (a.x < 0 || a.x >= cols_ || a.y < 0 || a.y >= rows_)
      throw Error(ctx + f + " (agent id " + std::to_string(i + 1) + ") is off the " + std::to_string(cols_) + " x " +
                  std::to_string(rows_) + " grid: (" + std::to_string(a.x) + ", " + std::to_string(a.y) + ")");
    int& slot = agent_at[static_cast<std::size_t>(a.y) * cols_ + a.x];
    if (slot)
      throw Error(ctx + f + ": agents " + std::to_string(slot) + " and " + std::to_string(i + 1) +
                  " are both in cell (" + std::to_string(a.x) + ", " + std::to_string(a.y) + ")");
    slot = i + 1;
    const json& d = e["dir"];
    a.dir = -1;
    if (d.is_string())
      for (int k = 0; k < 4; ++k)
        if (d.get<std::string>() == kDirNames[k]) a.dir = k;
    if (a.dir < 0) throw Error(ctx + f + ".dir must be up, down, left or right, got " + d.dump());
    const json& c = e["carrying_shelf"];
    if (c.is_null()) {
      a.carrying_shelf = -1;
    } else {
      const int id = get_int(f + ".carrying_shelf", c, ctx);
      if (id < 1 || id > n_shelves_)
        throw Error(ctx + f + ".carrying_shelf is out of range: " + std::to_string(id) + " (shelf ids 1.." +
                    std::to_string(n_shelves_) + ")");
      const Shelf& sh = shelves[static_cast<std::size_t>(id - 1)];
      if (sh.x != a.x || sh.y != a.y)
        throw Error(ctx + f + ".carrying_shelf " + std::to_string(id) + " is at (" + std::to_string(sh.x) + ", " +
                    std::to_string(sh.y) + "), not under its carrier at (" + std::to_string(a.x) + ", " +
                    std::to_string(a.y) + ")");
      if (carried_by[static_cast<std::size_t>(id - 1)] >= 0)
        throw Error(ctx + f + ".carrying_shelf " + std::to_string(id) + " is already carried by agent " +
                    std::to_string(carried_by[static_cast<std::size_t>(id - 1)] + 1));
      carried_by[static_cast<std::size_t>(id - 1)] = i;
      a.carrying_shelf = id - 1;
    }
    a.has_delivered = get_bool(f + ".has_delivered", e["has_delivered"], ctx);
    const json& msg = e["message"];
    if (!msg.is_array() || static_cast<int>(msg.size()) != config_.msg_bits)
      throw Error(ctx + f + ".message must be a list of msg_bits = " + std::to_string(config_.msg_bits) +
                  " bits, got " + msg.dump());
    a.message.assign(static_cast<std::size_t>(config_.msg_bits), 0);
    for (std::size_t b = 0; b < msg.size(); ++b) {
      const json& v = msg[b];
      if (!v.is_number() || (v.get<double>() != 0.0 && v.get<double>() != 1.0))
        throw Error(ctx + f + ".message[" + std::to_string(b) + "] must be 0 or 1, got " + v.dump());
      a.message[b] = v.get<double>() != 0.0 ? 1 : 0;
    }
    agents[static_cast<std::size_t>(i)] = std::move(a);
  }

  std::vector<int> queue(static_cast<std::size_t>(config_.request_queue_size));
  std::vector<unsigned char> in_queue(static_cast<std::size_t>(n_shelves_), 0);
  for (std::size_t k = 0; k < queue.size(); ++k) {
    const std::string f = "request_queue[" + std::to_string(k) + "]";
    const int id = get_int(f, jq[k], ctx);
    if (id < 1 || id > n_shelves_)
      throw Error(ctx + f + " is out of range: " + std::to_string(id) + " (shelf ids 1.." + std::to_string(n_shelves_) + ")");
    if (in_queue[static_cast<std::size_t>(id - 1)])
      throw Error(ctx + f + ": shelf id " + std::to_string(id) + " is requested twice");
    in_queue[static_cast<std::size_t>(id - 1)] = 1;
    queue[k] = id - 1;
  }

  // Everything is valid: commit.
  cur_steps_ = cur_steps;
  cur_inactive_steps_ = cur_inactive;
  for (int i = 0; i < n; ++i) {
    Agent& dst = agents_[static_cast<std::size_t>(i)];
    const Agent& src = agents[static_cast<std::size_t>(i)];
    dst.x = src.x;
    dst.y = src.y;
    dst.dir = src.dir;
    dst.carrying_shelf = src.carrying_shelf;
    dst.has_delivered = src.has_delivered;
    dst.message = src.message;
  }
  shelves_ = shelves;
  for (std::size_t k = 0; k < queue.size(); ++k) request_queue_[k] = queue[k];
  recalc_grid();
  float* r = rewards_mut();
  for (int i = 0; i < n; ++i) r[i] = 0.0f;
  set_done(false);
  set_truncated(false);
  write_observations();
}

}  // namespace seac::sim
