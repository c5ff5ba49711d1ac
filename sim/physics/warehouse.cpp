#include "sim/physics/warehouse.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "sim/physics/params.h"

namespace seac::sim {
namespace {

using nlohmann::json;
using physics::num;

constexpr const char* kFamily = "mj-rware";
constexpr const char* kDirNames[4] = {"up", "down", "left", "right"};
// Contact classes (see models/warehouse/scene.xml): walls 1, standing
// shelves 4, lifted shelves 8, robot i the bit 16 << i.
constexpr int kWallBit = 1, kStandingType = 4, kStandingAffinity = 0, kLiftedType = 8;
constexpr int kMaxRobots = 27;  // robot bits 16 << 0 .. 16 << 26 fit in an int
// The solver's memory grows with the square of the bodies (njmax rows times
// dofs): 320 shelves made mj_makeData allocate 670 MB at once (found by
// fuzzing). rware's largest size, large, has 224 shelves.
constexpr int kMaxShelves = 256;
int robot_bit(int i) { return 16 << i; }
int all_robot_bits(int n) {
  int bits = 0;
  for (int i = 0; i < n; ++i) bits |= robot_bit(i);
  return bits;
}

double custom_numeric(const mjModel* m, const char* name) {
  const int id = physics::require_id(m, mjOBJ_NUMERIC, name);
  return m->numeric_data[m->numeric_adr[id]];
}

// Compiled scenes by MJCF text: every copy of an environment copies one.
physics::ModelPtr compiled_scene(const std::string& xml) {
  static std::mutex mu;
  static std::map<std::string, physics::ModelPtr> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(xml);
  if (it == cache.end()) {
    if (cache.size() > 16) cache.clear();
    it = cache.emplace(xml, physics::load_model_from_string(xml, "warehouse/scene.xml")).first;
  }
  return physics::copy_model(it->second.get());
}

std::string rgba_of(int i, int n) {
  // robots: evenly spread hues, fixed saturation
  const double h = n > 0 ? static_cast<double>(i) / n : 0.0;
  const double r = 0.5 + 0.4 * std::cos(6.2831853 * h);
  const double g = 0.5 + 0.4 * std::cos(6.2831853 * (h - 1.0 / 3));
  const double b = 0.5 + 0.4 * std::cos(6.2831853 * (h - 2.0 / 3));
  return num(r) + " " + num(g) + " " + num(b) + " 1";
}

}  // namespace

// ------------------------------------------------------------------ config

MjRwareConfig MjRwareConfig::from_json(const json& p) {
  if (!p.is_object()) throw Error(std::string(kFamily) + " params: expected an object, got " + p.dump());
  MjRwareConfig c;
  json grid = p;
  for (const char* k : {"timestep", "control_period", "continuous_features", "control"}) grid.erase(k);
  c.grid = RwareConfig::from_json(grid);
  physics::read_double(p, "timestep", c.timestep, kFamily);
  physics::read_double(p, "control_period", c.control_period, kFamily);
  physics::read_bool(p, "continuous_features", c.continuous_features, kFamily);
  physics::read_control(p, c.control, kFamily);
  c.validate();
  return c;
}

json MjRwareConfig::to_json() const {
  json j = grid.to_json();
  j["timestep"] = timestep;
  j["control_period"] = control_period;
  j["continuous_features"] = continuous_features;
  j["control"] = physics::control_name(control);
  return j;
}

void MjRwareConfig::validate() const {
  grid.validate();
  const std::string f = std::string(kFamily) + " params: ";
  if (grid.n_agents > kMaxRobots)
    throw Error(f + "n_agents must be at most " + std::to_string(kMaxRobots) +
                " (one contact bit per robot), got " + std::to_string(grid.n_agents));
  if (grid.msg_bits != 0)
    throw Error(f + "msg_bits must be 0 (robots have no message channel), got " + std::to_string(grid.msg_bits));
  if (!(timestep >= 0.001 && timestep <= 0.1))
    throw Error(f + "timestep must be in [0.001, 0.1] s, got " + num(timestep));
  if (!(control_period >= 0.25 && control_period <= 10.0))
    throw Error(f + "control_period must be in [0.25, 10] s, got " + num(control_period));
  const double n = control_period / timestep;
  if (std::abs(n - std::round(n)) > 1e-6)
    throw Error(f + "timestep must divide control_period, got " + num(timestep) + " and " + num(control_period));
}

// ------------------------------------------------------------------- scene

std::string MjRwareEnv::scene_xml(const MjRwareConfig& c, const RwareEnv& layout) {
  const int rows = layout.grid_rows(), cols = layout.grid_cols();
  const int n = c.grid.n_agents;
  const int shelves = static_cast<int>(layout.shelves().size());
  if (shelves > kMaxShelves)
    throw Error(std::string(kFamily) + " params: the layout has " + std::to_string(shelves) +
                " shelves; the physics warehouse simulates at most " + std::to_string(kMaxShelves) +
                " (rware's largest size, large, has 224)");
  const std::string robot_t = read_model_file("warehouse_robot/robot.xml");
  const std::string act_t = read_model_file("warehouse_robot/actuators.xml");
  const std::string weld_t = read_model_file("warehouse_robot/weld.xml");
  const std::string shelf_t = read_model_file("shelf/shelf.xml");
  const std::string goal_t = read_model_file("goal_pad/goal.xml");
  const std::string wall_t = read_model_file("warehouse/wall.xml");
  auto wy = [&](int row) { return static_cast<double>(rows - 1 - row); };

  std::string walls;
  const double cx = (cols - 1) / 2.0, cy = (rows - 1) / 2.0, t = 0.05;
  const std::pair<const char*, std::array<double, 4>> wall_list[] = {
      {"wall_south", {cx, -0.5 - t, cols / 2.0 + 2 * t, t}},
      {"wall_north", {cx, rows - 0.5 + t, cols / 2.0 + 2 * t, t}},
      {"wall_west", {-0.5 - t, cy, t, rows / 2.0 + 2 * t}},
      {"wall_east", {cols - 0.5 + t, cy, t, rows / 2.0 + 2 * t}}};
  for (const auto& [name, w] : wall_list)
    walls += physics::fill_template(
        wall_t, {{"name", name}, {"x", num(w[0])}, {"y", num(w[1])}, {"sx", num(w[2])}, {"sy", num(w[3])}},
        "warehouse/wall.xml");
  std::string goals;
  for (std::size_t g = 0; g < layout.goals().size(); ++g) {
    const auto [gx, gy] = layout.goals()[g];
    goals += physics::fill_template(goal_t, {{"name", "goal" + std::to_string(g)}, {"x", num(gx)}, {"y", num(wy(gy))}},
                                    "goal_pad/goal.xml");
  }
  std::string shelf_xml;
  for (int j = 0; j < shelves; ++j)
    shelf_xml += physics::fill_template(shelf_t, {{"name", "shelf" + std::to_string(j)}, {"rgba", "0.3 0.45 0.75 1"}},
                                        "shelf/shelf.xml");
  std::string robots, acts, welds;
  for (int i = 0; i < n; ++i) {
    const std::map<std::string, std::string> v{{"name", "robot" + std::to_string(i)},
                                               {"rgba", rgba_of(i, n)},
                                               {"contype", std::to_string(robot_bit(i))},
                                               {"conaffinity", std::to_string(kWallBit | all_robot_bits(n))}};
    robots += physics::fill_template(robot_t, v, "warehouse_robot/robot.xml");
    acts += physics::fill_template(act_t, v, "warehouse_robot/actuators.xml");
    welds += physics::fill_template(weld_t, v, "warehouse_robot/weld.xml");
  }
  const double span = std::max(rows, cols);
  return physics::fill_template(
      read_model_file("warehouse/scene.xml"),
      {{"timestep", num(c.timestep)},
       {"njmax", std::to_string(200 + 12 * n + 8 * shelves)},
       {"nconmax", std::to_string(100 + 8 * n)},
       {"floor_repeat", num(cols / 2.0) + " " + num(rows / 2.0)},
       {"floor_size", num(cols / 2.0 + 0.5) + " " + num(rows / 2.0 + 0.5)},
       {"centre_x", num(cx)},
       {"centre_y", num(cy)},
       {"camera_height", num(0.9 * span + 2.0)},
       {"camera_back", num(cy - 0.8 * span)},
       {"walls", walls},
       {"goals", goals},
       {"shelves", shelf_xml},
       {"robots", robots},
       {"welds", welds},
       {"actuators", acts}},
      "warehouse/scene.xml");
}

// --------------------------------------------------------------------- env

MjRwareEnv::MjRwareEnv(MjRwareConfig config) : config_(std::move(config)), grid_((config_.validate(), config_.grid)) {
  grid_.reset(0);  // the layout's shelves exist after a reset
  model_ = compiled_scene(scene_xml(config_, grid_));
  data_ = physics::make_data(model_.get());
  const mjModel* m = model_.get();
  substeps_ = static_cast<int>(std::lround(config_.control_period / config_.timestep));
  const int n = config_.grid.n_agents;
  robots_.resize(static_cast<std::size_t>(n));
  macros_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const std::string name = "robot" + std::to_string(i);
    Robot& r = robots_[static_cast<std::size_t>(i)];
    const int jx = physics::require_id(m, mjOBJ_JOINT, name + "_x");
    const int jyaw = physics::require_id(m, mjOBJ_JOINT, name + "_yaw");
    const int jl = physics::require_id(m, mjOBJ_JOINT, name + "_lift");
    if (m->jnt_qposadr[jyaw] != m->jnt_qposadr[jx] + 2)
      throw Error("warehouse_robot model: joints x, y, yaw must come first and in that order");
    r.qadr = m->jnt_qposadr[jx];
    r.dadr = m->jnt_dofadr[jx];
    r.lift_qadr = m->jnt_qposadr[jl];
    r.lift_dadr = m->jnt_dofadr[jl];
    r.act = physics::require_id(m, mjOBJ_ACTUATOR, name + "_forward");
    if (physics::require_id(m, mjOBJ_ACTUATOR, name + "_lift") != r.act + 3)
      throw Error("warehouse_robot model: actuators must be forward, strafe, turn, lift");
    r.grip = physics::require_id(m, mjOBJ_EQUALITY, name + "_grip");
    r.body = physics::require_id(m, mjOBJ_BODY, name);
    r.lift_body = physics::require_id(m, mjOBJ_BODY, name + "_lift");
  }
  {
    const int a = robots_[0].act;
    limits_.max_force = m->actuator_gear[6 * a];
    limits_.max_torque = m->actuator_gear[6 * (a + 2)];
    limits_.damping_xy = m->dof_damping[robots_[0].dadr];
    limits_.damping_yaw = m->dof_damping[robots_[0].dadr + 2];
  }
  const int shelves = static_cast<int>(grid_.shelves().size());
  for (int j = 0; j < shelves; ++j) {
    const std::string name = "shelf" + std::to_string(j);
    const int jx = physics::require_id(m, mjOBJ_JOINT, name + "_x");
    shelf_qadr_.push_back(m->jnt_qposadr[jx]);
    shelf_dadr_.push_back(m->jnt_dofadr[jx]);
    shelf_body_.push_back(physics::require_id(m, mjOBJ_BODY, name));
    shelf_geom_.push_back(physics::require_id(m, mjOBJ_GEOM, name));
    shelf_box_.push_back(physics::require_id(m, mjOBJ_SITE, name + "_box"));
  }
  brake_ = custom_numeric(m, "shelf_brake_damping");
  lift_lowered_ = custom_numeric(m, "lift_lowered");
  shelf_cell_.assign(static_cast<std::size_t>(shelves), 0);
  carrier_.assign(static_cast<std::size_t>(shelves), -1);
  extra_rewards_.assign(static_cast<std::size_t>(n), 0.0f);
  noop_.assign(static_cast<std::size_t>(n), 0);
  occupied_.assign(static_cast<std::size_t>(grid_.grid_rows() * grid_.grid_cols()), -1);
  order_.resize(static_cast<std::size_t>(n));
  dist_.resize(static_cast<std::size_t>(n));

  const float inf = std::numeric_limits<float>::infinity();
  counts_.robots = std::min(n - 1, 4);
  counts_.shelves = std::min(shelves, 6);
  counts_.requested = std::min(config_.grid.request_queue_size, 2);
  counts_.goals = static_cast<int>(grid_.goals().size());
  near_.reserve(static_cast<std::size_t>(std::max(n, shelves)));
  clipped_.assign(static_cast<std::size_t>(4 * n), 0.0f);
  if (config_.control == physics::Control::kContinuous) {
    const auto size = static_cast<std::size_t>(counts_.size());
    init_buffers(n, BoxSpace{std::vector<float>(size, -inf), std::vector<float>(size, inf)},
                 physics::actuator_box(m, robots_[0].act, 4, kFamily));
  } else {
    BoxSpace space = grid_.observation_space();
    if (config_.continuous_features) {
      space.low.insert(space.low.end(), 8, -inf);
      space.high.insert(space.high.end(), 8, inf);
    }
    init_buffers(n, std::move(space), grid_.action_space());
  }
  grid_agents_ = grid_.agents();
  grid_shelves_ = grid_.shelves();
  reset();
}

void MjRwareEnv::seed(std::uint64_t s) { rng_.reseed(s); }

adapter::Pose2 MjRwareEnv::robot_pose(int i) const {
  const double* q = data_->qpos + robots_[static_cast<std::size_t>(i)].qadr;
  return {q[0], q[1], q[2]};
}
adapter::Pose2 MjRwareEnv::robot_velocity(int i) const {
  const double* v = data_->qvel + robots_[static_cast<std::size_t>(i)].dadr;
  return {v[0], v[1], v[2]};
}
double MjRwareEnv::lift_height(int i) const { return data_->qpos[robots_[static_cast<std::size_t>(i)].lift_qadr]; }
double MjRwareEnv::shelf_pos(int j, int axis) const {
  const double* q = data_->qpos + shelf_qadr_[static_cast<std::size_t>(j)];
  return axis == 2 ? q[3] : q[axis];
}

void MjRwareEnv::set_shelf_standing(int j, bool standing, int carrier) {
  mjModel* m = model_.get();
  const auto uj = static_cast<std::size_t>(j);
  // lifted: walls, standing and lifted shelves, every robot but the carrier
  const int lifted_affinity =
      kWallBit | kStandingType | kLiftedType | (all_robot_bits(num_agents()) & ~robot_bit(carrier));
  m->geom_contype[shelf_geom_[uj]] = standing ? kStandingType : kLiftedType;
  m->geom_conaffinity[shelf_geom_[uj]] = standing ? kStandingAffinity : lifted_affinity;
  for (int k = 0; k < 4; ++k) m->dof_damping[shelf_dadr_[uj] + k] = standing ? brake_ : 0.0;
}

void MjRwareEnv::engage(int i, int j) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  Robot& r = robots_[static_cast<std::size_t>(i)];
  mj_kinematics(m, d);
  const int b1 = r.lift_body, b2 = shelf_body_[static_cast<std::size_t>(j)];
  mjtNum* e = m->eq_data + mjNEQDATA * r.grip;
  mjtNum dp[3], q1inv[4];
  mju_sub3(dp, d->xpos + 3 * b2, d->xpos + 3 * b1);
  mju_zero3(e);                                   // anchor on the shelf: its origin
  mju_mulMatTVec(e + 3, d->xmat + 9 * b1, dp, 3, 3);  // shelf origin in the lift's frame
  mju_negQuat(q1inv, d->xquat + 4 * b1);
  mju_mulQuat(e + 6, q1inv, d->xquat + 4 * b2);   // shelf orientation in the lift's frame
  e[10] = 1.0;
  m->eq_obj2id[r.grip] = b2;
  m->eq_active[r.grip] = 1;
  set_shelf_standing(j, false, i);
  r.carrying = j;
  carrier_[static_cast<std::size_t>(j)] = i;
}

void MjRwareEnv::release(int i) {
  Robot& r = robots_[static_cast<std::size_t>(i)];
  if (r.carrying < 0) return;
  model_->eq_active[r.grip] = 0;
  set_shelf_standing(r.carrying, true, i);
  carrier_[static_cast<std::size_t>(r.carrying)] = -1;
  r.carrying = -1;
}

void MjRwareEnv::place_from_grid() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  const int cols = grid_.grid_cols();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = robots_[i];
    const auto& a = grid_.agents()[i];
    r.x = a.x;
    r.y = a.y;
    r.dir = a.dir;
    r.carrying = -1;
    r.has_delivered = a.has_delivered;
    r.release = false;
    m->eq_active[r.grip] = 0;
    d->qpos[r.qadr] = cell_x(a.x);
    d->qpos[r.qadr + 1] = cell_y(a.y);
    d->qpos[r.qadr + 2] = adapter::dir_yaw(a.dir);
  }
  for (std::size_t j = 0; j < shelf_qadr_.size(); ++j) {
    const auto& s = grid_.shelves()[j];
    shelf_cell_[j] = s.y * cols + s.x;
    carrier_[j] = -1;
    set_shelf_standing(static_cast<int>(j), true, 0);
    d->qpos[shelf_qadr_[j]] = cell_x(s.x);
    d->qpos[shelf_qadr_[j] + 1] = cell_y(s.y);
  }
  request_queue_ = grid_.request_queue();
  colour_requests();
}

void MjRwareEnv::reset() {
  grid_.set_rng(rng_);
  grid_.reset();
  rng_ = grid_.rng();
  place_from_grid();
  // Carried shelves in a grid state at reset do not occur (rware starts empty).
  mj_forward(model_.get(), data_.get());
  cur_steps_ = 0;
  cur_inactive_steps_ = 0;
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

double MjRwareEnv::moving_mass(int i) const {
  const Robot& r = robots_[static_cast<std::size_t>(i)];
  const mjModel* m = model_.get();
  double mass = m->body_subtreemass[r.body];
  if (r.carrying >= 0) mass += m->body_mass[shelf_body_[static_cast<std::size_t>(r.carrying)]];
  return mass;
}

double MjRwareEnv::moving_inertia(int i) const {
  const Robot& r = robots_[static_cast<std::size_t>(i)];
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  double inertia = d->qM[m->dof_Madr[r.dadr + 2]];
  if (r.carrying >= 0) inertia += d->qM[m->dof_Madr[shelf_dadr_[static_cast<std::size_t>(r.carrying)] + 2]];
  return inertia;
}

void MjRwareEnv::robot_controls(int i, int k, double* u) {
  macros_[static_cast<std::size_t>(i)].controls(k, config_.timestep, robot_pose(i), robot_velocity(i), moving_mass(i),
                                                moving_inertia(i), limits_, u);
}

void MjRwareEnv::simulate(const int* actions, const float* controls) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  const int n = num_agents();
  const int cols = grid_.grid_cols(), rows = grid_.grid_rows();
  std::fill(extra_rewards_.begin(), extra_rewards_.end(), 0.0f);
  if (actions != nullptr) {
    for (int i = 0; i < n; ++i) {
      Robot& r = robots_[static_cast<std::size_t>(i)];
      const int a = actions[i];
      const double yaw = robot_pose(i).yaw;
      const adapter::Pose2 start{cell_x(r.x), cell_y(r.y), yaw + adapter::wrap_angle(adapter::dir_yaw(r.dir) - yaw)};
      int tx = r.x, ty = r.y;
      if (r.dir == RwareEnv::kUp) --ty;
      else if (r.dir == RwareEnv::kDown) ++ty;
      else if (r.dir == RwareEnv::kLeftDir) --tx;
      else ++tx;
      const bool inside = tx >= 0 && tx < cols && ty >= 0 && ty < rows;
      macros_[static_cast<std::size_t>(i)].begin(a, start, 1.0, config_.control_period, inside, gains_);
      r.release = false;
      // the ramp starts at the lift's present height (servo target 0.05 (1 + ctrl))
      r.lift_from = std::clamp(d->qpos[r.lift_qadr] / 0.05 - 1.0, -1.0, 1.0);
      if (a == adapter::RobotMacro::kToggleLoad) {
        if (r.carrying < 0) {
          const int cell = r.y * cols + r.x;
          for (std::size_t j = 0; j < shelf_cell_.size(); ++j)
            if (shelf_cell_[j] == cell && carrier_[j] < 0) {
              engage(i, static_cast<int>(j));
              break;
            }
        } else if (!grid_.is_highway(r.x, r.y)) {
          r.release = true;
        }
      }
    }
  }
  for (int s = 0; s < substeps_; ++s) {
    for (int i = 0; i < n; ++i) {
      Robot& r = robots_[static_cast<std::size_t>(i)];
      mjtNum* ctrl = d->ctrl + r.act;
      if (actions != nullptr) {
        double u[3];
        robot_controls(i, s, u);
        ctrl[0] = u[0];
        ctrl[1] = u[1];
        ctrl[2] = u[2];
        // lift: a minimum-jerk ramp of the servo target from the height at
        // the start of the macro to raised (carrying) or lowered, so that the
        // carried shelf follows without swinging in its weld
        const double goal = (r.carrying >= 0 && !r.release) ? 1.0 : -1.0;
        const double tau = std::min(1.0, (s + 1) / (gains_.move_fraction * substeps_));
        const double ramp = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        ctrl[3] = r.lift_from + (goal - r.lift_from) * ramp;
        if (r.release && d->qpos[r.lift_qadr] < lift_lowered_ && std::abs(shelf_pos(r.carrying, 2)) < 1e-3) {
          // the lift has set the shelf down: let go of it
          if (r.has_delivered && config_.grid.reward_type == RwareReward::kTwoStage)
            extra_rewards_[static_cast<std::size_t>(i)] += 0.5f;
          r.has_delivered = false;
          release(i);
          r.release = false;
        }
      } else {
        const float* c = controls + 4 * i;
        ctrl[0] = c[0];
        ctrl[1] = c[1];
        ctrl[2] = c[2];
        double lift = c[3];
        const double h = d->qpos[r.lift_qadr];
        if (r.carrying < 0) {
          if (lift > 0.0 && h < lift_lowered_) {
            // raising the lowered lift under a standing shelf grips it
            const int cell = r.y * cols + r.x;
            const adapter::Pose2 p = robot_pose(i);
            for (std::size_t j = 0; j < shelf_cell_.size(); ++j) {
              if (shelf_cell_[j] != cell || carrier_[j] >= 0) continue;
              const double dx = shelf_pos(static_cast<int>(j), 0) - p.x, dy = shelf_pos(static_cast<int>(j), 1) - p.y;
              if (dx * dx + dy * dy < 0.25 * 0.25) engage(i, static_cast<int>(j));
              break;
            }
          }
        } else if (lift < 0.0) {
          if (grid_.is_highway(r.x, r.y)) {
            lift = 1.0;  // the lift refuses to set a shelf down on a corridor
          } else if (h < lift_lowered_) {
            if (r.has_delivered && config_.grid.reward_type == RwareReward::kTwoStage)
              extra_rewards_[static_cast<std::size_t>(i)] += 0.5f;
            r.has_delivered = false;
            release(i);
          }
        }
        ctrl[3] = lift;
      }
    }
    mj_step(m, d);
  }
  if (actions != nullptr) {
    for (int i = 0; i < n; ++i) {
      Robot& r = robots_[static_cast<std::size_t>(i)];
      if (!r.release) continue;
      if (r.has_delivered && config_.grid.reward_type == RwareReward::kTwoStage)
        extra_rewards_[static_cast<std::size_t>(i)] += 0.5f;
      r.has_delivered = false;
      release(i);
      r.release = false;
    }
  }
}

void MjRwareEnv::discretise() {
  const int n = num_agents();
  const int cols = grid_.grid_cols(), rows = grid_.grid_rows();
  // candidate cells, nearest robots first
  std::fill(occupied_.begin(), occupied_.end(), -1);
  for (std::size_t j = 0; j < shelf_cell_.size(); ++j)
    if (carrier_[j] < 0) occupied_[static_cast<std::size_t>(shelf_cell_[j])] = -2;  // standing shelf
  for (int i = 0; i < n; ++i) {
    const adapter::Pose2 p = robot_pose(i);
    const double cx = std::clamp(std::round(p.x), 0.0, cols - 1.0);
    const double cy = std::clamp(std::round(p.y), 0.0, rows - 1.0);
    dist_[static_cast<std::size_t>(i)] = std::hypot(p.x - cx, p.y - cy);
    order_[static_cast<std::size_t>(i)] = i;
  }
  std::sort(order_.begin(), order_.end(), [&](int a, int b) {
    return dist_[static_cast<std::size_t>(a)] < dist_[static_cast<std::size_t>(b)] ||
           (dist_[static_cast<std::size_t>(a)] == dist_[static_cast<std::size_t>(b)] && a < b);
  });
  auto free_for = [&](const Robot& r, int cell) {
    const int o = occupied_[static_cast<std::size_t>(cell)];
    return o == -1 || (o == -2 && r.carrying < 0);
  };
  for (int i : order_) {
    Robot& r = robots_[static_cast<std::size_t>(i)];
    const adapter::Pose2 p = robot_pose(i);
    const int x = static_cast<int>(std::clamp(std::round(p.x), 0.0, cols - 1.0));
    const int y = rows - 1 - static_cast<int>(std::clamp(std::round(p.y), 0.0, rows - 1.0));
    int cell = y * cols + x;
    if (!free_for(r, cell)) {
      cell = r.y * cols + r.x;  // keep the previous cell
      if (!free_for(r, cell)) {
        // last resort: the nearest free cell
        double best = std::numeric_limits<double>::infinity();
        for (int c = 0; c < rows * cols; ++c) {
          if (!free_for(r, c)) continue;
          const double dd = std::hypot(cell_x(c % cols) - p.x, cell_y(c / cols) - p.y);
          if (dd < best) {
            best = dd;
            cell = c;
          }
        }
      }
    }
    occupied_[static_cast<std::size_t>(cell)] = i;
    r.x = cell % cols;
    r.y = cell / cols;
    r.dir = adapter::yaw_dir(p.yaw);
    if (r.carrying >= 0) shelf_cell_[static_cast<std::size_t>(r.carrying)] = cell;
  }
}

void MjRwareEnv::sync_grid(bool step_grid) {
  const int cols = grid_.grid_cols();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const Robot& r = robots_[i];
    RwareEnv::Agent& a = grid_agents_[i];
    a.x = r.x;
    a.y = r.y;
    a.dir = r.dir;
    a.carrying_shelf = r.carrying;
    a.has_delivered = r.has_delivered;
  }
  for (std::size_t j = 0; j < shelf_cell_.size(); ++j) {
    grid_shelves_[j].x = shelf_cell_[j] % cols;
    grid_shelves_[j].y = shelf_cell_[j] / cols;
  }
  grid_.load_discrete(grid_agents_, grid_shelves_, request_queue_, cur_steps_, cur_inactive_steps_);
  if (!step_grid) return;
  grid_.set_rng(rng_);
  grid_.step(noop_.data());
  rng_ = grid_.rng();
  bool delivered = false;
  for (std::size_t k = 0; k < request_queue_.size(); ++k) {
    delivered = delivered || grid_.request_queue()[k] != request_queue_[k];
    request_queue_[k] = grid_.request_queue()[k];
  }
  for (std::size_t i = 0; i < robots_.size(); ++i) robots_[i].has_delivered = grid_.agents()[i].has_delivered;
  if (delivered) colour_requests();
  cur_inactive_steps_ = delivered ? 0 : cur_inactive_steps_ + 1;
  ++cur_steps_;
}

void MjRwareEnv::colour_requests() {
  // visual only: requested shelves red, the others blue
  mjModel* m = model_.get();
  for (std::size_t j = 0; j < shelf_box_.size(); ++j) {
    float* c = m->site_rgba + 4 * shelf_box_[j];
    c[0] = 0.3f;
    c[1] = 0.45f;
    c[2] = 0.75f;
  }
  for (int q : request_queue_) {
    float* c = m->site_rgba + 4 * shelf_box_[static_cast<std::size_t>(q)];
    c[0] = 0.85f;
    c[1] = 0.3f;
    c[2] = 0.25f;
  }
}

void MjRwareEnv::write_features() {
  if (config_.control == physics::Control::kContinuous) {
    write_continuous_obs();
    return;
  }
  const int base = grid_.obs_size();
  for (int i = 0; i < num_agents(); ++i) {
    float* o = obs_mut(i);
    std::copy(grid_.obs(i), grid_.obs(i) + base, o);
    if (!config_.continuous_features) continue;
    const adapter::Pose2 p = robot_pose(i), v = robot_velocity(i);
    float* f = o + base;
    f[0] = static_cast<float>(p.x);
    f[1] = static_cast<float>(p.y);
    f[2] = static_cast<float>(std::cos(p.yaw));
    f[3] = static_cast<float>(std::sin(p.yaw));
    f[4] = static_cast<float>(v.x);
    f[5] = static_cast<float>(v.y);
    f[6] = static_cast<float>(v.yaw);
    f[7] = static_cast<float>(lift_height(i));
  }
}

// The continuous-mode observation of robot i, in its own frame (forward =
// heading, left = heading + 90 degrees); distances in m, speeds in m/s:
//   self (10): x, y (world), cos and sin of the heading, forward and left
//     speed, yaw rate (rad/s), lift height, carrying (0/1), the carried
//     shelf is requested (0/1);
//   per nearest other robot (6 each, nearest first): present, dx, dy,
//     relative velocity (dvx, dvy), carrying;
//   per nearest shelf not carried by i (5 each): present, dx, dy,
//     requested, carried by another robot;
//   per nearest requested shelf not carried by i (3 each): present, dx, dy;
//   per goal, in rware's order (2 each): dx, dy.
// Slots with nothing to fill (fewer robots or requests) are all zero.
void MjRwareEnv::write_continuous_obs() {
  const int n = num_agents();
  const int shelves = num_shelves();
  for (int i = 0; i < n; ++i) {
    float* o = obs_mut(i);
    const adapter::Pose2 p = robot_pose(i), v = robot_velocity(i);
    const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
    // world vector -> robot frame
    auto fx = [&](double x, double y) { return static_cast<float>(c * x + sn * y); };
    auto fy = [&](double x, double y) { return static_cast<float>(-sn * x + c * y); };
    const int carried = robots_[static_cast<std::size_t>(i)].carrying;
    auto requested = [&](int j) {
      return std::find(request_queue_.begin(), request_queue_.end(), j) != request_queue_.end();
    };
    *o++ = static_cast<float>(p.x);
    *o++ = static_cast<float>(p.y);
    *o++ = static_cast<float>(c);
    *o++ = static_cast<float>(sn);
    *o++ = fx(v.x, v.y);
    *o++ = fy(v.x, v.y);
    *o++ = static_cast<float>(v.yaw);
    *o++ = static_cast<float>(lift_height(i));
    *o++ = carried >= 0 ? 1.0f : 0.0f;
    *o++ = carried >= 0 && requested(carried) ? 1.0f : 0.0f;
    // nearest robots
    near_.clear();
    for (int k = 0; k < n; ++k) {
      if (k == i) continue;
      const adapter::Pose2 q = robot_pose(k);
      near_.emplace_back(std::hypot(q.x - p.x, q.y - p.y), k);
    }
    std::sort(near_.begin(), near_.end());
    for (int s = 0; s < counts_.robots; ++s) {
      if (s >= static_cast<int>(near_.size())) {
        o = std::fill_n(o, 6, 0.0f);
        continue;
      }
      const int k = near_[static_cast<std::size_t>(s)].second;
      const adapter::Pose2 q = robot_pose(k), w = robot_velocity(k);
      *o++ = 1.0f;
      *o++ = fx(q.x - p.x, q.y - p.y);
      *o++ = fy(q.x - p.x, q.y - p.y);
      *o++ = fx(w.x - v.x, w.y - v.y);
      *o++ = fy(w.x - v.x, w.y - v.y);
      *o++ = robots_[static_cast<std::size_t>(k)].carrying >= 0 ? 1.0f : 0.0f;
    }
    // nearest shelves, then nearest requested shelves
    near_.clear();
    for (int j = 0; j < shelves; ++j)
      if (j != carried) near_.emplace_back(std::hypot(shelf_pos(j, 0) - p.x, shelf_pos(j, 1) - p.y), j);
    std::sort(near_.begin(), near_.end());
    for (int s = 0; s < counts_.shelves; ++s) {
      if (s >= static_cast<int>(near_.size())) {
        o = std::fill_n(o, 5, 0.0f);
        continue;
      }
      const int j = near_[static_cast<std::size_t>(s)].second;
      const double dx = shelf_pos(j, 0) - p.x, dy = shelf_pos(j, 1) - p.y;
      *o++ = 1.0f;
      *o++ = fx(dx, dy);
      *o++ = fy(dx, dy);
      *o++ = requested(j) ? 1.0f : 0.0f;
      *o++ = carrier_[static_cast<std::size_t>(j)] >= 0 ? 1.0f : 0.0f;
    }
    int filled = 0;
    for (const auto& [dist, j] : near_) {
      if (filled == counts_.requested) break;
      if (!requested(j)) continue;
      const double dx = shelf_pos(j, 0) - p.x, dy = shelf_pos(j, 1) - p.y;
      *o++ = 1.0f;
      *o++ = fx(dx, dy);
      *o++ = fy(dx, dy);
      ++filled;
    }
    for (; filled < counts_.requested; ++filled) o = std::fill_n(o, 3, 0.0f);
    for (const auto& [gx, gy] : grid_.goals()) {
      const double dx = cell_x(gx) - p.x, dy = cell_y(gy) - p.y;
      *o++ = fx(dx, dy);
      *o++ = fy(dx, dy);
    }
  }
}

void MjRwareEnv::write_observations() {
  sync_grid(false);
  write_features();
}

void MjRwareEnv::step_discrete(const int* actions) {
  if (done()) throw Error(std::string(kFamily) + ": step after the episode ended; call reset");
  for (int i = 0; i < num_agents(); ++i)
    if (actions[i] < 0 || actions[i] > 4)
      throw Error(std::string(kFamily) + ": action of agent " + std::to_string(i) + " must be in [0, 4], got " +
                  std::to_string(actions[i]));
  simulate(actions, nullptr);
  finish_step();
}

void MjRwareEnv::step_box(const float* controls) {
  if (done()) throw Error(std::string(kFamily) + ": step after the episode ended; call reset");
  clip_to_box(controls, clipped_.data());
  simulate(nullptr, clipped_.data());
  finish_step();
}

void MjRwareEnv::finish_step() {
  discretise();
  sync_grid(true);
  float* r = rewards_mut();
  for (int i = 0; i < num_agents(); ++i) r[i] = grid_.rewards()[i] + extra_rewards_[static_cast<std::size_t>(i)];
  set_done(grid_.done());
  set_truncated(false);
  write_features();
}

// ------------------------------------------------------------------- state

json MjRwareEnv::state() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  const int cols = grid_.grid_cols();
  json agents = json::array(), grips = json::array(), shelves = json::array(), queue = json::array();
  for (const Robot& r : robots_) {
    agents.push_back({{"x", r.x}, {"y", r.y}, {"dir", kDirNames[r.dir]},
                      {"carrying_shelf", r.carrying >= 0 ? json(r.carrying + 1) : json(nullptr)},
                      {"has_delivered", r.has_delivered}});
    if (r.carrying >= 0) {
      const mjtNum* e = m->eq_data + mjNEQDATA * r.grip;
      grips.push_back({{"relpos", {e[3], e[4], e[5]}}, {"relquat", {e[6], e[7], e[8], e[9]}}});
    } else {
      grips.push_back(nullptr);
    }
  }
  for (int c : shelf_cell_) shelves.push_back({{"x", c % cols}, {"y", c / cols}});
  for (int q : request_queue_) queue.push_back(q + 1);
  return json{{"env", kFamily},
              {"params", config_.to_json()},
              {"cur_steps", cur_steps_},
              {"cur_inactive_steps", cur_inactive_steps_},
              {"agents", agents},
              {"shelves", shelves},
              {"request_queue", queue},
              {"grips", grips},
              {"time", d->time},
              {"qpos", std::vector<double>(d->qpos, d->qpos + m->nq)},
              {"qvel", std::vector<double>(d->qvel, d->qvel + m->nv)},
              {"qacc_warmstart", std::vector<double>(d->qacc_warmstart, d->qacc_warmstart + m->nv)}};
}

namespace {

std::vector<double> numbers(const json& s, const char* key, std::size_t n, const std::string& ctx) {
  if (!s.contains(key)) throw Error(ctx + "missing field \"" + key + "\"");
  const json& v = s.at(key);
  if (!v.is_array() || v.size() != n)
    throw Error(ctx + key + " must be a list of " + std::to_string(n) + " numbers, got " + v.dump().substr(0, 80));
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      throw Error(ctx + key + " holds a non-number " + x.dump());
    out.push_back(x.get<double>());
  }
  return out;
}

}  // namespace

void MjRwareEnv::set_state(const json& st) {
  const std::string ctx = std::string(kFamily) + " state: ";
  if (!st.is_object()) throw Error(ctx + "expected a JSON object");
  static const char* const keys[] = {"env", "params", "cur_steps", "cur_inactive_steps", "agents", "shelves",
                                     "request_queue", "grips", "time", "qpos", "qvel", "qacc_warmstart"};
  for (auto it = st.begin(); it != st.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) throw Error(ctx + "unknown key \"" + it.key() + "\"");
  }
  for (const char* k : keys)
    if (!st.contains(k)) throw Error(ctx + "missing field \"" + k + "\"");
  if (st["env"] != kFamily) throw Error(ctx + "env must be \"mj-rware\", got " + st["env"].dump());
  if (MjRwareConfig::from_json(st["params"]).to_json() != config_.to_json())
    throw Error(ctx + "params differ from this environment's");
  const mjModel* m = model_.get();
  const auto qpos = numbers(st, "qpos", static_cast<std::size_t>(m->nq), ctx);
  const auto qvel = numbers(st, "qvel", static_cast<std::size_t>(m->nv), ctx);
  const auto warm = numbers(st, "qacc_warmstart", static_cast<std::size_t>(m->nv), ctx);
  if (!st["time"].is_number()) throw Error(ctx + "time must be a number");
  const json& grips = st["grips"];
  if (!grips.is_array() || grips.size() != robots_.size())
    throw Error(ctx + "grips must list one entry per robot");
  // The discrete part is validated by the grid warehouse itself.
  json grid_state = {{"env", "rware"},
                     {"params", config_.grid.to_json()},
                     {"cur_steps", st["cur_steps"]},
                     {"cur_inactive_steps", st["cur_inactive_steps"]},
                     {"agents", st["agents"]},
                     {"shelves", st["shelves"]},
                     {"request_queue", st["request_queue"]}};
  if (grid_state["agents"].is_array())
    for (auto& a : grid_state["agents"])
      if (a.is_object()) a["message"] = json::array();
  grid_.set_state(grid_state);  // throws on a bad discrete state; nothing of ours changed yet
  std::vector<std::vector<double>> grip_data(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const bool carrying = grid_.agents()[i].carrying_shelf >= 0;
    const json& g = grips[i];
    if (carrying != !g.is_null())
      throw Error(ctx + "grips[" + std::to_string(i) + "] must be an object exactly when agent " +
                  std::to_string(i) + " carries a shelf");
    if (!carrying) continue;
    if (!g.is_object()) throw Error(ctx + "grips[" + std::to_string(i) + "] must be an object");
    auto rp = numbers(g, "relpos", 3, ctx + "grips[" + std::to_string(i) + "].");
    auto rq = numbers(g, "relquat", 4, ctx + "grips[" + std::to_string(i) + "].");
    rp.insert(rp.end(), rq.begin(), rq.end());
    grip_data[i] = rp;
  }
  // Commit.
  cur_steps_ = st["cur_steps"].get<int>();
  cur_inactive_steps_ = st["cur_inactive_steps"].get<int>();
  place_from_grid();
  mjModel* mm = model_.get();
  mjData* d = data_.get();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const int j = grid_.agents()[i].carrying_shelf;
    if (j < 0) continue;
    Robot& r = robots_[i];
    mjtNum* e = mm->eq_data + mjNEQDATA * r.grip;
    mju_zero3(e);
    for (int k = 0; k < 7; ++k) e[3 + k] = grip_data[i][static_cast<std::size_t>(k)];
    e[10] = 1.0;
    mm->eq_obj2id[r.grip] = shelf_body_[static_cast<std::size_t>(j)];
    mm->eq_active[r.grip] = 1;
    set_shelf_standing(j, false, static_cast<int>(i));
    r.carrying = j;
    carrier_[static_cast<std::size_t>(j)] = static_cast<int>(i);
  }
  d->time = st["time"].get<double>();
  std::copy(qpos.begin(), qpos.end(), d->qpos);
  std::copy(qvel.begin(), qvel.end(), d->qvel);
  mj_forward(mm, d);
  // mj_forward overwrote the warmstart; the next step must start from the saved one
  std::copy(warm.begin(), warm.end(), d->qacc_warmstart);
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  // an episode that had ended stays ended (rware's end test)
  const auto& gc = grid_.config();
  set_done((gc.max_inactivity_steps && *gc.max_inactivity_steps > 0 && cur_inactive_steps_ >= *gc.max_inactivity_steps) ||
           (gc.max_steps && *gc.max_steps > 0 && cur_steps_ >= *gc.max_steps));
  set_truncated(false);
  write_features();
}

}  // namespace seac::sim
