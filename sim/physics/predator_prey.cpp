// mj-predator-prey-v1: MPE's simple_tag in MuJoCo (see predator_prey.h for
// the step and why it is built this way). Rules, observations and the state
// schema follow sim/mpe/simple_tag.cpp piece by piece; the MPE velocity
// update is written in upstream's order of operations.
#include "sim/physics/predator_prey.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "sim/json_int.h"
#include "sim/model_files.h"

namespace seac::sim {
namespace {

using nlohmann::json;
using physics::num;

constexpr const char* kFamily = "mj-predator-prey";
constexpr double kStep = 0.1;            // MPE's dt; the model's control_period must equal it
constexpr int kMaxEntities = 16;         // per kind
constexpr double kMaxCoordinate = 1e9;   // |position|, |velocity| accepted by set_state

const char* const kParamKeys[] = {"num_adversaries", "num_good", "num_obstacles", "max_cycles",
                                  "reward",          "prey",     "timestep",      "control"};
const char* const kStateKeys[] = {"env", "params", "step", "agents", "landmarks"};

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

int substeps_of(double timestep) { return static_cast<int>(std::lround(kStep / timestep)); }

double custom_numeric(const mjModel* m, const char* name) {
  const int id = physics::require_id(m, mjOBJ_NUMERIC, name);
  return m->numeric_data[m->numeric_adr[id]];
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

void check_keys(const json& o, const std::string& ctx, const std::string& name,
                std::initializer_list<const char*> keys) {
  if (!o.is_object()) throw Error(ctx + quoted(name) + " must be an object, got " + o.dump());
  std::string list;
  for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
  for (auto it = o.begin(); it != o.end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
      throw Error(ctx + "unknown key " + quoted(name + "." + it.key()) + " (known: " + list + ")");
  for (const char* k : keys)
    if (!o.contains(k)) throw Error(ctx + "missing field " + quoted(name + "." + k));
}

}  // namespace

// ------------------------------------------------------------------ config

MjPredatorPreyConfig MjPredatorPreyConfig::from_json(const json& p) {
  physics::reject_unknown(p, {"num_adversaries", "num_good", "num_obstacles", "max_cycles", "reward", "prey",
                              "timestep", "control"},
                          kFamily);
  const std::string ctx = std::string(kFamily) + " params: ";
  MjPredatorPreyConfig c;
  physics::read_int(p, "num_adversaries", c.num_adversaries, kFamily);
  physics::read_int(p, "num_good", c.num_good, kFamily);
  physics::read_int(p, "num_obstacles", c.num_obstacles, kFamily);
  physics::read_int(p, "max_cycles", c.max_cycles, kFamily);
  if (p.contains("reward")) {
    const json& r = p["reward"];
    if (r == "sparse") c.reward = MpeReward::kSparse;
    else if (r == "dense") c.reward = MpeReward::kDense;
    else throw Error(ctx + "reward must be \"sparse\" or \"dense\", got " + r.dump());
  }
  if (p.contains("prey")) {
    const json& r = p["prey"];
    const std::optional<PreyKind> k = r.is_string() ? parse_prey_kind(r.get<std::string>()) : std::nullopt;
    if (!k) throw Error(ctx + "prey must be " + prey_kind_names() + ", got " + r.dump());
    c.prey = *k;
  }
  physics::read_double(p, "timestep", c.timestep, kFamily);
  physics::read_control(p, c.control, kFamily);
  c.validate();
  return c;
}

json MjPredatorPreyConfig::to_json() const {
  return json{{"num_adversaries", num_adversaries},
              {"num_good", num_good},
              {"num_obstacles", num_obstacles},
              {"max_cycles", max_cycles},
              {"reward", reward == MpeReward::kSparse ? "sparse" : "dense"},
              {"prey", prey_kind_name(prey)},
              {"timestep", timestep},
              {"control", physics::control_name(control)}};
}

void MjPredatorPreyConfig::validate() const {
  const std::string f = std::string(kFamily) + " params: ";
  auto check = [&](const char* key, int v, int lo, int hi) {
    if (v < lo || v > hi)
      throw Error(f + key + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                  std::to_string(v));
  };
  check("num_adversaries", num_adversaries, 1, kMaxEntities);
  check("num_good", num_good, 1, kMaxEntities);
  check("num_obstacles", num_obstacles, 0, kMaxEntities);
  check("max_cycles", max_cycles, 1, 1000000000);
  if (!(timestep > 0.0 && timestep <= kStep))
    throw Error(f + "timestep must be in (0, 0.1], got " + num(timestep));
  const int n = substeps_of(timestep);
  if (std::abs(n * timestep - kStep) > 1e-9)
    throw Error(f + "timestep must divide the 0.1 s step, got " + num(timestep));
}

// ------------------------------------------------------------------- scene

std::string MjPredatorPreyEnv::scene_xml(const MjPredatorPreyConfig& c) {
  const std::string predator = read_model_file("predator/predator.xml");
  const std::string prey = read_model_file("prey/prey.xml");
  const std::string obstacle = read_model_file("obstacle/obstacle.xml");
  std::string bodies;
  for (int i = 0; i < c.num_adversaries; ++i)
    bodies += physics::fill_template(predator, {{"name", "predator" + std::to_string(i)}}, "predator/predator.xml");
  for (int k = 0; k < c.num_good; ++k)
    bodies += physics::fill_template(prey, {{"name", "prey" + std::to_string(k)}}, "prey/prey.xml");
  for (int k = 0; k < c.num_obstacles; ++k)
    bodies += physics::fill_template(obstacle, {{"name", "obstacle" + std::to_string(k)}}, "obstacle/obstacle.xml");
  // Contacts: a sphere in the plane touches at most a handful of others.
  const int n = c.num_adversaries + c.num_good + c.num_obstacles;
  return physics::fill_template(read_model_file("predator_prey/scene.xml"),
                                {{"timestep", num(c.timestep)},
                                 {"bodies", bodies},
                                 {"nconmax", std::to_string(20 + 6 * n)},
                                 {"njmax", std::to_string(20 + 6 * n)}},
                                "predator_prey/scene.xml");
}

// --------------------------------------------------------------------- env

MjPredatorPreyEnv::MjPredatorPreyEnv(MjPredatorPreyConfig config) : config_(std::move(config)) {
  config_.validate();
  model_ = physics::load_model_from_string(scene_xml(config_), "predator_prey/scene.xml");
  data_ = physics::make_data(model_.get());
  const mjModel* m = model_.get();
  substeps_ = substeps_of(config_.timestep);
  const int na = config_.num_adversaries, ng = config_.num_good, nl = config_.num_obstacles;
  n_agents_ = na + ng;
  n_entities_ = n_agents_ + nl;
  dt_ = custom_numeric(m, "control_period");
  damping_ = custom_numeric(m, "damping");
  if (std::abs(dt_ - kStep) > 1e-12)
    throw Error("predator_prey model: control_period must be MPE's 0.1 s, got " + num(dt_));
  for (int i = 0; i < n_agents_; ++i) {
    const bool prey = i >= na;
    const std::string name = prey ? "prey" + std::to_string(i - na) : "predator" + std::to_string(i);
    const int jx = physics::require_id(m, mjOBJ_JOINT, name + "_x");
    const int jy = physics::require_id(m, mjOBJ_JOINT, name + "_y");
    if (m->jnt_type[jx] != mjJNT_SLIDE || m->jnt_type[jy] != mjJNT_SLIDE ||
        m->jnt_dofadr[jy] != m->jnt_dofadr[jx] + 1 || m->jnt_qposadr[jy] != m->jnt_qposadr[jx] + 1)
      throw Error("predator_prey model: " + name + " needs two consecutive slide joints");
    qadr_.push_back(m->jnt_qposadr[jx]);
    dadr_.push_back(m->jnt_dofadr[jx]);
    const int g = physics::require_id(m, mjOBJ_GEOM, name);
    radius_.push_back(m->geom_size[3 * g]);
    mass_.push_back(m->body_mass[m->geom_bodyid[g]]);
    accel_.push_back(custom_numeric(m, prey ? "prey_accel" : "predator_accel"));
    max_speed_.push_back(custom_numeric(m, prey ? "prey_max_speed" : "predator_max_speed"));
  }
  for (int k = 0; k < nl; ++k) {
    const int b = physics::require_id(m, mjOBJ_BODY, "obstacle" + std::to_string(k));
    landmark_mocap_.push_back(m->body_mocapid[b]);
    radius_.push_back(m->geom_size[3 * m->body_geomadr[b]]);
  }

  pred_obs_ = 4 + 2 * nl + 2 * (n_agents_ - 1) + 2 * ng;
  prey_obs_ = pred_obs_ - 2;
  obs_offset_.resize(static_cast<std::size_t>(n_agents_));
  std::size_t off = 0;
  for (int i = 0; i < n_agents_; ++i) {
    obs_offset_[static_cast<std::size_t>(i)] = off;
    off += static_cast<std::size_t>(world_obs_size(i));
  }
  wobs_.assign(off, 0.0);
  wrew_.assign(static_cast<std::size_t>(n_agents_), 0.0);
  u_.assign(2 * static_cast<std::size_t>(n_agents_), 0.0);
  box_.assign(2 * static_cast<std::size_t>(na), 0.0f);

  const float inf = std::numeric_limits<float>::infinity();
  BoxSpace box{std::vector<float>(static_cast<std::size_t>(pred_obs_), -inf),
               std::vector<float>(static_cast<std::size_t>(pred_obs_), inf)};
  ActionSpace space;
  if (config_.control == physics::Control::kContinuous) {
    space.low = {-1.0f, -1.0f};  // MPE's u per axis; the force is accel * u
    space.high = {1.0f, 1.0f};
  } else {
    space.nvec = {kActions};
  }
  init_buffers(na, std::move(box), std::move(space));
  builtin_prey_ = make_prey_policy(config_.prey, prey_layout());
  reset(0);
}

void MjPredatorPreyEnv::seed(std::uint64_t s) { rng_.reseed(s); }

double MjPredatorPreyEnv::pos(int i, int axis) const { return data_->qpos[qadr_[static_cast<std::size_t>(i)] + axis]; }
double MjPredatorPreyEnv::vel(int i, int axis) const { return data_->qvel[dadr_[static_cast<std::size_t>(i)] + axis]; }
double MjPredatorPreyEnv::landmark_pos(int k, int axis) const {
  return data_->mocap_pos[3 * landmark_mocap_[static_cast<std::size_t>(k)] + axis];
}

void MjPredatorPreyEnv::entity_xy(int e, double* out) const {
  for (int a = 0; a < 2; ++a) out[a] = e < n_agents_ ? pos(e, a) : landmark_pos(e - n_agents_, a);
}

// simple_tag reset_world: agents uniform(-1, +1, 2), zero velocity; then
// landmarks uniform(-0.9, +0.9, 2); the port's draws in the port's order.
void MjPredatorPreyEnv::reset() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  for (int e = 0; e < n_entities_; ++e) {
    const double lim = e < n_agents_ ? 1.0 : 0.9;
    double* p = e < n_agents_ ? d->qpos + qadr_[static_cast<std::size_t>(e)]
                              : d->mocap_pos + 3 * landmark_mocap_[static_cast<std::size_t>(e - n_agents_)];
    for (int k = 0; k < 2; ++k) p[k] = -lim + (lim - -lim) * rng_.uniform();
  }
  mj_forward(m, d);
  step_ = 0;
  std::fill(wrew_.begin(), wrew_.end(), 0.0);
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

void MjPredatorPreyEnv::prey_actions() {
  const int na = config_.num_adversaries;
  PreyPolicy* policy = prey_policy_ ? prey_policy_.get() : builtin_prey_.get();
  for (int k = 0; k < config_.num_good; ++k) {
    const int i = na + k;
    int a = 0;
    if (policy) {
      a = policy->act(k, world_obs(i), prey_obs_, rng_);
      if (a < 0 || a >= kActions)
        throw Error(std::string(kFamily) + ": the prey policy chose action " + std::to_string(a) + " for prey " +
                    std::to_string(k) + " (valid 0.." + std::to_string(kActions - 1) + ")");
    }
    // environment.py _set_action, one-hot: u = (a[1] - a[2], a[3] - a[4]).
    u_[2 * static_cast<std::size_t>(i)] = 0.0 + ((a == 1 ? 1.0 : 0.0) - (a == 2 ? 1.0 : 0.0));
    u_[2 * static_cast<std::size_t>(i) + 1] = 0.0 + ((a == 3 ? 1.0 : 0.0) - (a == 4 ? 1.0 : 0.0));
  }
}

void MjPredatorPreyEnv::step_discrete(const int* actions) {
  const int na = config_.num_adversaries;
  for (int i = 0; i < na; ++i)
    if (actions[i] < 0 || actions[i] >= kActions)
      throw Error(std::string(kFamily) + ": action of agent " + std::to_string(i) + " is out of range: " +
                  std::to_string(actions[i]) + " (valid 0.." + std::to_string(kActions - 1) + ")");
  for (int i = 0; i < na; ++i) {
    const int a = actions[i];
    u_[2 * static_cast<std::size_t>(i)] = 0.0 + ((a == 1 ? 1.0 : 0.0) - (a == 2 ? 1.0 : 0.0));
    u_[2 * static_cast<std::size_t>(i) + 1] = 0.0 + ((a == 3 ? 1.0 : 0.0) - (a == 4 ? 1.0 : 0.0));
  }
  prey_actions();
  advance();
}

void MjPredatorPreyEnv::step_box(const float* actions) {
  // Clipped to the Box [-1, 1]^2; NaN or infinity throws naming agent and component.
  clip_to_box(actions, box_.data());
  for (std::size_t k = 0; k < box_.size(); ++k) u_[k] = static_cast<double>(box_[k]);
  prey_actions();
  advance();
}

void MjPredatorPreyEnv::advance() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  const double h = m->opt.timestep;
  // MPE's velocity update without contact forces (core.py integrate_state
  // with p_force = accel * u): damping, the action force, the speed clip.
  // The generalized force that makes the first substep reach it.
  mju_zero(d->qfrc_applied, m->nv);
  for (int i = 0; i < n_agents_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double* v = d->qvel + dadr_[ui];
    const double s = accel_[ui], mass = mass_[ui];
    double w[2];
    for (int k = 0; k < 2; ++k) {
      const double f = u_[2 * ui + static_cast<std::size_t>(k)] * s + 0.0;
      w[k] = v[k] * (1 - damping_);
      w[k] += (f / mass) * dt_;
    }
    const double speed = std::sqrt(w[0] * w[0] + w[1] * w[1]);
    if (speed > max_speed_[ui]) {
      w[0] = w[0] / speed * max_speed_[ui];
      w[1] = w[1] / speed * max_speed_[ui];
    }
    for (int k = 0; k < 2; ++k) d->qfrc_applied[dadr_[ui] + k] = mass * (w[k] - v[k]) / h;
  }
  mj_step(m, d);
  mju_zero(d->qfrc_applied, m->nv);
  for (int s = 1; s < substeps_; ++s) mj_step(m, d);
  ++step_;
  write_rewards();
  write_observations();
  set_done(false);
  set_truncated(step_ >= config_.max_cycles);
}

// simple_tag is_collision: centre distance below the sum of radii.
bool MjPredatorPreyEnv::is_collision(int a, int b) const {
  double pa[2], pb[2];
  entity_xy(a, pa);
  entity_xy(b, pb);
  const double dx = pa[0] - pb[0], dy = pa[1] - pb[1];
  const double dist = std::sqrt(dx * dx + dy * dy);
  return dist < radius(a) + radius(b);
}

// The port's rewards (sim/mpe/simple_tag.cpp write_rewards).
void MjPredatorPreyEnv::write_rewards() {
  const int na = config_.num_adversaries, n = n_agents_;
  int pairs = 0, caught = 0;
  for (int g = na; g < n; ++g) {
    int touching = 0;
    for (int a = 0; a < na; ++a) touching += is_collision(g, a) ? 1 : 0;
    pairs += touching;
    caught += touching >= 2 ? 1 : 0;
    double r = 0.0;
    for (int t = 0; t < touching; ++t) r -= 10;
    r -= MpeSimpleTagEnv::bound(std::fabs(pos(g, 0)));
    r -= MpeSimpleTagEnv::bound(std::fabs(pos(g, 1)));
    wrew_[static_cast<std::size_t>(g)] = r;
  }
  float* out = rewards_mut();
  for (int a = 0; a < na; ++a) {
    double r = 0.0;
    if (config_.reward == MpeReward::kDense) {
      for (int t = 0; t < pairs; ++t) r += 10;
    } else {
      r = static_cast<double>(caught);
      r -= MpeSimpleTagEnv::bound(std::fabs(pos(a, 0)));
      r -= MpeSimpleTagEnv::bound(std::fabs(pos(a, 1)));
    }
    wrew_[static_cast<std::size_t>(a)] = r;
    out[a] = static_cast<float>(r);
  }
}

// simple_tag observation of every agent; the predators' also as floats.
void MjPredatorPreyEnv::write_observations() {
  const int na = config_.num_adversaries, n = n_agents_;
  for (int i = 0; i < n; ++i) {
    double* o = wobs_.data() + obs_offset_[static_cast<std::size_t>(i)];
    const double px = pos(i, 0), py = pos(i, 1);
    int m = 0;
    o[m++] = vel(i, 0);
    o[m++] = vel(i, 1);
    o[m++] = px;
    o[m++] = py;
    for (int l = 0; l < config_.num_obstacles; ++l) {
      o[m++] = landmark_pos(l, 0) - px;
      o[m++] = landmark_pos(l, 1) - py;
    }
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      o[m++] = pos(j, 0) - px;
      o[m++] = pos(j, 1) - py;
    }
    for (int j = na; j < n; ++j) {
      if (j == i) continue;
      o[m++] = vel(j, 0);
      o[m++] = vel(j, 1);
    }
    if (i < na) {
      float* f = obs_mut(i);
      for (int k = 0; k < m; ++k) f[k] = static_cast<float>(o[k]);
    }
  }
}

// ------------------------------------------------------------------- state

json MjPredatorPreyEnv::state() const {
  json s = json::object();
  s["env"] = kFamily;
  s["params"] = config_.to_json();
  s["step"] = step_;
  json agents = json::array();
  for (int i = 0; i < n_agents_; ++i)
    agents.push_back(json{{"p_pos", {pos(i, 0), pos(i, 1)}}, {"p_vel", {vel(i, 0), vel(i, 1)}}});
  s["agents"] = std::move(agents);
  json landmarks = json::array();
  for (int l = 0; l < config_.num_obstacles; ++l)
    landmarks.push_back(json{{"p_pos", {landmark_pos(l, 0), landmark_pos(l, 1)}}});
  s["landmarks"] = std::move(landmarks);
  return s;
}

void MjPredatorPreyEnv::set_state(const json& s) {
  const std::string ctx = std::string(kFamily) + " state: ";
  if (!s.is_object()) throw Error(ctx + "must be an object, got " + std::string(s.type_name()));
  std::string known;
  for (const char* k : kStateKeys) known += (known.empty() ? "" : ", ") + std::string(k);
  for (auto it = s.begin(); it != s.end(); ++it)
    if (std::none_of(std::begin(kStateKeys), std::end(kStateKeys), [&](const char* k) { return it.key() == k; }))
      throw Error(ctx + "unknown key " + quoted(it.key()) + " (known: " + known + ")");
  for (const char* k : kStateKeys)
    if (!s.contains(k)) throw Error(ctx + "missing field " + quoted(k));
  if (!s["env"].is_string() || s["env"].get<std::string>() != kFamily)
    throw Error(ctx + "\"env\" must be \"" + kFamily + "\", got " + s["env"].dump());
  check_state_params(ctx, config_.to_json(), MjPredatorPreyConfig::from_json(s["params"]).to_json());
  const std::optional<int> step = json_integer<int>(s["step"]);
  if (!step || *step < 0) throw Error(ctx + "\"step\" must be a non-negative integer, got " + s["step"].dump());

  const auto na = static_cast<std::size_t>(n_agents_);
  std::vector<double> p(2 * na), v(2 * na), lm(2 * static_cast<std::size_t>(config_.num_obstacles));
  const json& ja = s["agents"];
  if (!ja.is_array() || static_cast<int>(ja.size()) != n_agents_)
    throw Error(ctx + "\"agents\" must be a list of " + std::to_string(n_agents_) + " agents (" +
                std::to_string(config_.num_adversaries) + " predators, then " + std::to_string(config_.num_good) +
                " prey), got " + (ja.is_array() ? std::to_string(ja.size()) + " entries" : ja.dump()));
  for (std::size_t i = 0; i < na; ++i) {
    const std::string name = "agents[" + std::to_string(i) + "]";
    check_keys(ja[i], ctx, name, {"p_pos", "p_vel"});
    read_vec2(ja[i]["p_pos"], ctx, name + ".p_pos", p.data() + 2 * i);
    read_vec2(ja[i]["p_vel"], ctx, name + ".p_vel", v.data() + 2 * i);
  }
  const json& jl = s["landmarks"];
  if (!jl.is_array() || static_cast<int>(jl.size()) != config_.num_obstacles)
    throw Error(ctx + "\"landmarks\" must be a list of " + std::to_string(config_.num_obstacles) +
                " landmarks, got " + (jl.is_array() ? std::to_string(jl.size()) + " entries" : jl.dump()));
  for (std::size_t l = 0; l < lm.size() / 2; ++l) {
    const std::string name = "landmarks[" + std::to_string(l) + "]";
    check_keys(jl[l], ctx, name, {"p_pos"});
    read_vec2(jl[l]["p_pos"], ctx, name + ".p_pos", lm.data() + 2 * l);
  }

  // Commit.
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  for (std::size_t i = 0; i < na; ++i)
    for (int k = 0; k < 2; ++k) {
      d->qpos[qadr_[i] + k] = p[2 * i + static_cast<std::size_t>(k)];
      d->qvel[dadr_[i] + k] = v[2 * i + static_cast<std::size_t>(k)];
    }
  for (std::size_t l = 0; l < lm.size() / 2; ++l)
    for (int k = 0; k < 2; ++k) d->mocap_pos[3 * landmark_mocap_[l] + k] = lm[2 * l + static_cast<std::size_t>(k)];
  mj_forward(m, d);
  step_ = *step;
  std::fill(wrew_.begin(), wrew_.end(), 0.0);
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

}  // namespace seac::sim
