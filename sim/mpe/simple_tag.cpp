// MPE's particle world and simple_tag, ported step by step from upstream
// (openai/multiagent-particle-envs, multiagent/core.py, environment.py,
// scenarios/simple_tag.py). Comments name the upstream function each piece
// mirrors. Arithmetic is float64 in upstream's order of operations, so that
// results agree with numpy's to the last bits; this file is compiled with
// -ffp-contract=off (sim/CMakeLists.txt) so that no multiply-add is fused.
#include "sim/mpe/simple_tag.h"

#include <algorithm>
#include <cmath>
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

int int_param(const json& p, const char* key, int lo, int hi) {
  const std::optional<int> v = json_integer<int>(p.at(key));
  if (!v || *v < lo || *v > hi)
    throw Error(std::string(kFamily) + " params: " + quoted(key) + " must be an integer in [" + std::to_string(lo) +
                ", " + std::to_string(hi) + "], got " + p.at(key).dump());
  return *v;
}

const char* learners_name(MpeLearners l) { return l == MpeLearners::kPredators ? "predators" : "all"; }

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
  reject_unknown_keys(p, ctx, "",
                      {"num_adversaries", "num_good", "num_obstacles", "max_cycles", "reward", "prey", "learners"});
  MpeTagConfig c;
  if (p.contains("num_adversaries")) c.num_adversaries = int_param(p, "num_adversaries", 1, kMaxEntities);
  if (p.contains("num_good")) c.num_good = int_param(p, "num_good", 1, kMaxEntities);
  if (p.contains("num_obstacles")) c.num_obstacles = int_param(p, "num_obstacles", 0, kMaxEntities);
  if (p.contains("max_cycles")) c.max_cycles = int_param(p, "max_cycles", 1, 1000000000);
  if (p.contains("reward")) c.reward = parse_mpe_reward(p["reward"], ctx + quoted("reward"));
  if (p.contains("prey")) c.prey = parse_prey_param(p["prey"], ctx + quoted("prey"));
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
              {"max_cycles", max_cycles},           {"reward", mpe_reward_name(reward)}, {"prey", prey_kind_name(prey)},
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
  rules_ = TagRules(config_.num_adversaries, config_.num_good, config_.num_obstacles);
  const int na = config_.num_adversaries;
  n_agents_ = rules_.num_agents();
  n_entities_ = rules_.num_entities();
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

  ActionSpace space;
  space.nvec = {kActions};
  const bool all = config_.learners == MpeLearners::kAll;
  init_buffers(all ? n_agents_ : na, rules_.obs_space(), std::move(space));
  if (!all) builtin_prey_ = make_prey_policy(config_.prey, prey_layout());
  reset(0);
}

void MpeSimpleTagEnv::seed(std::uint64_t s) { rng_.reseed(s); }

// simple_tag reset_world: agents uniform(-1, +1, 2), zero velocity; then
// landmarks uniform(-0.9, +0.9, 2).
void MpeSimpleTagEnv::reset() {
  rules_.reset_positions(rng_, pos_.data());
  std::fill(vel_.begin(), vel_.end(), 0.0);
  restart(0);
}

// The episode goes on from `step` in the state just set: no rewards yet,
// neither done nor truncated, the observations of that state.
void MpeSimpleTagEnv::restart(int step) {
  step_ = step;
  rules_.clear_rewards();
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
  check_mpe_actions(kFamily, actions, na);
  PreyPolicy* policy = prey_policy_ ? prey_policy_.get() : builtin_prey_.get();
  for (int k = 0; k < config_.num_good; ++k) {
    const int i = na + k;
    actions_[static_cast<std::size_t>(i)] = prey_action(kFamily, policy, k, world_obs(i), world_obs_size(i), rng_);
  }
  std::copy(actions, actions + na, actions_.begin());
  advance();
}

void MpeSimpleTagEnv::step_all(const int* actions) {
  check_mpe_actions(kFamily, actions, n_agents_);
  std::copy(actions, actions + n_agents_, actions_.begin());
  advance();
}

void MpeSimpleTagEnv::advance() {
  const int n = n_agents_;
  // environment.py _set_action (one-hot input): u[0] += a[1] - a[2],
  // u[1] += a[3] - a[4], u *= accel; core.py apply_action_force: no noise.
  mpe_action_u(actions_.data(), n, force_.data());
  for (int i = 0; i < n; ++i) {
    const double s = accel_[static_cast<std::size_t>(i)];
    double* f = force_.data() + 2 * static_cast<std::size_t>(i);
    f[0] = f[0] * s + 0.0;
    f[1] = f[1] * s + 0.0;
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

// simple_tag's rewards (sim/mpe/tag_common.cpp); every learner's as floats.
void MpeSimpleTagEnv::write_rewards() {
  rules_.reward(config_.reward, pos_.data(), size_.data());
  rules_.copy_rewards(num_agents(), rewards_mut());
}

// simple_tag observation, every agent; the learners' also as floats (a
// prey's row, learners=all, is its observation, then zeros).
void MpeSimpleTagEnv::write_observations() {
  rules_.observe(pos_.data(), vel_.data());
  for (int i = 0; i < num_agents(); ++i) rules_.copy_obs(i, obs_mut(i));
}

// ------------------------------------------------------------------- state

json MpeSimpleTagEnv::state() const {
  return tag_state_json(kFamily, config_.to_json(), step_, rules_, pos_.data(), vel_.data());
}

void MpeSimpleTagEnv::set_state(const json& s) {
  const std::string ctx = std::string(kFamily) + " state: ";
  TagState st = read_tag_state(s, kFamily, config_.to_json(),
                               [](const json& p) { return MpeTagConfig::from_json(p).to_json(); }, rules_);
  const std::vector<double>& pos = st.pos;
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

  // Commit (landmark velocities stay 0).
  pos_ = std::move(st.pos);
  std::copy(st.vel.begin(), st.vel.end(), vel_.begin());
  restart(st.step);
}

}  // namespace seac::sim
