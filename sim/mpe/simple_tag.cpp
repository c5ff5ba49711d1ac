// MPE's particle world and simple_tag, ported step by step from upstream
// (openai/multiagent-particle-envs, multiagent/core.py, environment.py,
// scenarios/simple_tag.py). Comments name the upstream function each piece
// mirrors. Arithmetic is float64 in upstream's order of operations, so that
// results agree with numpy's to the last bits; this file is compiled with
// -ffp-contract=off (sim/CMakeLists.txt) so that no multiply-add is fused.
#include "sim/mpe/simple_tag.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "sim/json_int.h"

namespace seac::sim {
namespace {

using nlohmann::json;

constexpr const char* kFamily = "mpe-simple-tag";
constexpr int kMaxEntities = 256;        // per kind; far beyond any scenario
constexpr double kMaxCoordinate = 1e9;   // |position|, |velocity| accepted by set_state

const char* const kParamKeys[] = {"num_adversaries", "num_good",  "num_obstacles", "max_cycles",
                                  "reward",          "prey",      "learners"};
const char* const kStateKeys[] = {"env", "params", "step", "agents", "landmarks"};

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

std::string key_list(const char* const* keys, std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < n; ++i) out += (i ? ", " : "") + std::string(keys[i]);
  return out;
}

int int_param(const json& p, const char* key, int lo, int hi) {
  const std::optional<int> v = json_integer<int>(p.at(key));
  if (!v || *v < lo || *v > hi)
    throw Error(std::string(kFamily) + " params: " + quoted(key) + " must be an integer in [" + std::to_string(lo) +
                ", " + std::to_string(hi) + "], got " + p.at(key).dump());
  return *v;
}

const char* reward_name(MpeReward r) { return r == MpeReward::kSparse ? "sparse" : "dense"; }
const char* learners_name(MpeLearners l) { return l == MpeLearners::kPredators ? "predators" : "all"; }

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

// numpy's logaddexp(0, y) (npymath npy_logaddexp with x = 0), term for term.
double logaddexp0(double y) {
  const double x = 0.0;
  constexpr double kLogE2 = 0.693147180559945309417232121458176568;  // NPY_LOGE2
  if (x == y) return x + kLogE2;
  const double tmp = x - y;
  if (tmp > 0) return x + std::log1p(std::exp(-tmp));
  if (tmp <= 0) return y + std::log1p(std::exp(tmp));
  return tmp;  // NaN
}

}  // namespace

// ------------------------------------------------------------------ config

MpeTagConfig MpeTagConfig::from_json(const json& p) {
  const std::string ctx = std::string(kFamily) + " params: ";
  if (!p.is_object()) throw Error(ctx + "must be an object, got " + p.dump());
  for (auto it = p.begin(); it != p.end(); ++it) {
    bool known = false;
    for (const char* k : kParamKeys) known = known || it.key() == k;
    if (!known)
      throw Error(ctx + "unknown key " + quoted(it.key()) + " (known: " +
                  key_list(kParamKeys, std::size(kParamKeys)) + ")");
  }
  MpeTagConfig c;
  if (p.contains("num_adversaries")) c.num_adversaries = int_param(p, "num_adversaries", 1, kMaxEntities);
  if (p.contains("num_good")) c.num_good = int_param(p, "num_good", 1, kMaxEntities);
  if (p.contains("num_obstacles")) c.num_obstacles = int_param(p, "num_obstacles", 0, kMaxEntities);
  if (p.contains("max_cycles")) c.max_cycles = int_param(p, "max_cycles", 1, 1000000000);
  if (p.contains("reward")) {
    const json& r = p["reward"];
    if (r == "sparse") c.reward = MpeReward::kSparse;
    else if (r == "dense") c.reward = MpeReward::kDense;
    else throw Error(ctx + "\"reward\" must be \"sparse\" or \"dense\", got " + r.dump());
  }
  if (p.contains("prey")) {
    const json& r = p["prey"];
    const std::optional<PreyKind> k = r.is_string() ? parse_prey_kind(r.get<std::string>()) : std::nullopt;
    if (!k) throw Error(ctx + "\"prey\" must be " + prey_kind_names() + ", got " + r.dump());
    c.prey = *k;
  }
  if (p.contains("learners")) {
    const json& r = p["learners"];
    if (r == "predators") c.learners = MpeLearners::kPredators;
    else if (r == "all") c.learners = MpeLearners::kAll;
    else throw Error(ctx + "\"learners\" must be \"predators\" or \"all\", got " + r.dump());
  }
  c.validate();
  return c;
}

json MpeTagConfig::to_json() const {
  return json{{"num_adversaries", num_adversaries}, {"num_good", num_good}, {"num_obstacles", num_obstacles},
              {"max_cycles", max_cycles},           {"reward", reward_name(reward)}, {"prey", prey_kind_name(prey)},
              {"learners", learners_name(learners)}};
}

void MpeTagConfig::validate() const {
  const std::string ctx = std::string(kFamily) + " params: ";
  auto check = [&](const char* key, int v, int lo, int hi) {
    if (v < lo || v > hi)
      throw Error(ctx + quoted(key) + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "], got " + std::to_string(v));
  };
  check("num_adversaries", num_adversaries, 1, kMaxEntities);
  check("num_good", num_good, 1, kMaxEntities);
  check("num_obstacles", num_obstacles, 0, kMaxEntities);
  check("max_cycles", max_cycles, 1, 1000000000);
}

// --------------------------------------------------------------------- env

MpeSimpleTagEnv::MpeSimpleTagEnv(MpeTagConfig config) : config_(std::move(config)) {
  config_.validate();
  const int na = config_.num_adversaries, ng = config_.num_good, nl = config_.num_obstacles;
  n_agents_ = na + ng;
  n_entities_ = n_agents_ + nl;
  // simple_tag's observation: vel, pos, landmarks, other agents, other prey's velocities.
  pred_obs_ = 4 + 2 * nl + 2 * (n_agents_ - 1) + 2 * ng;
  prey_obs_ = pred_obs_ - 2;
  const auto ne = static_cast<std::size_t>(n_entities_);
  pos_.assign(2 * ne, 0.0);
  vel_.assign(2 * ne, 0.0);
  size_.assign(ne, kLandmarkSize);
  accel_.assign(ne, 0.0);
  max_speed_.assign(ne, 0.0);
  for (int i = 0; i < n_agents_; ++i) {
    const bool adversary = i < na;
    size_[static_cast<std::size_t>(i)] = adversary ? kAdversarySize : kGoodSize;
    accel_[static_cast<std::size_t>(i)] = adversary ? kAdversaryAccel : kGoodAccel;
    max_speed_[static_cast<std::size_t>(i)] = adversary ? kAdversaryMaxSpeed : kGoodMaxSpeed;
  }
  force_.assign(2 * static_cast<std::size_t>(n_agents_), 0.0);
  actions_.assign(static_cast<std::size_t>(n_agents_), 0);
  obs_offset_.resize(static_cast<std::size_t>(n_agents_));
  std::size_t off = 0;
  for (int i = 0; i < n_agents_; ++i) {
    obs_offset_[static_cast<std::size_t>(i)] = off;
    off += static_cast<std::size_t>(world_obs_size(i));
  }
  wobs_.assign(off, 0.0);
  wrew_.assign(static_cast<std::size_t>(n_agents_), 0.0);

  BoxSpace box;  // upstream: Box(-inf, +inf)
  box.low.assign(static_cast<std::size_t>(pred_obs_), -INFINITY);
  box.high.assign(static_cast<std::size_t>(pred_obs_), INFINITY);
  ActionSpace space;
  space.nvec = {kActions};
  const bool all = config_.learners == MpeLearners::kAll;
  init_buffers(all ? n_agents_ : na, std::move(box), std::move(space));
  if (!all) builtin_prey_ = make_prey_policy(config_.prey, prey_layout());
  reset(0);
}

void MpeSimpleTagEnv::seed(std::uint64_t s) { rng_.reseed(s); }

// simple_tag reset_world: agents uniform(-1, +1, 2), zero velocity; then
// landmarks uniform(-0.9, +0.9, 2).
void MpeSimpleTagEnv::reset() {
  for (int e = 0; e < n_entities_; ++e) {
    const double lim = e < n_agents_ ? 1.0 : 0.9;
    double* p = pos_.data() + 2 * static_cast<std::size_t>(e);
    for (int k = 0; k < 2; ++k) p[k] = -lim + (lim - -lim) * rng_.uniform();
  }
  std::fill(vel_.begin(), vel_.end(), 0.0);
  step_ = 0;
  std::fill(wrew_.begin(), wrew_.end(), 0.0);
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

void MpeSimpleTagEnv::step_discrete(const int* actions) {
  if (config_.learners == MpeLearners::kAll) {
    step_all(actions);
    return;
  }
  const int na = config_.num_adversaries;
  for (int i = 0; i < na; ++i)
    if (actions[i] < 0 || actions[i] >= kActions)
      throw Error(std::string(kFamily) + ": action of agent " + std::to_string(i) + " is out of range: " +
                  std::to_string(actions[i]) + " (valid 0.." + std::to_string(kActions - 1) + ")");
  for (int k = 0; k < config_.num_good; ++k) {
    const int i = na + k;
    int a = 0;
    PreyPolicy* policy = prey_policy_ ? prey_policy_.get() : builtin_prey_.get();
    if (policy) {
      a = policy->act(k, world_obs(i), prey_obs_, rng_);
      if (a < 0 || a >= kActions)
        throw Error(std::string(kFamily) + ": the prey policy chose action " + std::to_string(a) + " for prey " +
                    std::to_string(k) + " (valid 0.." + std::to_string(kActions - 1) + ")");
    }
    actions_[static_cast<std::size_t>(i)] = a;
  }
  std::copy(actions, actions + na, actions_.begin());
  advance();
}

void MpeSimpleTagEnv::step_all(const int* actions) {
  for (int i = 0; i < n_agents_; ++i)
    if (actions[i] < 0 || actions[i] >= kActions)
      throw Error(std::string(kFamily) + ": action of agent " + std::to_string(i) + " is out of range: " +
                  std::to_string(actions[i]) + " (valid 0.." + std::to_string(kActions - 1) + ")");
  std::copy(actions, actions + n_agents_, actions_.begin());
  advance();
}

void MpeSimpleTagEnv::advance() {
  const int n = n_agents_;
  // environment.py _set_action (one-hot input): u[0] += a[1] - a[2],
  // u[1] += a[3] - a[4], u *= accel; core.py apply_action_force: no noise.
  for (int i = 0; i < n; ++i) {
    const int a = actions_[static_cast<std::size_t>(i)];
    const double ux = 0.0 + ((a == 1 ? 1.0 : 0.0) - (a == 2 ? 1.0 : 0.0));
    const double uy = 0.0 + ((a == 3 ? 1.0 : 0.0) - (a == 4 ? 1.0 : 0.0));
    const double s = accel_[static_cast<std::size_t>(i)];
    force_[2 * static_cast<std::size_t>(i)] = ux * s + 0.0;
    force_[2 * static_cast<std::size_t>(i) + 1] = uy * s + 0.0;
  }
  // core.py apply_environment_force / get_collision_force: every pair a < b
  // in entity order; landmarks are not movable, so landmark pairs are skipped.
  // A pair whose exponent -(dist - dist_min) / k is below -746 has
  // exp() == 0 exactly, hence a zero force: skipped too (same result).
  constexpr double k = kContactMargin;
  constexpr double kFar = 0.75;  // dist - dist_min beyond which the force is exactly 0
  for (int a = 0; a < n; ++a) {
    const double* pa = pos_.data() + 2 * static_cast<std::size_t>(a);
    for (int b = a + 1; b < n_entities_; ++b) {
      const double* pb = pos_.data() + 2 * static_cast<std::size_t>(b);
      const double dx = pa[0] - pb[0];
      const double dy = pa[1] - pb[1];
      const double d2 = dx * dx + dy * dy;
      const double dist_min = size_[static_cast<std::size_t>(a)] + size_[static_cast<std::size_t>(b)];
      const double reach = dist_min + kFar;
      if (d2 > reach * reach) continue;
      const double dist = std::sqrt(d2);
      const double penetration = logaddexp0(-(dist - dist_min) / k) * k;
      const double fx = kContactForce * dx / dist * penetration;
      const double fy = kContactForce * dy / dist * penetration;
      double* fa = force_.data() + 2 * static_cast<std::size_t>(a);
      fa[0] = fx + fa[0];
      fa[1] = fy + fa[1];
      if (b < n) {
        double* fb = force_.data() + 2 * static_cast<std::size_t>(b);
        fb[0] = -fx + fb[0];
        fb[1] = -fy + fb[1];
      }
    }
  }
  // core.py integrate_state: damping, force, speed clip by norm, position.
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    double* v = vel_.data() + 2 * ui;
    double* p = pos_.data() + 2 * ui;
    const double* f = force_.data() + 2 * ui;
    v[0] = v[0] * (1 - kDamping);
    v[1] = v[1] * (1 - kDamping);
    v[0] += (f[0] / kMass) * kDt;
    v[1] += (f[1] / kMass) * kDt;
    const double max_speed = max_speed_[ui];
    const double speed = std::sqrt(v[0] * v[0] + v[1] * v[1]);
    if (speed > max_speed) {
      v[0] = v[0] / speed * max_speed;
      v[1] = v[1] / speed * max_speed;
    }
    p[0] += v[0] * kDt;
    p[1] += v[1] * kDt;
  }
  ++step_;
  write_rewards();
  write_observations();
  set_done(false);
  set_truncated(step_ >= config_.max_cycles);
}

// simple_tag is_collision: centre distance below the sum of radii.
bool MpeSimpleTagEnv::is_collision(int a, int b) const {
  const double dx = pos_[2 * static_cast<std::size_t>(a)] - pos_[2 * static_cast<std::size_t>(b)];
  const double dy = pos_[2 * static_cast<std::size_t>(a) + 1] - pos_[2 * static_cast<std::size_t>(b) + 1];
  const double dist = std::sqrt(dx * dx + dy * dy);
  return dist < size_[static_cast<std::size_t>(a)] + size_[static_cast<std::size_t>(b)];
}

// simple_tag agent_reward's `bound`.
double MpeSimpleTagEnv::bound(double x) {
  if (x < 0.9) return 0.0;
  if (x < 1.0) return (x - 0.9) * 10;
  return std::min(std::exp(2 * x - 2), 10.0);
}

void MpeSimpleTagEnv::write_rewards() {
  const int na = config_.num_adversaries, n = n_agents_;
  // Pairs in collision, and per prey the predators touching it.
  int pairs = 0, caught = 0;
  for (int g = na; g < n; ++g) {
    int touching = 0;
    for (int a = 0; a < na; ++a) touching += is_collision(g, a) ? 1 : 0;
    pairs += touching;
    caught += touching >= 2 ? 1 : 0;
    // agent_reward: -10 per touching predator, then the bound of |x|, |y|.
    double r = 0.0;
    for (int t = 0; t < touching; ++t) r -= 10;
    r -= bound(std::fabs(pos_[2 * static_cast<std::size_t>(g)]));
    r -= bound(std::fabs(pos_[2 * static_cast<std::size_t>(g) + 1]));
    wrew_[static_cast<std::size_t>(g)] = r;
  }
  float* out = rewards_mut();
  for (int a = 0; a < na; ++a) {
    double r = 0.0;
    if (config_.reward == MpeReward::kDense) {
      // adversary_reward: +10 per (prey, predator) pair in collision.
      for (int t = 0; t < pairs; ++t) r += 10;
    } else {
      // Sparse: +1 per prey touched by >= 2 predators, minus this predator's bound.
      r = static_cast<double>(caught);
      r -= bound(std::fabs(pos_[2 * static_cast<std::size_t>(a)]));
      r -= bound(std::fabs(pos_[2 * static_cast<std::size_t>(a) + 1]));
    }
    wrew_[static_cast<std::size_t>(a)] = r;
    out[a] = static_cast<float>(r);
  }
  if (config_.learners == MpeLearners::kAll)
    for (int g = na; g < n; ++g) out[g] = static_cast<float>(wrew_[static_cast<std::size_t>(g)]);
}

// simple_tag observation, every agent; the predators' also as floats.
void MpeSimpleTagEnv::write_observations() {
  const int na = config_.num_adversaries, n = n_agents_;
  for (int i = 0; i < n; ++i) {
    double* o = wobs_.data() + obs_offset_[static_cast<std::size_t>(i)];
    const double* p = pos(i);
    const double* v = vel(i);
    int m = 0;
    o[m++] = v[0];
    o[m++] = v[1];
    o[m++] = p[0];
    o[m++] = p[1];
    for (int l = n; l < n_entities_; ++l) {
      o[m++] = pos(l)[0] - p[0];
      o[m++] = pos(l)[1] - p[1];
    }
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      o[m++] = pos(j)[0] - p[0];
      o[m++] = pos(j)[1] - p[1];
    }
    for (int j = na; j < n; ++j) {
      if (j == i) continue;
      o[m++] = vel(j)[0];
      o[m++] = vel(j)[1];
    }
    if (i < num_agents()) {
      // A prey's row (learners=all) is its observation, then zeros.
      float* f = obs_mut(i);
      for (int k2 = 0; k2 < m; ++k2) f[k2] = static_cast<float>(o[k2]);
      std::fill(f + m, f + pred_obs_, 0.0f);
    }
  }
}

// ------------------------------------------------------------------- state

json MpeSimpleTagEnv::state() const {
  json s = json::object();
  s["env"] = kFamily;
  s["params"] = config_.to_json();
  s["step"] = step_;
  json agents = json::array();
  for (int i = 0; i < n_agents_; ++i)
    agents.push_back(json{{"p_pos", {pos(i)[0], pos(i)[1]}}, {"p_vel", {vel(i)[0], vel(i)[1]}}});
  s["agents"] = std::move(agents);
  json landmarks = json::array();
  for (int l = n_agents_; l < n_entities_; ++l) landmarks.push_back(json{{"p_pos", {pos(l)[0], pos(l)[1]}}});
  s["landmarks"] = std::move(landmarks);
  return s;
}

void MpeSimpleTagEnv::set_state(const json& s) {
  const std::string ctx = std::string(kFamily) + " state: ";
  if (!s.is_object()) throw Error(ctx + "must be an object, got " + std::string(s.type_name()));
  for (auto it = s.begin(); it != s.end(); ++it) {
    bool known = false;
    for (const char* k : kStateKeys) known = known || it.key() == k;
    if (!known)
      throw Error(ctx + "unknown key " + quoted(it.key()) + " (known: " + key_list(kStateKeys, std::size(kStateKeys)) +
                  ")");
  }
  for (const char* k : kStateKeys)
    if (!s.contains(k)) throw Error(ctx + "missing field " + quoted(k));
  if (!s["env"].is_string() || s["env"].get<std::string>() != kFamily)
    throw Error(ctx + "\"env\" must be \"" + kFamily + "\", got " + s["env"].dump());
  check_state_params(ctx, config_.to_json(), MpeTagConfig::from_json(s["params"]).to_json());
  const std::optional<int> step = json_integer<int>(s["step"]);
  if (!step || *step < 0) throw Error(ctx + "\"step\" must be a non-negative integer, got " + s["step"].dump());

  std::vector<double> pos(pos_.size(), 0.0), vel(vel_.size(), 0.0);
  const json& ja = s["agents"];
  if (!ja.is_array() || static_cast<int>(ja.size()) != n_agents_)
    throw Error(ctx + "\"agents\" must be a list of " + std::to_string(n_agents_) + " agents (" +
                std::to_string(config_.num_adversaries) + " predators, then " + std::to_string(config_.num_good) +
                " prey), got " + (ja.is_array() ? std::to_string(ja.size()) + " entries" : ja.dump()));
  for (int i = 0; i < n_agents_; ++i) {
    const json& a = ja[static_cast<std::size_t>(i)];
    const std::string name = "agents[" + std::to_string(i) + "]";
    if (!a.is_object()) throw Error(ctx + quoted(name) + " must be an object, got " + a.dump());
    for (auto it = a.begin(); it != a.end(); ++it)
      if (it.key() != "p_pos" && it.key() != "p_vel")
        throw Error(ctx + "unknown key " + quoted(name + "." + it.key()) + " (known: p_pos, p_vel)");
    for (const char* k : {"p_pos", "p_vel"})
      if (!a.contains(k)) throw Error(ctx + "missing field " + quoted(name + "." + k));
    read_vec2(a["p_pos"], ctx, name + ".p_pos", pos.data() + 2 * static_cast<std::size_t>(i));
    read_vec2(a["p_vel"], ctx, name + ".p_vel", vel.data() + 2 * static_cast<std::size_t>(i));
  }
  const json& jl = s["landmarks"];
  if (!jl.is_array() || static_cast<int>(jl.size()) != config_.num_obstacles)
    throw Error(ctx + "\"landmarks\" must be a list of " + std::to_string(config_.num_obstacles) +
                " landmarks, got " + (jl.is_array() ? std::to_string(jl.size()) + " entries" : jl.dump()));
  for (int l = 0; l < config_.num_obstacles; ++l) {
    const json& a = jl[static_cast<std::size_t>(l)];
    const std::string name = "landmarks[" + std::to_string(l) + "]";
    if (!a.is_object()) throw Error(ctx + quoted(name) + " must be an object, got " + a.dump());
    for (auto it = a.begin(); it != a.end(); ++it)
      if (it.key() != "p_pos") throw Error(ctx + "unknown key " + quoted(name + "." + it.key()) + " (known: p_pos)");
    if (!a.contains("p_pos")) throw Error(ctx + "missing field " + quoted(name + ".p_pos"));
    read_vec2(a["p_pos"], ctx, name + ".p_pos", pos.data() + 2 * static_cast<std::size_t>(n_agents_ + l));
  }
  // Upstream's contact force divides by the distance between the centres:
  // an agent on top of another entity has no defined step.
  auto entity_name = [this](int e) {
    return e < n_agents_ ? "agents[" + std::to_string(e) + "]" : "landmarks[" + std::to_string(e - n_agents_) + "]";
  };
  for (int a = 0; a < n_agents_; ++a)
    for (int b = a + 1; b < n_entities_; ++b)
      if (pos[2 * static_cast<std::size_t>(a)] == pos[2 * static_cast<std::size_t>(b)] &&
          pos[2 * static_cast<std::size_t>(a) + 1] == pos[2 * static_cast<std::size_t>(b) + 1])
        throw Error(ctx + quoted(entity_name(a) + ".p_pos") + " and " + quoted(entity_name(b) + ".p_pos") +
                    " are the same point " + json::array({pos[2 * static_cast<std::size_t>(a)],
                                                          pos[2 * static_cast<std::size_t>(a) + 1]}).dump() +
                    " (upstream's contact force divides by their distance)");

  // Commit.
  pos_ = std::move(pos);
  vel_ = std::move(vel);
  step_ = *step;
  std::fill(wrew_.begin(), wrew_.end(), 0.0);
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

}  // namespace seac::sim
