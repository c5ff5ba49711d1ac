#include "sim/adapter/robot_macro.h"

#include <cmath>

#include <catch2/catch.hpp>

#include "sim/adapter/particle_actions.h"

using namespace seac::sim::adapter;

namespace {
constexpr double kPi = 3.14159265358979323846;

// Integrates a free 25 kg base the way MuJoCo's Euler step does (no damping),
// with the controller in the loop, for one macro.
Pose2 run_macro(int action, Pose2 start, bool target_ok, int substeps = 8, double h = 0.0625) {
  RobotMacro macro;
  macro.begin(action, start, 1.0, substeps * h, target_ok, MacroGains{});
  RobotLimits lim;
  lim.damping_xy = lim.damping_yaw = 0.0;
  Pose2 p = start, v;
  const double m = 25.0, inertia = 1.5;
  for (int k = 0; k < substeps; ++k) {
    double u[3];
    macro.controls(k, h, p, v, m, inertia, lim, u);
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    const double fx = lim.max_force * (c * u[0] - s * u[1]), fy = lim.max_force * (s * u[0] + c * u[1]);
    v.x += h * fx / m;
    v.y += h * fy / m;
    v.yaw += h * lim.max_torque * u[2] / inertia;
    p.x += h * v.x;
    p.y += h * v.y;
    p.yaw += h * v.yaw;
  }
  return p;
}

}  // namespace

TEST_CASE("adapter: headings of the grid directions", "[adapter]") {
  CHECK(dir_yaw(0) == Approx(kPi / 2));  // up = +y
  CHECK(dir_yaw(1) == Approx(-kPi / 2));
  CHECK(dir_yaw(2) == Approx(kPi));
  CHECK(dir_yaw(3) == Approx(0.0));
  for (int d = 0; d < 4; ++d) {
    CHECK(yaw_dir(dir_yaw(d)) == d);
    CHECK(yaw_dir(dir_yaw(d) + 0.3) == d);
    CHECK(yaw_dir(dir_yaw(d) + 4 * kPi - 0.3) == d);
  }
  CHECK(wrap_angle(3 * kPi / 2) == Approx(-kPi / 2));
  CHECK(wrap_angle(-kPi) == Approx(kPi));
}

TEST_CASE("adapter: macros reach their targets on the integrator's own dynamics", "[adapter]") {
  const Pose2 start{2.0, 3.0, kPi / 2};  // facing up (+y)
  const Pose2 f = run_macro(RobotMacro::kForward, start, true);
  CHECK(f.x == Approx(2.0).margin(1e-3));
  CHECK(f.y == Approx(4.0).margin(1e-3));
  const Pose2 l = run_macro(RobotMacro::kLeft, start, true);
  CHECK(l.yaw == Approx(kPi).margin(1e-3));
  CHECK(std::hypot(l.x - 2.0, l.y - 3.0) < 1e-3);
  const Pose2 r = run_macro(RobotMacro::kRight, start, true);
  CHECK(r.yaw == Approx(0.0).margin(1e-3));
  const Pose2 edge = run_macro(RobotMacro::kForward, start, false);  // off the map: hold
  CHECK(std::hypot(edge.x - 2.0, edge.y - 3.0) < 1e-9);
  const Pose2 n = run_macro(RobotMacro::kNoop, Pose2{2.1, 3.0, kPi / 2 + 0.05}, true);
  CHECK(n.x == Approx(2.1).margin(1e-3));  // NOOP holds the pose it is given
}

TEST_CASE("adapter: a blocked FORWARD gives up and heads back", "[adapter]") {
  RobotMacro macro;
  const Pose2 start{0.0, 0.0, 0.0};
  macro.begin(RobotMacro::kForward, start, 1.0, 0.5, true, MacroGains{});
  RobotLimits lim;
  double u[3];
  // the robot does not move at all (a wall): the reference runs away
  for (int k = 0; k < 8; ++k) macro.controls(k, 0.0625, start, Pose2{}, 25.0, 1.5, lim, u);
  CHECK(macro.aborted());
  macro.controls(7, 0.0625, Pose2{0.1, 0.0, 0.0}, Pose2{}, 25.0, 1.5, lim, u);
  CHECK(u[0] < 0.0);  // pushes back towards the start
}

TEST_CASE("adapter: MPE's discrete particle actions", "[adapter]") {
  float u[2];
  particle_controls(0, u);
  CHECK((u[0] == 0.0f && u[1] == 0.0f));
  particle_controls(1, u);
  CHECK((u[0] == 1.0f && u[1] == 0.0f));
  particle_controls(2, u);
  CHECK((u[0] == -1.0f && u[1] == 0.0f));
  particle_controls(3, u);
  CHECK((u[0] == 0.0f && u[1] == 1.0f));
  particle_controls(4, u);
  CHECK((u[0] == 0.0f && u[1] == -1.0f));
}
