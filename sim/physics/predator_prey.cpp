// mj-predator-prey-v1: MPE's simple_tag in MuJoCo (see predator_prey.h for
// the step and why it is built this way). Rules, observations, rewards,
// resets and the state schema are the port's own code (sim/mpe/tag_common.h);
// the MPE velocity update is written in upstream's order of operations.
#include "sim/physics/predator_prey.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <nlohmann/json.hpp>

#include "sim/model_files.h"

namespace seac::sim {
namespace {

using nlohmann::json;
using physics::num;

constexpr const char* kFamily = "mj-predator-prey";
constexpr double kStep = 0.1;            // MPE's dt; the model's control_period must equal it
constexpr int kMaxEntities = 16;         // per kind

int substeps_of(double timestep) { return static_cast<int>(std::lround(kStep / timestep)); }

double custom_numeric(const mjModel* m, const char* name) {
  const int id = physics::require_id(m, mjOBJ_NUMERIC, name);
  return m->numeric_data[m->numeric_adr[id]];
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
  if (p.contains("reward")) c.reward = parse_mpe_reward(p["reward"], ctx + "reward");
  if (p.contains("prey")) c.prey = parse_prey_param(p["prey"], ctx + "prey");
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
              {"reward", mpe_reward_name(reward)},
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
  rules_ = TagRules(config_.num_adversaries, config_.num_good, config_.num_obstacles);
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

  pos_.assign(2 * static_cast<std::size_t>(n_entities_), 0.0);
  vel_.assign(2 * static_cast<std::size_t>(n_agents_), 0.0);
  u_.assign(2 * static_cast<std::size_t>(n_agents_), 0.0);
  box_.assign(2 * static_cast<std::size_t>(na), 0.0f);

  ActionSpace space;
  if (config_.control == physics::Control::kContinuous) {
    space.low = {-1.0f, -1.0f};  // MPE's u per axis; the force is accel * u
    space.high = {1.0f, 1.0f};
  } else {
    space.nvec = {kActions};
  }
  init_buffers(na, rules_.obs_space(), std::move(space));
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

void MjPredatorPreyEnv::read_world(double* p, double* v) const {
  for (int e = 0; e < n_entities_; ++e) entity_xy(e, p + 2 * static_cast<std::size_t>(e));
  for (int i = 0; i < n_agents_; ++i)
    for (int a = 0; a < 2; ++a) v[2 * static_cast<std::size_t>(i) + static_cast<std::size_t>(a)] = vel(i, a);
}

// simple_tag reset_world: agents uniform(-1, +1, 2), zero velocity; then
// landmarks uniform(-0.9, +0.9, 2); the port's draws in the port's order.
void MjPredatorPreyEnv::reset() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  rules_.reset_positions(rng_, pos_.data());
  for (int e = 0; e < n_entities_; ++e) {
    double* p = e < n_agents_ ? d->qpos + qadr_[static_cast<std::size_t>(e)]
                              : d->mocap_pos + 3 * landmark_mocap_[static_cast<std::size_t>(e - n_agents_)];
    for (int k = 0; k < 2; ++k) p[k] = pos_[2 * static_cast<std::size_t>(e) + static_cast<std::size_t>(k)];
  }
  mj_forward(m, d);
  restart(0);
}

// The episode goes on from `step` in the state just set: no rewards yet,
// neither done nor truncated, the observations of that state.
void MjPredatorPreyEnv::restart(int step) {
  step_ = step;
  rules_.clear_rewards();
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
    const int a = prey_action(kFamily, policy, k, world_obs(i), world_obs_size(i), rng_);
    mpe_action_u(&a, 1, u_.data() + 2 * static_cast<std::size_t>(i));
  }
}

void MjPredatorPreyEnv::step_discrete(const int* actions) {
  const int na = config_.num_adversaries;
  check_mpe_actions(kFamily, actions, na);
  mpe_action_u(actions, na, u_.data());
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
  return TagRules::is_collision(pa, radius(a), pb, radius(b));
}

// The port's rewards (sim/mpe/tag_common.cpp); the predators' as floats.
void MjPredatorPreyEnv::write_rewards() {
  read_world(pos_.data(), vel_.data());
  rules_.reward(config_.reward, pos_.data(), radius_.data());
  rules_.copy_rewards(num_agents(), rewards_mut());
}

// The port's observation of every agent; the predators' also as floats.
void MjPredatorPreyEnv::write_observations() {
  read_world(pos_.data(), vel_.data());
  rules_.observe(pos_.data(), vel_.data());
  for (int i = 0; i < num_agents(); ++i) rules_.copy_obs(i, obs_mut(i));
}

// ------------------------------------------------------------------- state

json MjPredatorPreyEnv::state() const {
  std::vector<double> p(pos_.size()), v(vel_.size());
  read_world(p.data(), v.data());
  return tag_state_json(kFamily, config_.to_json(), step_, rules_, p.data(), v.data());
}

void MjPredatorPreyEnv::set_state(const json& s) {
  const TagState st = read_tag_state(
      s, kFamily, config_.to_json(), [](const json& p) { return MjPredatorPreyConfig::from_json(p).to_json(); },
      rules_);

  // Commit.
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  const auto na = static_cast<std::size_t>(n_agents_);
  for (std::size_t i = 0; i < na; ++i)
    for (int k = 0; k < 2; ++k) {
      d->qpos[qadr_[i] + k] = st.pos[2 * i + static_cast<std::size_t>(k)];
      d->qvel[dadr_[i] + k] = st.vel[2 * i + static_cast<std::size_t>(k)];
    }
  for (std::size_t l = 0; l < landmark_mocap_.size(); ++l)
    for (int k = 0; k < 2; ++k)
      d->mocap_pos[3 * landmark_mocap_[l] + k] = st.pos[2 * (na + l) + static_cast<std::size_t>(k)];
  mj_forward(m, d);
  restart(st.step);
}

}  // namespace seac::sim
