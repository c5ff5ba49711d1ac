#include "sim/physics/predator_prey.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <nlohmann/json.hpp>

#include "sim/adapter/particle_actions.h"
#include "sim/physics/params.h"

namespace seac::sim {
namespace {

using nlohmann::json;
using physics::num;

constexpr const char* kFamily = "mj-predator-prey";
constexpr double kControlPeriod = 0.1;  // MPE dt (also in the scene's custom numeric)

double custom_numeric(const mjModel* m, const char* name) {
  const int id = physics::require_id(m, mjOBJ_NUMERIC, name);
  return m->numeric_data[m->numeric_adr[id]];
}

int substeps_of(double timestep) {
  return static_cast<int>(std::lround(kControlPeriod / timestep));
}

// simple_tag's `bound` beyond the arena edge, for one coordinate.
double border_penalty(double x, double edge) {
  const double a = std::abs(x);
  if (a <= edge) return 0.0;
  return std::min(std::exp(2.0 * a - 2.0 * edge), 10.0);
}

}  // namespace

// ------------------------------------------------------------------ config

MjPredatorPreyConfig MjPredatorPreyConfig::from_json(const json& p) {
  physics::reject_unknown(p, {"n_predators", "n_obstacles", "max_cycles", "prey_speed",
                              "boundary_penalty", "timestep", "control"},
                          kFamily);
  MjPredatorPreyConfig c;
  physics::read_int(p, "n_predators", c.n_predators, kFamily);
  physics::read_int(p, "n_obstacles", c.n_obstacles, kFamily);
  physics::read_int(p, "max_cycles", c.max_cycles, kFamily);
  physics::read_double(p, "prey_speed", c.prey_speed, kFamily);
  physics::read_double(p, "boundary_penalty", c.boundary_penalty, kFamily);
  physics::read_double(p, "timestep", c.timestep, kFamily);
  physics::read_control(p, c.control, kFamily);
  c.validate();
  return c;
}

json MjPredatorPreyConfig::to_json() const {
  return json{{"n_predators", n_predators}, {"n_obstacles", n_obstacles},
              {"max_cycles", max_cycles},   {"prey_speed", prey_speed},
              {"boundary_penalty", boundary_penalty}, {"timestep", timestep},
              {"control", physics::control_name(control)}};
}

void MjPredatorPreyConfig::validate() const {
  const std::string f = std::string(kFamily) + " params: ";
  if (n_predators < 2 || n_predators > 16)
    throw Error(f + "n_predators must be in [2, 16] (a catch needs two), got " + std::to_string(n_predators));
  if (n_obstacles < 0 || n_obstacles > 16)
    throw Error(f + "n_obstacles must be in [0, 16], got " + std::to_string(n_obstacles));
  if (max_cycles < 1) throw Error(f + "max_cycles must be >= 1, got " + std::to_string(max_cycles));
  if (!(prey_speed > 0.0 && prey_speed <= 1.0))
    throw Error(f + "prey_speed must be in (0, 1], got " + num(prey_speed));
  if (!(boundary_penalty >= 0.0 && std::isfinite(boundary_penalty)))
    throw Error(f + "boundary_penalty must be a finite number >= 0, got " + num(boundary_penalty));
  if (!(timestep > 0.0 && timestep <= kControlPeriod))
    throw Error(f + "timestep must be in (0, 0.1], got " + num(timestep));
  const int n = substeps_of(timestep);
  if (std::abs(n * timestep - kControlPeriod) > 1e-9)
    throw Error(f + "timestep must divide the 0.1 s control period, got " + num(timestep));
}

// ------------------------------------------------------------------- scene

std::string MjPredatorPreyEnv::scene_xml(const MjPredatorPreyConfig& c) {
  const std::string predator = physics::read_model_file("predator/predator.xml");
  const std::string predator_act = physics::read_model_file("predator/actuators.xml");
  const std::string prey = physics::read_model_file("prey/prey.xml");
  const std::string prey_act = physics::read_model_file("prey/actuators.xml");
  const std::string obstacle = physics::read_model_file("obstacle/obstacle.xml");
  std::string bodies, actuators;
  for (int i = 0; i < c.n_predators; ++i) {
    const std::map<std::string, std::string> v{{"name", "predator" + std::to_string(i)}};
    bodies += physics::fill_template(predator, v, "predator/predator.xml");
    actuators += physics::fill_template(predator_act, v, "predator/actuators.xml");
  }
  {
    const std::map<std::string, std::string> v{{"name", "prey0"}};
    bodies += physics::fill_template(prey, v, "prey/prey.xml");
    actuators += physics::fill_template(prey_act, v, "prey/actuators.xml");
  }
  for (int k = 0; k < c.n_obstacles; ++k)
    bodies += physics::fill_template(obstacle, {{"name", "obstacle" + std::to_string(k)}}, "obstacle/obstacle.xml");
  return physics::fill_template(physics::read_model_file("predator_prey/scene.xml"),
                                {{"timestep", num(c.timestep)}, {"bodies", bodies}, {"actuators", actuators}},
                                "predator_prey/scene.xml");
}

// --------------------------------------------------------------------- env

MjPredatorPreyEnv::MjPredatorPreyEnv(MjPredatorPreyConfig config) : config_(std::move(config)) {
  config_.validate();
  model_ = physics::load_model_from_string(scene_xml(config_), "predator_prey/scene.xml");
  data_ = physics::make_data(model_.get());
  const mjModel* m = model_.get();
  substeps_ = substeps_of(config_.timestep);
  entities_ = config_.n_predators + 1;
  for (int e = 0; e < entities_; ++e) {
    const bool is_prey = e == config_.n_predators;
    const std::string name = is_prey ? "prey0" : "predator" + std::to_string(e);
    const int jx = physics::require_id(m, mjOBJ_JOINT, name + "_x");
    const int jy = physics::require_id(m, mjOBJ_JOINT, name + "_y");
    if (m->jnt_dofadr[jy] != m->jnt_dofadr[jx] + 1 || m->jnt_type[jx] != mjJNT_SLIDE)
      throw Error("predator_prey model: " + name + " needs two consecutive slide joints");
    qadr_.push_back(m->jnt_qposadr[jx]);
    dadr_.push_back(m->jnt_dofadr[jx]);
    const int ax = physics::require_id(m, mjOBJ_ACTUATOR, name + "_x");
    const int ay = physics::require_id(m, mjOBJ_ACTUATOR, name + "_y");
    if (ay != ax + 1) throw Error("predator_prey model: " + name + " needs consecutive x, y motors");
    act_.push_back(ax);
    const int g = physics::require_id(m, mjOBJ_GEOM, name);
    radius_.push_back(m->geom_size[3 * g]);
    const int b = m->geom_bodyid[g];
    accel_.push_back(m->actuator_gear[6 * ax] / m->body_mass[b]);
    max_speed_.push_back(custom_numeric(m, is_prey ? "prey_max_speed" : "predator_max_speed") *
                         (is_prey ? config_.prey_speed : 1.0));
  }
  for (int k = 0; k < config_.n_obstacles; ++k) {
    const int b = physics::require_id(m, mjOBJ_BODY, "obstacle" + std::to_string(k));
    obstacle_mocap_.push_back(m->body_mocapid[b]);
    radius_.push_back(m->geom_size[3 * m->body_geomadr[b]]);
  }
  arena_ = custom_numeric(m, "arena_half_width");

  const int obs = 4 + 2 * config_.n_obstacles + 2 * config_.n_predators + 2;
  const float inf = std::numeric_limits<float>::infinity();
  BoxSpace space{std::vector<float>(static_cast<std::size_t>(obs), -inf),
                 std::vector<float>(static_cast<std::size_t>(obs), inf)};
  init_buffers(config_.n_predators, std::move(space),
               config_.control == physics::Control::kContinuous
                   ? physics::actuator_box(m, act_[0], 2, kFamily)
                   : ActionSpace{{adapter::kParticleActions}, {}, {}});
  controls_.assign(static_cast<std::size_t>(2 * config_.n_predators), 0.0f);
  placed_.reserve(static_cast<std::size_t>(3 * (entities_ + config_.n_obstacles)));
  reset();
}

void MjPredatorPreyEnv::seed(std::uint64_t s) { rng_.reseed(s); }

double MjPredatorPreyEnv::pos(int e, int axis) const { return data_->qpos[qadr_[static_cast<std::size_t>(e)] + axis]; }
double MjPredatorPreyEnv::vel(int e, int axis) const { return data_->qvel[dadr_[static_cast<std::size_t>(e)] + axis]; }
double MjPredatorPreyEnv::obstacle_pos(int k, int axis) const {
  return data_->mocap_pos[3 * obstacle_mocap_[static_cast<std::size_t>(k)] + axis];
}
double MjPredatorPreyEnv::radius(int e) const { return radius_[static_cast<std::size_t>(e)]; }

void MjPredatorPreyEnv::reset() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  // simple_tag reset_world: landmarks uniform in [-0.9, 0.9]^2, agents in
  // [-1, 1]^2, at rest. Unlike MPE, a draw that overlaps an earlier body is
  // drawn again (MuJoCo would resolve a deep overlap with a violent push).
  std::vector<double>& placed_xy = placed_;  // x, y, radius of bodies placed so far
  placed_xy.clear();
  auto draw = [&](double half, double r, double* out) {
    for (int attempt = 0;; ++attempt) {
      const double x = half * (2.0 * rng_.uniform() - 1.0);
      const double y = half * (2.0 * rng_.uniform() - 1.0);
      bool free = true;
      for (std::size_t j = 0; j < placed_xy.size(); j += 3) {
        const double dx = x - placed_xy[j], dy = y - placed_xy[j + 1], rr = r + placed_xy[j + 2];
        free = free && dx * dx + dy * dy > rr * rr;
      }
      if (free || attempt == 1000) {
        out[0] = x;
        out[1] = y;
        placed_xy.insert(placed_xy.end(), {x, y, r});
        return;
      }
    }
  };
  for (int k = 0; k < config_.n_obstacles; ++k)
    draw(0.9, radius(entities_ + k), d->mocap_pos + 3 * obstacle_mocap_[static_cast<std::size_t>(k)]);
  for (int e = 0; e < entities_; ++e) draw(1.0, radius(e), d->qpos + qadr_[static_cast<std::size_t>(e)]);
  mj_forward(m, d);
  steps_ = 0;
  caught_ = false;
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

void MjPredatorPreyEnv::apply_controls(int e, double ux, double uy) {
  const double vx = vel(e, 0), vy = vel(e, 1);
  const double speed2 = vx * vx + vy * vy;
  const double vmax = max_speed_[static_cast<std::size_t>(e)];
  if (speed2 > vmax * vmax) {
    // Speed governor: no push along the motion while over the cap.
    const double along = ux * vx + uy * vy;
    if (along > 0.0) {
      ux -= along * vx / speed2;
      uy -= along * vy / speed2;
    }
  }
  const double scale = e == config_.n_predators ? config_.prey_speed : 1.0;
  mjData* d = data_.get();
  const int a = act_[static_cast<std::size_t>(e)];
  d->ctrl[a] = std::clamp(ux * scale, -1.0, 1.0);
  d->ctrl[a + 1] = std::clamp(uy * scale, -1.0, 1.0);
}

void MjPredatorPreyEnv::prey_controls(double* u) const {
  const int p = config_.n_predators;
  const double px = pos(p, 0), py = pos(p, 1);
  double fx = 0.0, fy = 0.0;
  for (int i = 0; i < p; ++i) {
    const double dx = px - pos(i, 0), dy = py - pos(i, 1);
    const double d2 = std::max(dx * dx + dy * dy, 1e-6);
    fx += dx / d2;
    fy += dy / d2;
  }
  // Border push: 1 / gap, pointing inwards, from each of the four edges.
  const double margin = 0.05;
  fx += 1.0 / std::max(arena_ + px, margin) - 1.0 / std::max(arena_ - px, margin);
  fy += 1.0 / std::max(arena_ + py, margin) - 1.0 / std::max(arena_ - py, margin);
  const double n = std::hypot(fx, fy);
  if (n < 1e-12) {
    u[0] = u[1] = 0.0;
  } else {
    u[0] = fx / n;
    u[1] = fy / n;
  }
}

int MjPredatorPreyEnv::touching_predators() const {
  const int p = config_.n_predators;
  int n = 0;
  for (int i = 0; i < p; ++i) {
    const double dx = pos(i, 0) - pos(p, 0), dy = pos(i, 1) - pos(p, 1);
    const double r = radius(i) + radius(p);
    if (dx * dx + dy * dy <= r * r) ++n;
  }
  return n;
}

void MjPredatorPreyEnv::advance(const float* u) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  caught_ = false;
  for (int s = 0; s < substeps_; ++s) {
    for (int i = 0; i < config_.n_predators; ++i) apply_controls(i, u[2 * i], u[2 * i + 1]);
    double pu[2];
    prey_controls(pu);
    apply_controls(config_.n_predators, pu[0], pu[1]);
    mj_step(m, d);
    if (touching_predators() >= 2) caught_ = true;
  }
  ++steps_;
  float* r = rewards_mut();
  for (int i = 0; i < config_.n_predators; ++i) {
    double pen = border_penalty(pos(i, 0), arena_) + border_penalty(pos(i, 1), arena_);
    r[i] = static_cast<float>((caught_ ? 1.0 : 0.0) - config_.boundary_penalty * pen);
  }
  // max_cycles is a time limit (PettingZoo's truncation): the episode ends
  // without a terminal state, so learners bootstrap it; done stays false.
  set_done(false);
  set_truncated(steps_ >= config_.max_cycles);
  write_observations();
}

void MjPredatorPreyEnv::step_discrete(const int* actions) {
  if (truncated()) throw Error(std::string(kFamily) + ": step after the episode ended; call reset");
  for (int i = 0; i < config_.n_predators; ++i) {
    const int a = actions[i];
    if (a < 0 || a >= adapter::kParticleActions)
      throw Error(std::string(kFamily) + ": action of agent " + std::to_string(i) + " must be in [0, 4], got " +
                  std::to_string(a));
    adapter::particle_controls(a, controls_.data() + 2 * i);
  }
  advance(controls_.data());
}

void MjPredatorPreyEnv::step_box(const float* controls) {
  if (truncated()) throw Error(std::string(kFamily) + ": step after the episode ended; call reset");
  clip_to_box(controls, controls_.data());
  advance(controls_.data());
}

void MjPredatorPreyEnv::write_observations() {
  const int p = config_.n_predators;
  for (int i = 0; i < p; ++i) {
    float* o = obs_mut(i);
    const double x = pos(i, 0), y = pos(i, 1);
    *o++ = static_cast<float>(vel(i, 0));
    *o++ = static_cast<float>(vel(i, 1));
    *o++ = static_cast<float>(x);
    *o++ = static_cast<float>(y);
    for (int k = 0; k < config_.n_obstacles; ++k) {
      *o++ = static_cast<float>(obstacle_pos(k, 0) - x);
      *o++ = static_cast<float>(obstacle_pos(k, 1) - y);
    }
    for (int e = 0; e <= p; ++e) {
      if (e == i) continue;
      *o++ = static_cast<float>(pos(e, 0) - x);
      *o++ = static_cast<float>(pos(e, 1) - y);
    }
    *o++ = static_cast<float>(vel(p, 0));
    *o++ = static_cast<float>(vel(p, 1));
  }
}

// ------------------------------------------------------------------- state

json MjPredatorPreyEnv::state() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  json obstacles = json::array();
  for (int k = 0; k < config_.n_obstacles; ++k) obstacles.push_back({obstacle_pos(k, 0), obstacle_pos(k, 1)});
  return json{{"env", kFamily},
              {"params", config_.to_json()},
              {"steps", steps_},
              {"time", d->time},
              {"qpos", std::vector<double>(d->qpos, d->qpos + m->nq)},
              {"qvel", std::vector<double>(d->qvel, d->qvel + m->nv)},
              {"qacc_warmstart", std::vector<double>(d->qacc_warmstart, d->qacc_warmstart + m->nv)},
              {"obstacles", obstacles}};
}

namespace {

std::vector<double> read_vector(const json& s, const char* key, int n) {
  if (!s.contains(key)) throw Error(std::string(kFamily) + " state: missing \"" + key + "\"");
  const json& v = s.at(key);
  if (!v.is_array() || static_cast<int>(v.size()) != n)
    throw Error(std::string(kFamily) + " state: \"" + key + "\" must be a list of " + std::to_string(n) +
                " numbers, got " + v.dump().substr(0, 80));
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      throw Error(std::string(kFamily) + " state: \"" + key + "\" holds a non-number " + x.dump());
    out.push_back(x.get<double>());
  }
  return out;
}

}  // namespace

void MjPredatorPreyEnv::set_state(const json& s) {
  if (!s.is_object()) throw Error(std::string(kFamily) + " state: expected an object");
  for (auto it = s.begin(); it != s.end(); ++it) {
    static const char* keys[] = {"env", "params", "steps", "time", "qpos", "qvel", "qacc_warmstart", "obstacles"};
    if (std::find_if(std::begin(keys), std::end(keys), [&](const char* k) { return it.key() == k; }) ==
        std::end(keys))
      throw Error(std::string(kFamily) + " state: unknown key \"" + it.key() + "\"");
  }
  if (!s.contains("env") || s.at("env") != kFamily)
    throw Error(std::string(kFamily) + " state: \"env\" must be \"" + kFamily + "\"");
  if (s.contains("params") && MjPredatorPreyConfig::from_json(s.at("params")).to_json() != config_.to_json())
    throw Error(std::string(kFamily) + " state: \"params\" differ from this environment's");
  const mjModel* m = model_.get();
  if (!s.contains("steps") || !s.at("steps").is_number_integer())
    throw Error(std::string(kFamily) + " state: \"steps\" must be an integer");
  const int steps = s.at("steps").get<int>();
  if (steps < 0 || steps > config_.max_cycles)
    throw Error(std::string(kFamily) + " state: \"steps\" must be in [0, " + std::to_string(config_.max_cycles) +
                "], got " + std::to_string(steps));
  if (!s.contains("time") || !s.at("time").is_number())
    throw Error(std::string(kFamily) + " state: \"time\" must be a number");
  const auto qpos = read_vector(s, "qpos", m->nq);
  const auto qvel = read_vector(s, "qvel", m->nv);
  const auto warm = read_vector(s, "qacc_warmstart", m->nv);
  if (!s.contains("obstacles") || !s.at("obstacles").is_array() ||
      static_cast<int>(s.at("obstacles").size()) != config_.n_obstacles)
    throw Error(std::string(kFamily) + " state: \"obstacles\" must list " + std::to_string(config_.n_obstacles) +
                " [x, y] pairs");
  std::vector<std::vector<double>> obst;
  for (const auto& o : s.at("obstacles")) {
    if (!o.is_array() || o.size() != 2 || !o[0].is_number() || !o[1].is_number())
      throw Error(std::string(kFamily) + " state: obstacle must be [x, y], got " + o.dump());
    obst.push_back({o[0].get<double>(), o[1].get<double>()});
  }
  mjData* d = data_.get();
  mj_resetData(m, d);
  d->time = s.at("time").get<double>();
  std::copy(qpos.begin(), qpos.end(), d->qpos);
  std::copy(qvel.begin(), qvel.end(), d->qvel);
  for (int k = 0; k < config_.n_obstacles; ++k)
    for (int a = 0; a < 2; ++a)
      d->mocap_pos[3 * obstacle_mocap_[static_cast<std::size_t>(k)] + a] = obst[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)];
  mj_forward(m, d);
  // mj_forward overwrote the warmstart; the next step must start from the saved one
  std::copy(warm.begin(), warm.end(), d->qacc_warmstart);
  steps_ = steps;
  caught_ = false;
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(steps_ >= config_.max_cycles);
  write_observations();
}

}  // namespace seac::sim
