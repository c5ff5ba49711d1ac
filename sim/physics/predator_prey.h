// Physics predator-prey: the sparse-reward predator-prey task of the SEAC
// paper on the physical parameters of PettingZoo MPE `simple_tag`
// (pettingzoo/mpe/scenarios/simple_tag.py, pettingzoo/mpe/_mpe_utils/core.py),
// simulated by MuJoCo instead of MPE's own integrator.
//
// Scene: models/predator_prey/scene.xml with one body per predator, prey and
// obstacle generated from models/{predator,prey,obstacle}/. Particles slide in
// the plane (two slide joints, one motor per axis, viscous damping that
// matches MPE's 0.25 per 0.1 s); obstacles are mocap bodies placed at reset.
//
// Rules:
// - Agents are the predators (default 3: radius 0.075, accel 3.0, max speed
//   1.0). The prey (radius 0.05, accel 4.0, max speed 1.3) is scripted: it
//   accelerates along the normalised sum of  (prey - predator) / |d|^2  over
//   the predators plus a push away from the arena border that grows as
//   1 / (gap to the border); its acceleration and speed cap are scaled by
//   `prey_speed` (the paper's prey was slower than its predators).
// - A speed governor in each particle's controller cancels the control
//   component along the velocity while the speed exceeds the particle's max
//   speed (MPE clips the velocity instead; no state is written here).
// - One step = MPE's 0.1 s control period = `substeps` MuJoCo steps.
// - Reward, the same for every predator: +1 if at least two predators touched
//   the prey (centre distance <= sum of radii at the end of any substep of the
//   step); minus, per predator, its own border penalty: for each coordinate
//   with |x| > 1, min(exp(2|x| - 2), 10) (simple_tag's `bound` beyond the
//   arena edge), times `boundary_penalty`.
// - Episodes last `max_cycles` steps (25); the last step sets truncated
//   (a time limit, as PettingZoo's max_cycles, bootstrapped by the
//   learners); done stays false, as in MPE.
// - Observation of predator i (simple_tag's adversary observation): own
//   velocity (2), own position (2), obstacle positions relative to it (2 per
//   obstacle), other agents' positions relative to it (other predators in
//   order, then the prey; 2 each), prey velocity (2): 16 floats by default.
// - Actions: discrete MPE set per predator (sim/adapter/particle_actions.h),
//   with control=discrete (the default); with control=continuous the action
//   space is a Box of the two motors' ctrlrange ([-1, 1] each: x then y
//   force, times the gear = mass * accel), floats outside it are clipped.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"
#include "sim/physics/mujoco_util.h"
#include "sim/physics/params.h"

namespace seac::sim {

struct MjPredatorPreyConfig {
  int n_predators = 3;          // agents
  int n_obstacles = 2;          // static obstacles
  int max_cycles = 25;          // steps per episode
  double prey_speed = 0.5;      // prey accel and max-speed scale, in (0, 1]
  double boundary_penalty = 1.0;  // weight of the leaving-the-arena penalty, >= 0
  double timestep = 0.02;       // MuJoCo timestep (s); 0.1 / timestep must be an integer
  physics::Control control = physics::Control::kDiscrete;  // control=discrete|continuous

  static MjPredatorPreyConfig from_json(const nlohmann::json& params);
  nlohmann::json to_json() const;
  void validate() const;
};

class MjPredatorPreyEnv final : public Env {
 public:
  explicit MjPredatorPreyEnv(MjPredatorPreyConfig config);

  std::string family() const override { return "mj-predator-prey"; }
  void seed(std::uint64_t seed) override;
  void reset() override;
  using Env::reset;
  nlohmann::json state() const override;
  void set_state(const nlohmann::json& state) override;
  void write_observations() override;

  const MjPredatorPreyConfig& config() const { return config_; }
  // The MuJoCo scene, for rendering (read only).
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  int steps() const { return steps_; }

  // Entity positions/velocities (x, y): predators 0..n-1, then the prey.
  double pos(int entity, int axis) const;
  double vel(int entity, int axis) const;
  double obstacle_pos(int k, int axis) const;
  double radius(int entity) const;
  // Whether at least two predators touched the prey during the last step.
  bool caught() const { return caught_; }

  // The generated MJCF of a configuration (for tests and `seac render`).
  static std::string scene_xml(const MjPredatorPreyConfig& config);

 protected:
  void step_discrete(const int* actions) override;
  void step_box(const float* actions) override;

 private:
  void advance(const float* predator_controls);
  void prey_controls(double* u) const;
  void apply_controls(int entity, double ux, double uy);
  int touching_predators() const;

  MjPredatorPreyConfig config_;
  physics::ModelPtr model_;
  physics::DataPtr data_;
  int substeps_ = 5;
  int entities_ = 0;                 // predators + prey
  std::vector<int> qadr_, dadr_;     // per entity: qpos / qvel address of the x joint
  std::vector<int> act_;             // per entity: actuator id of the x motor
  std::vector<double> radius_, accel_, max_speed_;
  std::vector<int> obstacle_mocap_;  // per obstacle: mocap id
  double arena_ = 1.0;
  int steps_ = 0;
  bool caught_ = false;
  std::vector<float> controls_;      // scratch: 2 per predator
  std::vector<double> placed_;       // scratch of reset: x, y, radius per placed body
};

}  // namespace seac::sim
