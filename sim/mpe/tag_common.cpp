// The predator-prey worlds' shared simple_tag rules (see tag_common.h).
// Arithmetic is float64 in upstream's order of operations, as in
// simple_tag.cpp; this file is compiled with -ffp-contract=off
// (sim/CMakeLists.txt) so that no multiply-add is fused.
#include "sim/mpe/tag_common.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "sim/json_int.h"

namespace seac::sim {
namespace {

using nlohmann::json;

constexpr double kMaxCoordinate = 1e9;  // |position|, |velocity| accepted in a state

std::string key_list(std::initializer_list<const char*> keys) {
  std::string out;
  for (const char* k : keys) out += (out.empty() ? "" : ", ") + std::string(k);
  return out;
}

// [x, y] of finite numbers within kMaxCoordinate, or Error naming `field`.
void read_vec2(const json& v, const std::string& ctx, const std::string& field, double* out) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    throw Error(ctx + quoted(field) + " must be [x, y] numbers, got " + v.dump());
  for (int k = 0; k < 2; ++k) {
    const double d = v[static_cast<std::size_t>(k)].get<double>();
    if (!std::isfinite(d) || std::fabs(d) > kMaxCoordinate)
      throw Error(ctx + quoted(field) + " must be finite numbers of magnitude at most 1e9, got " + v.dump());
    out[k] = d;
  }
}

// An entry of "agents" or "landmarks": an object with exactly `keys`.
void check_entry(const json& o, const std::string& ctx, const std::string& name,
                 std::initializer_list<const char*> keys) {
  if (!o.is_object()) throw Error(ctx + quoted(name) + " must be an object, got " + o.dump());
  reject_unknown_keys(o, ctx, name + ".", keys);
  for (const char* k : keys)
    if (!o.contains(k)) throw Error(ctx + "missing field " + quoted(name + "." + k));
}

}  // namespace

// ------------------------------------------------------------- parameters

const char* mpe_reward_name(MpeReward r) { return r == MpeReward::kSparse ? "sparse" : "dense"; }

MpeReward parse_mpe_reward(const json& v, const std::string& field) {
  if (v == "sparse") return MpeReward::kSparse;
  if (v == "dense") return MpeReward::kDense;
  throw Error(field + " must be \"sparse\" or \"dense\", got " + v.dump());
}

PreyKind parse_prey_param(const json& v, const std::string& field) {
  const std::optional<PreyKind> k = v.is_string() ? parse_prey_kind(v.get<std::string>()) : std::nullopt;
  if (!k) throw Error(field + " must be " + prey_kind_names() + ", got " + v.dump());
  return *k;
}

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

void reject_unknown_keys(const json& o, const std::string& ctx, const std::string& prefix,
                         std::initializer_list<const char*> keys) {
  for (auto it = o.begin(); it != o.end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
      throw Error(ctx + "unknown key " + quoted(prefix + it.key()) + " (known: " + key_list(keys) + ")");
}

// ---------------------------------------------------------------- actions

void check_mpe_actions(const char* family, const int* actions, int n) {
  for (int i = 0; i < n; ++i)
    if (actions[i] < 0 || actions[i] >= kMpeActions)
      throw Error(std::string(family) + ": action of agent " + std::to_string(i) + " is out of range: " +
                  std::to_string(actions[i]) + " (valid 0.." + std::to_string(kMpeActions - 1) + ")");
}

void mpe_action_u(const int* actions, int n, double* u) {
  for (int i = 0; i < n; ++i) {
    // The one-hot action's components (action == k) as doubles: branch-free,
    // since the actions are random more often than not.
    const int a = actions[i];
    const double a1 = static_cast<double>(a == 1), a2 = static_cast<double>(a == 2);
    const double a3 = static_cast<double>(a == 3), a4 = static_cast<double>(a == 4);
    u[2 * static_cast<std::size_t>(i)] = 0.0 + (a1 - a2);
    u[2 * static_cast<std::size_t>(i) + 1] = 0.0 + (a3 - a4);
  }
}

int prey_action(const char* family, PreyPolicy* policy, int k, const double* obs, int obs_size, Rng& rng) {
  if (!policy) return 0;
  const int a = policy->act(k, obs, obs_size, rng);
  if (a < 0 || a >= kMpeActions)
    throw Error(std::string(family) + ": the prey policy chose action " + std::to_string(a) + " for prey " +
                std::to_string(k) + " (valid 0.." + std::to_string(kMpeActions - 1) + ")");
  return a;
}

// ------------------------------------------------------------------ rules

TagRules::TagRules(int num_adversaries, int num_good, int num_obstacles)
    : layout_{num_adversaries, num_good, num_obstacles} {
  n_agents_ = num_adversaries + num_good;
  n_entities_ = n_agents_ + num_obstacles;
  // vel, pos, landmarks, other agents, other prey's velocities.
  pred_obs_ = 4 + 2 * num_obstacles + 2 * (n_agents_ - 1) + 2 * num_good;
  prey_obs_ = pred_obs_ - 2;
  obs_offset_.resize(static_cast<std::size_t>(n_agents_));
  std::size_t off = 0;
  for (int i = 0; i < n_agents_; ++i) {
    obs_offset_[static_cast<std::size_t>(i)] = off;
    off += static_cast<std::size_t>(obs_size(i));
  }
  obs_.assign(off, 0.0);
  rewards_.assign(static_cast<std::size_t>(n_agents_), 0.0);
}

BoxSpace TagRules::obs_space() const {
  BoxSpace box;
  box.low.assign(static_cast<std::size_t>(pred_obs_), -INFINITY);
  box.high.assign(static_cast<std::size_t>(pred_obs_), INFINITY);
  return box;
}

// simple_tag reset_world: agents uniform(-1, +1, 2); then landmarks
// uniform(-0.9, +0.9, 2).
void TagRules::reset_positions(Rng& rng, double* pos) const {
  for (int e = 0; e < n_entities_; ++e) {
    const double lim = e < n_agents_ ? 1.0 : 0.9;
    double* p = pos + 2 * static_cast<std::size_t>(e);
    for (int k = 0; k < 2; ++k) p[k] = -lim + (lim - -lim) * rng.uniform();
  }
}

void TagRules::observe(const double* pos, const double* vel) {
  const int na = layout_.num_adversaries, n = n_agents_;
  for (int i = 0; i < n; ++i) {
    double* o = obs_.data() + obs_offset_[static_cast<std::size_t>(i)];
    const double* p = pos + 2 * static_cast<std::size_t>(i);
    const double* v = vel + 2 * static_cast<std::size_t>(i);
    int m = 0;
    o[m++] = v[0];
    o[m++] = v[1];
    o[m++] = p[0];
    o[m++] = p[1];
    for (int l = n; l < n_entities_; ++l) {
      o[m++] = pos[2 * static_cast<std::size_t>(l)] - p[0];
      o[m++] = pos[2 * static_cast<std::size_t>(l) + 1] - p[1];
    }
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      o[m++] = pos[2 * static_cast<std::size_t>(j)] - p[0];
      o[m++] = pos[2 * static_cast<std::size_t>(j) + 1] - p[1];
    }
    for (int j = na; j < n; ++j) {
      if (j == i) continue;
      o[m++] = vel[2 * static_cast<std::size_t>(j)];
      o[m++] = vel[2 * static_cast<std::size_t>(j) + 1];
    }
  }
}

void TagRules::copy_obs(int i, float* out) const {
  const double* o = obs(i);
  const int m = obs_size(i);
  for (int k = 0; k < m; ++k) out[k] = static_cast<float>(o[k]);
  std::fill(out + m, out + pred_obs_, 0.0f);
}

bool TagRules::is_collision(const double* pa, double ra, const double* pb, double rb) {
  const double dx = pa[0] - pb[0];
  const double dy = pa[1] - pb[1];
  const double dist = std::sqrt(dx * dx + dy * dy);
  return dist < ra + rb;
}

double TagRules::bound(double x) {
  if (x < 0.9) return 0.0;
  if (x < 1.0) return (x - 0.9) * 10;
  return std::min(std::exp(2 * x - 2), 10.0);
}

void TagRules::reward(MpeReward mode, const double* pos, const double* radius) {
  const int na = layout_.num_adversaries, n = n_agents_;
  auto p = [pos](int e) { return pos + 2 * static_cast<std::size_t>(e); };
  auto r_of = [radius](int e) { return radius[static_cast<std::size_t>(e)]; };
  // Pairs in collision, and per prey the predators touching it.
  int pairs = 0, caught = 0;
  for (int g = na; g < n; ++g) {
    int touching = 0;
    for (int a = 0; a < na; ++a) touching += is_collision(p(g), r_of(g), p(a), r_of(a)) ? 1 : 0;
    pairs += touching;
    caught += touching >= 2 ? 1 : 0;
    // agent_reward: -10 per touching predator, then the bound of |x|, |y|.
    double r = 0.0;
    for (int t = 0; t < touching; ++t) r -= 10;
    r -= bound(std::fabs(p(g)[0]));
    r -= bound(std::fabs(p(g)[1]));
    rewards_[static_cast<std::size_t>(g)] = r;
  }
  for (int a = 0; a < na; ++a) {
    double r = 0.0;
    if (mode == MpeReward::kDense) {
      // adversary_reward: +10 per (prey, predator) pair in collision.
      for (int t = 0; t < pairs; ++t) r += 10;
    } else {
      // Sparse: +1 per prey touched by >= 2 predators, minus this predator's bound.
      r = static_cast<double>(caught);
      r -= bound(std::fabs(p(a)[0]));
      r -= bound(std::fabs(p(a)[1]));
    }
    rewards_[static_cast<std::size_t>(a)] = r;
  }
}

void TagRules::copy_rewards(int n, float* out) const {
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(rewards_[static_cast<std::size_t>(i)]);
}

void TagRules::clear_rewards() { std::fill(rewards_.begin(), rewards_.end(), 0.0); }

// ------------------------------------------------------------------ state

json tag_state_json(const std::string& family, const json& params, int step, const TagRules& rules,
                    const double* pos, const double* vel) {
  const int n = rules.num_agents();
  json s = json::object();
  s["env"] = family;
  s["params"] = params;
  s["step"] = step;
  json agents = json::array();
  for (int i = 0; i < n; ++i) {
    const double* p = pos + 2 * static_cast<std::size_t>(i);
    const double* v = vel + 2 * static_cast<std::size_t>(i);
    agents.push_back(json{{"p_pos", {p[0], p[1]}}, {"p_vel", {v[0], v[1]}}});
  }
  s["agents"] = std::move(agents);
  json landmarks = json::array();
  for (int l = n; l < rules.num_entities(); ++l) {
    const double* p = pos + 2 * static_cast<std::size_t>(l);
    landmarks.push_back(json{{"p_pos", {p[0], p[1]}}});
  }
  s["landmarks"] = std::move(landmarks);
  return s;
}

TagState read_tag_state(const json& s, const std::string& family, const json& params,
                        json (*normalise)(const json&), const TagRules& rules) {
  const std::string ctx = family + " state: ";
  const auto keys = {"env", "params", "step", "agents", "landmarks"};
  if (!s.is_object()) throw Error(ctx + "must be an object, got " + std::string(s.type_name()));
  reject_unknown_keys(s, ctx, "", keys);
  for (const char* k : keys)
    if (!s.contains(k)) throw Error(ctx + "missing field " + quoted(k));
  if (!s["env"].is_string() || s["env"].get<std::string>() != family)
    throw Error(ctx + "\"env\" must be \"" + family + "\", got " + s["env"].dump());
  check_state_params(ctx, params, normalise(s["params"]));
  const std::optional<int> step = json_integer<int>(s["step"]);
  if (!step || *step < 0) throw Error(ctx + "\"step\" must be a non-negative integer, got " + s["step"].dump());

  const int n = rules.num_agents(), nl = rules.num_obstacles();
  TagState out;
  out.step = *step;
  out.pos.assign(2 * static_cast<std::size_t>(rules.num_entities()), 0.0);
  out.vel.assign(2 * static_cast<std::size_t>(n), 0.0);
  const json& ja = s["agents"];
  if (!ja.is_array() || static_cast<int>(ja.size()) != n)
    throw Error(ctx + "\"agents\" must be a list of " + std::to_string(n) + " agents (" +
                std::to_string(rules.num_adversaries()) + " predators, then " + std::to_string(rules.num_good()) +
                " prey), got " + (ja.is_array() ? std::to_string(ja.size()) + " entries" : ja.dump()));
  for (int i = 0; i < n; ++i) {
    const json& a = ja[static_cast<std::size_t>(i)];
    const std::string name = "agents[" + std::to_string(i) + "]";
    check_entry(a, ctx, name, {"p_pos", "p_vel"});
    read_vec2(a["p_pos"], ctx, name + ".p_pos", out.pos.data() + 2 * static_cast<std::size_t>(i));
    read_vec2(a["p_vel"], ctx, name + ".p_vel", out.vel.data() + 2 * static_cast<std::size_t>(i));
  }
  const json& jl = s["landmarks"];
  if (!jl.is_array() || static_cast<int>(jl.size()) != nl)
    throw Error(ctx + "\"landmarks\" must be a list of " + std::to_string(nl) + " landmarks, got " +
                (jl.is_array() ? std::to_string(jl.size()) + " entries" : jl.dump()));
  for (int l = 0; l < nl; ++l) {
    const json& a = jl[static_cast<std::size_t>(l)];
    const std::string name = "landmarks[" + std::to_string(l) + "]";
    check_entry(a, ctx, name, {"p_pos"});
    read_vec2(a["p_pos"], ctx, name + ".p_pos", out.pos.data() + 2 * static_cast<std::size_t>(n + l));
  }
  return out;
}

}  // namespace seac::sim
