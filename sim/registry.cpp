#include "sim/registry.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <regex>
#include <sstream>

#include "sim/grid/lbf.h"
#include "sim/json_int.h"
#include "sim/grid/rware.h"
#include "sim/mpe/families.h"
#include "sim/smaclite/families.h"
#include "sim/physics/families.h"

namespace seac::sim {
namespace {

using nlohmann::json;

// Longer than any id of any family; longer ones are refused before matching.
constexpr std::size_t kMaxIdLength = 200;

// A number of an id (digits, by the grammars); one that does not fit an int
// is an Error.
int to_int(const std::string& s) {
  int v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    throw Error("environment id: number " + s + " is out of range");
  return v;
}

// ---------------------------------------------------------------- foraging
// Upstream (lbforaging/__init__.py) registers
//   Foraging{-2s}-{s}x{s}-{p}p-{f}f{-coop}-v3            (vector observations)
//   Foraging-grid{-Ks}-{s}x{s}-{p}p-{f}f{-coop}-v3       (grid observations)
// for s in 5..19, p in 2..9, f in 1..9, levels 1..2 for players, food 1..
// (max_food_level null), 50 steps. The grammar also accepts the "-ind"
// (max_food_level 1) and "-pen" (penalty 0.1) suffixes that upstream's
// generator knows but leaves switched off, and any positive sizes.
std::optional<json> parse_lbf(const std::string& id) {
  static const std::regex vec_re(
      R"(Foraging(-(\d+)s)?-(\d+)x(\d+)-(\d+)p-(\d+)f(-coop)?(-ind)?(-pen)?-v3)");
  static const std::regex grid_re(
      R"(Foraging-grid(-(\d+)s)?-(\d+)x(\d+)-(\d+)p-(\d+)f(-coop)?(-ind)?-v3)");
  std::smatch m;
  bool grid = false;
  if (std::regex_match(id, m, grid_re)) {
    grid = true;
  } else if (!std::regex_match(id, m, vec_re)) {
    return std::nullopt;
  }
  LbfConfig c;
  c.rows = to_int(m[3]);
  c.cols = to_int(m[4]);
  c.players = to_int(m[5]);
  c.max_num_food = to_int(m[6]);
  c.force_coop = m[7].matched;
  c.grid_observation = grid;
  c.max_episode_steps = 50;
  if (m[1].matched) {
    c.sight = to_int(m[2]);
    if (!grid && c.sight != 2) {
      // Upstream only registers the "-2s" partial-observation variant of
      // vector observations; other sights are accepted as an extension.
    }
  } else {
    c.sight = std::max(c.rows, c.cols);
  }
  c.min_player_level.assign(static_cast<std::size_t>(std::max(c.players, 0)), 1);
  c.max_player_level.assign(static_cast<std::size_t>(std::max(c.players, 0)), 2);
  c.min_food_level.assign(static_cast<std::size_t>(std::max(c.max_num_food, 0)), 1);
  if (m[8].matched) {
    c.max_food_level = std::vector<int>(static_cast<std::size_t>(std::max(c.max_num_food, 0)), 1);
  }
  if (!grid && m[9].matched) c.penalty = 0.1;
  c.validate();
  return c.to_json();
}

std::vector<std::string> lbf_candidates() {
  std::vector<std::string> out;
  for (int s = 5; s < 20; ++s)
    for (int p = 2; p < 10; ++p)
      for (int f = 1; f < 10; ++f)
        for (const char* coop : {"", "-coop"}) {
          const std::string tail = std::to_string(s) + "x" + std::to_string(s) + "-" +
                                   std::to_string(p) + "p-" + std::to_string(f) + "f" + coop + "-v3";
          out.push_back("Foraging-" + tail);
          out.push_back("Foraging-2s-" + tail);
          out.push_back("Foraging-grid-" + tail);
        }
  return out;
}

// --------------------------------------------------------------- warehouse
// Upstream (rware/__init__.py) registers
//   rware-{size}-{N}ag{-easy|-hard}-v2
//   rware{-img|-imgdict}{-Nd}-{size}-{N}ag{diff}-v2
//   rware{-img}{-Nd}{-Ks}-{size}-{H}h-{N}ag{diff}-v2
//   rware{-img}{-Nd}{-Ks}-{R}x{C}-{H}h-{N}ag-{Q}req-{indiv|global|twostage}-v2
// with sizes tiny (1x3), small (2x3), medium (2x5), large (3x5), column
// height 8, request queue int(N * {easy 2, normal 1, hard 0.5}), 500 steps.
std::optional<json> parse_rware(const std::string& id) {
  static const std::regex re(
      R"(rware(-img|-imgdict)?(-Nd)?(-(\d+)s)?-(tiny|small|medium|large|(\d+)x(\d+))(-(\d+)h)?-(\d+)ag(-easy|-hard)?(-(\d+)req-(indiv|global|twostage))?-v2)");
  std::smatch m;
  if (!std::regex_match(id, m, re)) return std::nullopt;
  const bool named_size = !m[6].matched;
  // The two families do not mix: named sizes take a difficulty, R x C sizes
  // take a queue size, a reward type and a column height.
  if (named_size && m[12].matched) return std::nullopt;
  if (!named_size && (!m[12].matched || !m[8].matched || m[11].matched)) return std::nullopt;
  if (m[2].matched && !m[1].matched) return std::nullopt;  // -Nd only with images

  RwareConfig c;
  if (named_size) {
    const std::string size = m[5];
    if (size == "tiny") { c.shelf_rows = 1; c.shelf_columns = 3; }
    else if (size == "small") { c.shelf_rows = 2; c.shelf_columns = 3; }
    else if (size == "medium") { c.shelf_rows = 2; c.shelf_columns = 5; }
    else { c.shelf_rows = 3; c.shelf_columns = 5; }
  } else {
    c.shelf_rows = to_int(m[6]);
    c.shelf_columns = to_int(m[7]);
  }
  c.column_height = m[8].matched ? to_int(m[9]) : 8;
  c.n_agents = to_int(m[10]);
  c.sensor_range = m[3].matched ? to_int(m[4]) : 1;
  c.msg_bits = 0;
  c.max_inactivity_steps = std::nullopt;
  c.max_steps = 500;
  if (named_size) {
    double diff = 1.0;
    if (m[11].matched) diff = m[11] == "-easy" ? 2.0 : 0.5;
    c.request_queue_size = static_cast<int>(c.n_agents * diff);
    c.reward_type = RwareReward::kIndividual;
  } else {
    c.request_queue_size = to_int(m[13]);
    const std::string rew = m[14];
    c.reward_type = rew == "indiv" ? RwareReward::kIndividual
                    : rew == "global" ? RwareReward::kGlobal
                                      : RwareReward::kTwoStage;
  }
  if (m[1].matched) {
    c.observation_type = m[1] == "-img" ? RwareObs::kImage : RwareObs::kImageDict;
  }
  c.image_observation_directional = !m[2].matched;
  c.validate();
  return c.to_json();
}

std::vector<std::string> rware_candidates() {
  std::vector<std::string> out;
  for (const char* size : {"tiny", "small", "medium", "large"})
    for (int n = 1; n < 20; ++n)
      for (const char* diff : {"", "-easy", "-hard"})
        for (const char* obs : {"", "-img", "-imgdict"})
          out.push_back(std::string("rware") + obs + "-" + size + "-" + std::to_string(n) + "ag" +
                        diff + "-v2");
  return out;
}

std::vector<EnvFamily> build_families() {
  std::vector<EnvFamily> f;
  f.push_back(EnvFamily{
      "lbf",
      "Foraging[-Ks]-RxC-Np-Ff[-coop][-ind][-pen]-v3 | Foraging-grid[-Ks]-RxC-Np-Ff[-coop][-ind]-v3",
      "Level-Based Foraging, exact port of lbforaging v3",
      {"Foraging-8x8-2p-2f-coop-v3", "Foraging-10x10-3p-3f-v3", "Foraging-2s-10x10-3p-3f-v3",
       "Foraging-15x15-3p-4f-v3", "Foraging-grid-2s-8x8-2p-2f-v3"},
      parse_lbf,
      [] { return *parse_lbf("Foraging-8x8-2p-2f-v3"); },
      [](const json& p) -> std::unique_ptr<Env> {
        return std::make_unique<LbfEnv>(LbfConfig::from_json(p));
      },
      lbf_candidates});
  f.push_back(EnvFamily{
      "rware",
      "rware[-img|-imgdict][-Nd][-Ks]-{tiny|small|medium|large}[-Hh]-Nag[-easy|-hard]-v2 | "
      "rware[-img][-Nd][-Ks]-RxC-Hh-Nag-Qreq-{indiv|global|twostage}-v2",
      "Multi-Robot Warehouse, exact port of rware v2",
      {"rware-tiny-2ag-v2", "rware-tiny-4ag-v2", "rware-tiny-2ag-hard-v2", "rware-small-4ag-v2",
       "rware-img-tiny-2ag-v2", "rware-2s-small-8h-4ag-v2", "rware-2x3-8h-4ag-4req-global-v2"},
      parse_rware,
      [] { return *parse_rware("rware-tiny-2ag-v2"); },
      [](const json& p) -> std::unique_ptr<Env> {
        return std::make_unique<RwareEnv>(RwareConfig::from_json(p));
      },
      rware_candidates});
  for (auto& e : physics_env_families()) f.push_back(std::move(e));  // MuJoCo worlds
  for (auto& e : mpe_env_families()) f.push_back(std::move(e));      // MPE particle worlds
  for (auto& e : smaclite_env_families()) f.push_back(std::move(e));  // SMAClite battles
  return f;
}

// Levenshtein distance between `text` and `pattern`. Patterns of up to 64
// characters (every candidate id) use the bit-parallel algorithm of Myers
// (in Hyyrö's form for whole strings): one pass over `text` of a few word
// operations per character, so that suggesting ids for a long unknown id
// stays cheap. Longer patterns use the dynamic programme.
std::size_t edit_distance(const std::string& text, const std::string& pattern) {
  const std::size_t m = pattern.size();
  if (m == 0) return text.size();
  if (m > 64) {
    std::vector<std::size_t> prev(m + 1), cur(m + 1);
    for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
    for (std::size_t i = 1; i <= text.size(); ++i) {
      cur[0] = i;
      for (std::size_t j = 1; j <= m; ++j) {
        const std::size_t sub = prev[j - 1] + (text[i - 1] == pattern[j - 1] ? 0 : 1);
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
      }
      std::swap(prev, cur);
    }
    return prev[m];
  }
  std::uint64_t peq[256] = {};
  for (std::size_t j = 0; j < m; ++j) peq[static_cast<unsigned char>(pattern[j])] |= std::uint64_t{1} << j;
  const std::uint64_t last = std::uint64_t{1} << (m - 1);
  std::uint64_t pv = ~std::uint64_t{0}, mv = 0;
  std::size_t score = m;
  for (const char c : text) {
    const std::uint64_t eq = peq[static_cast<unsigned char>(c)];
    const std::uint64_t xv = eq | mv;
    const std::uint64_t xh = (((eq & pv) + pv) ^ pv) | eq;
    std::uint64_t ph = mv | ~(xh | pv);
    std::uint64_t mh = pv & xh;
    if (ph & last) ++score;
    else if (mh & last) --score;
    ph = (ph << 1) | 1;  // row 0 of the table grows by one per text character
    mh <<= 1;
    pv = mh | ~(xv | ph);
    mv = ph & xv;
  }
  return score;
}

const EnvFamily* find_family(const std::string& name) {
  for (const auto& f : env_families())
    if (f.family == name) return &f;
  return nullptr;
}

// "key=value": value as JSON if it parses, else as a plain string.
std::pair<std::string, json> parse_override(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error("env argument \"" + kv + "\" is not of the form key=value");
  const std::string key = kv.substr(0, eq);
  const std::string value = kv.substr(eq + 1);
  json v = parse_json_limited(value);
  if (v.is_discarded()) {
    // A plain string joins the params JSON, which must stay valid UTF-8.
    v = value;
    try {
      (void)v.dump();
    } catch (const json::exception&) {
      throw Error("env argument \"" + key + "\": value is not valid UTF-8");
    }
  }
  return {key, v};
}

}  // namespace

const std::vector<EnvFamily>& env_families() {
  static const std::vector<EnvFamily> families = build_families();
  return families;
}

std::vector<std::string> closest_env_ids(const std::string& id, std::size_t n) {
  static const std::vector<std::string> all = [] {
    std::vector<std::string> v;
    for (const auto& f : env_families())
      for (auto& c : f.candidates()) v.push_back(std::move(c));
    return v;
  }();
  // The n nearest, earlier candidates first among equals.
  std::vector<std::pair<std::size_t, const std::string*>> best;
  for (const auto& c : all) {
    const std::size_t d = edit_distance(id, c);
    if (best.size() == n && (n == 0 || d >= best.back().first)) continue;
    auto at = best.end();
    while (at != best.begin() && (at - 1)->first > d) --at;
    best.insert(at, {d, &c});
    if (best.size() > n) best.pop_back();
  }
  std::vector<std::string> out;
  for (const auto& e : best) out.push_back(*e.second);
  return out;
}

EnvSpec parse_env_id(const std::string& id, const std::vector<std::string>& overrides) {
  if (id.size() > kMaxIdLength)
    throw Error("environment id of " + std::to_string(id.size()) + " characters is too long (at most " +
                std::to_string(kMaxIdLength) + "; see `seac envs`)");
  for (const auto& f : env_families()) {
    std::optional<json> params = f.parse(id);
    if (!params) continue;
    for (const auto& kv : overrides) {
      auto [key, value] = parse_override(kv);
      if (!params->contains(key)) {
        std::string known;
        for (auto it = params->begin(); it != params->end(); ++it)
          known += (known.empty() ? "" : ", ") + it.key();
        throw Error("unknown parameter \"" + key + "\" for " + f.family + " (known: " + known + ")");
      }
      (*params)[key] = value;
    }
    // Validate now so a bad override is reported at parse time.
    f.make(*params);
    return EnvSpec{id, f.family, std::move(*params)};
  }
  std::string msg = "unknown environment id \"" + id + "\"; closest valid ids: ";
  const auto near = closest_env_ids(id);
  for (std::size_t i = 0; i < near.size(); ++i) msg += (i ? ", " : "") + near[i];
  throw Error(msg + " (see `seac envs`)");
}

std::unique_ptr<Env> make_env(const EnvSpec& spec) {
  const EnvFamily* f = find_family(spec.family);
  if (!f) throw Error("unknown environment family \"" + spec.family + "\"");
  return f->make(spec.params);
}

std::unique_ptr<Env> make_env(const std::string& id, const std::vector<std::string>& overrides) {
  return make_env(parse_env_id(id, overrides));
}

std::unique_ptr<Env> make_env_from_state(const json& state) {
  if (!state.is_object()) throw Error("state: expected a JSON object, got " + std::string(state.type_name()));
  auto it = state.find("env");
  if (it == state.end()) throw Error("state: missing field \"env\"");
  if (!it->is_string()) throw Error("state: field \"env\" must be a string, got " + it->dump());
  const EnvFamily* f = find_family(it->get<std::string>());
  if (!f) {
    std::string known;
    for (const auto& fam : env_families()) known += (known.empty() ? "" : ", ") + fam.family;
    throw Error("state: unknown env \"" + it->get<std::string>() + "\" (known: " + known + ")");
  }
  auto p = state.find("params");
  if (p == state.end()) throw Error("state: missing field \"params\"");
  std::unique_ptr<Env> env = f->make(*p);
  env->set_state(state);
  return env;
}

}  // namespace seac::sim
