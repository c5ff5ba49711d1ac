// Physics warehouse: the Multi-Robot Warehouse (rware v2, sim/grid/rware.h)
// as a MuJoCo world. Layout, requests, deliveries, rewards, episode ends and
// observations are the grid warehouse's; positions, headings and carried
// shelves come from the physics.
//
// Scene (models/warehouse/scene.xml, generated from the same RwareConfig as
// the grid warehouse: grid size, shelf cells, goals, custom layout strings):
// one robot per agent (models/warehouse_robot: omnidirectional planar base +
// lift), one shelf per shelf cell (models/shelf), goal pads, walls around the
// grid. One cell is 1 m; world x = column, world y = rows - 1 - row.
//
// Rules as physics:
// - Robots collide with each other and the walls. An empty robot drives under
//   standing shelves (contact classes, see the scene; one contact bit per
//   robot, so at most 27 robots).
// - Picking up: the robot's grip weld (lift -> shelf) is switched on at the
//   current relative pose, the shelf's brakes (joint damping) are released
//   and it joins the lifted contact class; the lift raises it 0.1 m. A lifted
//   shelf rides on its robot and collides with standing shelves, lifted
//   shelves, the other robots (not its carrier) and the walls. Setting down (only off the corridors,
//   as rware) lowers the lift, then switches the weld off, the brakes on and
//   the shelf back to the standing class.
// - After each control period the discrete state is read off the physics:
//   a robot's cell is its rounded position (if two robots round to one cell,
//   or a carrier to a standing shelf's cell, the one farther from the centre
//   keeps its previous cell), its heading the nearest of the four
//   directions, a carried shelf is in its carrier's cell. That state goes into
//   a grid warehouse (RwareEnv::load_discrete) that then takes one all-NOOP step:
//   its goal processing, request draws, rewards, step counting, end of
//   episode and observation are exactly rware's. Its generator is this
//   environment's generator (handed in and taken back every step).
// - Two-stage rewards for setting down are added here as rware does.
//
// Actions (`control=`):
// - discrete (the default): rware's actions (NOOP, FORWARD, LEFT, RIGHT,
//   TOGGLE_LOAD) through the macro adapter (sim/adapter/robot_macro.h) over
//   one control period;
// - continuous: a Box of the robot's four actuators' ctrlrange ([-1, 1]
//   each: forward force, strafe force (times the 1500 N gear), yaw torque
//   (times 300 N m), lift servo target), held for one control period; floats
//   outside it are clipped. Raising the lowered lift under a shelf picks it
//   up, lowering it off the corridors sets it down.
//
// Observation:
// - discrete: the grid warehouse's observation of the discrete state; with
//   continuous_features, 8 more floats per agent: x, y (m), cos and sin of
//   the heading, vx, vy (m/s), yaw rate (rad/s), lift height (m).
// - continuous: a layout in the robot's own frame (forward, left), with no
//   grid in it; see continuous_obs_size() and models/warehouse_robot/README.md.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/adapter/robot_macro.h"
#include "sim/env.h"
#include "sim/grid/rware.h"
#include "sim/physics/mujoco_util.h"
#include "sim/physics/params.h"

namespace seac::sim {

struct MjRwareConfig {
  RwareConfig grid;                  // rware's parameters (msg_bits must be 0)
  double timestep = 0.0625;          // MuJoCo timestep, s (1/16: 8 steps per period)
  double control_period = 0.5;       // s per step (macro action or continuous control)
  bool continuous_features = false;  // append pose / velocity features to observations (discrete)
  physics::Control control = physics::Control::kDiscrete;  // control=discrete|continuous

  // rware's keys plus "timestep", "control_period", "continuous_features", "control".
  static MjRwareConfig from_json(const nlohmann::json& params);
  nlohmann::json to_json() const;
  void validate() const;
};

class MjRwareEnv final : public Env {
 public:
  explicit MjRwareEnv(MjRwareConfig config);

  std::string family() const override { return "mj-rware"; }
  void seed(std::uint64_t seed) override;
  using Env::reset;
  void reset() override;
  nlohmann::json state() const override;
  void set_state(const nlohmann::json& state) override;
  void write_observations() override;

  const MjRwareConfig& config() const { return config_; }
  // Sizes of the continuous-mode observation: nearest robots, nearest
  // shelves, nearest requested shelves, goals.
  struct ObsCounts {
    int robots = 0, shelves = 0, requested = 0, goals = 0;
    int size() const { return 10 + 6 * robots + 5 * shelves + 3 * requested + 2 * goals; }
  };
  const ObsCounts& continuous_obs_counts() const { return counts_; }
  // The MuJoCo scene, for rendering (read only).
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  // The discrete view (cells, headings, carried shelves, request queue) of
  // the current physical state, as a grid warehouse.
  const RwareEnv& grid() const { return grid_; }

  int num_shelves() const { return static_cast<int>(shelf_qadr_.size()); }
  adapter::Pose2 robot_pose(int i) const;
  adapter::Pose2 robot_velocity(int i) const;
  double lift_height(int i) const;
  // Shelf centre (world x, y) and height of its base.
  double shelf_pos(int j, int axis) const;
  int carrying(int i) const { return robots_[static_cast<std::size_t>(i)].carrying; }
  // Whether the last discrete step's macro of robot i gave up (blocked).
  bool blocked(int i) const { return macros_[static_cast<std::size_t>(i)].aborted(); }
  // World coordinates of a cell centre.
  double cell_x(int col) const { return col; }
  double cell_y(int row) const { return grid_.grid_rows() - 1 - row; }

  // The generated MJCF of a configuration.
  static std::string scene_xml(const MjRwareConfig& config, const RwareEnv& layout);

 protected:
  void step_discrete(const int* actions) override;
  void step_box(const float* actions) override;

 private:
  struct Robot {
    int x = 0, y = 0, dir = 0;  // discrete cell and heading
    int carrying = -1;          // shelf index
    bool has_delivered = false;
    bool release = false;       // set down during this period
    double lift_from = -1.0;    // lift control at the start of the macro
    // model indices
    int qadr = 0, dadr = 0, lift_qadr = 0, lift_dadr = 0, act = 0, grip = 0, body = 0, lift_body = 0;
  };

  void place_from_grid();
  void engage(int i, int shelf);
  void release(int i);
  void set_shelf_standing(int j, bool standing, int carrier);
  void simulate(const int* actions, const float* controls);
  void discretise();
  void sync_grid(bool step_grid);
  // After a control period: the discrete state, rware's step, rewards, end, features.
  void finish_step();
  void write_features();
  void write_continuous_obs();
  void colour_requests();
  void robot_controls(int i, int k, double* u);
  double moving_mass(int i) const;
  double moving_inertia(int i) const;

  MjRwareConfig config_;
  RwareEnv grid_;
  physics::ModelPtr model_;
  physics::DataPtr data_;
  ObsCounts counts_;
  std::vector<std::pair<double, int>> near_;  // scratch of write_continuous_obs
  std::vector<float> clipped_;                // scratch of step_box
  int substeps_ = 40;
  adapter::RobotLimits limits_;
  adapter::MacroGains gains_;
  double brake_ = 1e5, lift_lowered_ = 0.01;
  std::vector<Robot> robots_;
  std::vector<adapter::RobotMacro> macros_;
  std::vector<int> shelf_qadr_, shelf_dadr_, shelf_body_, shelf_geom_, shelf_box_;
  std::vector<int> shelf_cell_;     // per shelf: discrete cell (y * cols + x)
  std::vector<int> carrier_;        // per shelf: robot index or -1
  std::vector<int> request_queue_;  // shelf indices
  int cur_steps_ = 0, cur_inactive_steps_ = 0;
  std::vector<float> extra_rewards_;
  std::vector<int> noop_, occupied_, order_;
  std::vector<double> dist_;
  std::vector<RwareEnv::Agent> grid_agents_;  // the discrete state handed to grid_
  std::vector<RwareEnv::Shelf> grid_shelves_;
};

}  // namespace seac::sim
