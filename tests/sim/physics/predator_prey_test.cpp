// mj-predator-prey-v1 (sim/physics/predator_prey.*) against the exact MPE
// port (sim/mpe/simple_tag.*): without contacts the same trajectories
// within 1e-6 m (both control modes); with contacts, the measured
// differences of README's table (penetration, how long a touch lasts, touch
// rates); the model's parameters and solref; rules, observations, rewards,
// resets, the state schema and errors.
//
// Every world here names its prey explicitly (scripted, random or still).
#include "sim/physics/predator_prey.h"

#include <algorithm>
#include <array>
#include <functional>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "sim/adapter/particle_actions.h"
#include "sim/mpe/simple_tag.h"
#include "sim/registry.h"

using seac::sim::Error;
using seac::sim::MjPredatorPreyConfig;
using seac::sim::MjPredatorPreyEnv;
using seac::sim::MpeReward;
using seac::sim::MpeSimpleTagEnv;
using seac::sim::MpeTagConfig;
using seac::sim::PreyKind;
using seac::sim::Rng;
using seac::sim::physics::Control;
using seac::sim::physics::warning_count;
using seac::sim::physics::warning_text;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {

// An agent's (x, y, vx, vy).
using Agent = std::array<double, 4>;
using Point = std::array<double, 2>;

struct Sizes {
  int predators = 3, prey = 1, landmarks = 2;
  PreyKind prey_kind = PreyKind::kStill;
  Control control = Control::kDiscrete;
  MpeReward reward = MpeReward::kSparse;
  int max_cycles = 25;
};

// The parameters both worlds have (the same names in both configs).
template <typename Config>
Config shared_config(const Sizes& s) {
  Config c;
  c.num_adversaries = s.predators;
  c.num_good = s.prey;
  c.num_obstacles = s.landmarks;
  c.prey = s.prey_kind;
  c.reward = s.reward;
  c.max_cycles = s.max_cycles;
  return c;
}

MpeTagConfig port_config(const Sizes& s) { return shared_config<MpeTagConfig>(s); }

MjPredatorPreyConfig mj_config(const Sizes& s) {
  MjPredatorPreyConfig c = shared_config<MjPredatorPreyConfig>(s);
  c.control = s.control;
  return c;
}

// The shared state schema: agents (predators, then prey), landmarks.
json state_of(const std::string& env, const json& params, const std::vector<Agent>& agents,
              const std::vector<Point>& landmarks) {
  json a = json::array(), l = json::array();
  for (const auto& x : agents) a.push_back(json{{"p_pos", {x[0], x[1]}}, {"p_vel", {x[2], x[3]}}});
  for (const auto& p : landmarks) l.push_back(json{{"p_pos", {p[0], p[1]}}});
  return json{{"env", env}, {"params", params}, {"step", 0}, {"agents", a}, {"landmarks", l}};
}

// The same world twice: the port and v1, set to the same state.
struct Twins {
  MpeSimpleTagEnv port;
  MjPredatorPreyEnv mj;
  Twins(const Sizes& s, const std::vector<Agent>& agents, const std::vector<Point>& landmarks)
      : port(port_config(s)), mj(mj_config(s)) {
    port.set_state(state_of("mpe-simple-tag", port.config().to_json(), agents, landmarks));
    mj.set_state(state_of("mj-predator-prey", mj.config().to_json(), agents, landmarks));
  }
  // Centre distance minus the sum of radii of agents a and b (negative: overlap).
  double port_gap(int a, int b) const {
    return std::hypot(port.pos(a)[0] - port.pos(b)[0], port.pos(a)[1] - port.pos(b)[1]) - port.size(a) -
           port.size(b);
  }
  double mj_gap(int a, int b) const {
    return std::hypot(mj.pos(a, 0) - mj.pos(b, 0), mj.pos(a, 1) - mj.pos(b, 1)) - mj.radius(a) - mj.radius(b);
  }
};

// Replays a fixed action sequence for the prey (the same in both worlds).
class ReplayPrey final : public seac::sim::PreyPolicy {
 public:
  explicit ReplayPrey(std::vector<int> seq) : seq_(std::move(seq)) {}
  int act(int, const double*, int, Rng&) override { return seq_[t_++ % seq_.size()]; }

 private:
  std::vector<int> seq_;
  std::size_t t_ = 0;
};

// Smallest centre distance minus radii of two entities moving linearly from
// (p, p + dt v) over one step, for every pair of the port's entities.
double min_gap_over_step(const MpeSimpleTagEnv& e, const std::vector<double>& before) {
  const int n = e.num_world_agents(), ne = n + e.config().num_obstacles;
  double best = INFINITY;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < ne; ++b) {
      const double x0 = before[2 * a] - before[2 * b], y0 = before[2 * a + 1] - before[2 * b + 1];
      const double x1 = e.pos(a)[0] - e.pos(b)[0], y1 = e.pos(a)[1] - e.pos(b)[1];
      const double dx = x1 - x0, dy = y1 - y0, dd = dx * dx + dy * dy;
      const double t = dd > 0 ? std::clamp(-(x0 * dx + y0 * dy) / dd, 0.0, 1.0) : 0.0;
      best = std::min(best, std::hypot(x0 + t * dx, y0 + t * dy) - e.size(a) - e.size(b));
    }
  return best;
}

// The port's is_collision (centre distance < sum of radii) of entities a, b.
bool port_touch(const MpeSimpleTagEnv& e, int a, int b) {
  return std::hypot(e.pos(a)[0] - e.pos(b)[0], e.pos(a)[1] - e.pos(b)[1]) < e.size(a) + e.size(b);
}

std::vector<double> positions(const MpeSimpleTagEnv& e) {
  std::vector<double> p;
  for (int i = 0; i < e.num_world_agents() + e.config().num_obstacles; ++i) p.insert(p.end(), e.pos(i), e.pos(i) + 2);
  return p;
}

// One push / collision scenario: maximum overlap and the steps touching
// (is_collision of agents a and b after the step) in both worlds.
struct Touches {
  double max_overlap = 0;
  int steps = 0, first = -1, last = -1;
  void add(int t, double gap) {
    max_overlap = std::max(max_overlap, -gap);
    if (gap < 0) {
      ++steps;
      if (first < 0) first = t;
      last = t;
    }
  }
};

struct Scenario {
  Touches port, mj;
};

Scenario run_scenario(const std::vector<Agent>& agents, const std::vector<Point>& landmarks,
                      const std::vector<std::array<int, 2>>& actions, int a, int b, int steps) {
  Sizes s;
  s.predators = 2;
  s.landmarks = static_cast<int>(landmarks.size());
  s.max_cycles = 1000;
  Twins w(s, agents, landmarks);
  Scenario out;
  for (int t = 1; t <= steps; ++t) {
    const auto& act = actions[std::min<std::size_t>(static_cast<std::size_t>(t - 1), actions.size() - 1)];
    w.port.step(act.data());
    w.mj.step(act.data());
    if (b >= 0) {
      out.port.add(t, w.port_gap(a, b));
      out.mj.add(t, w.mj_gap(a, b));
    } else {  // b < 0: landmark 0
      const double* lp = w.port.pos(w.port.num_world_agents());
      out.port.add(t, std::hypot(w.port.pos(a)[0] - lp[0], w.port.pos(a)[1] - lp[1]) - 0.075 - 0.2);
      out.mj.add(t, std::hypot(w.mj.pos(a, 0) - w.mj.landmark_pos(0, 0), w.mj.pos(a, 1) - w.mj.landmark_pos(0, 1)) -
                        0.075 - 0.2);
    }
  }
  return out;
}

}  // namespace

TEST_CASE("mj-predator-prey-v1: the model carries simple_tag's parameters; no joint damping, no actuator",
          "[physics][predator_prey]") {
  Sizes s;
  s.prey = 2;
  MjPredatorPreyEnv env(mj_config(s));
  const mjModel* m = env.model();
  CHECK(env.num_agents() == 3);
  CHECK(env.num_world_agents() == 5);
  CHECK(env.substeps() == 5);
  CHECK(m->nu == 0);
  for (int j = 0; j < m->njnt; ++j) CHECK(m->dof_damping[m->jnt_dofadr[j]] == 0.0);
  for (int j = 0; j < m->njnt; ++j) CHECK(m->dof_armature[m->jnt_dofadr[j]] == 0.0);
  CHECK(m->opt.integrator == mjINT_EULER);
  CHECK((m->opt.disableflags & mjDSBL_WARMSTART) != 0);
  CHECK(env.control_period() == MpeSimpleTagEnv::kDt);
  CHECK(env.damping() == MpeSimpleTagEnv::kDamping);
  for (int i = 0; i < 3; ++i) {
    CHECK(env.radius(i) == MpeSimpleTagEnv::kAdversarySize);
    CHECK(env.accel(i) == MpeSimpleTagEnv::kAdversaryAccel);
    CHECK(env.max_speed(i) == MpeSimpleTagEnv::kAdversaryMaxSpeed);
    CHECK(env.mass(i) == MpeSimpleTagEnv::kMass);
  }
  for (int i = 3; i < 5; ++i) {
    CHECK(env.radius(i) == MpeSimpleTagEnv::kGoodSize);
    CHECK(env.accel(i) == MpeSimpleTagEnv::kGoodAccel);
    CHECK(env.max_speed(i) == MpeSimpleTagEnv::kGoodMaxSpeed);
    CHECK(env.mass(i) == MpeSimpleTagEnv::kMass);
  }
  CHECK(env.radius(5) == MpeSimpleTagEnv::kLandmarkSize);
  CHECK(env.radius(6) == MpeSimpleTagEnv::kLandmarkSize);
  // 16 floats for a predator with one prey (the port's layout); 20 with two.
  CHECK(env.obs_size() == 20);
  CHECK(MjPredatorPreyEnv(mj_config(Sizes{})).obs_size() == 16);
  CHECK(MjPredatorPreyEnv(mj_config(Sizes{})).world_obs_size(3) == 14);
}

TEST_CASE("mj-predator-prey-v1: every solref time constant is at least twice the timestep; contact stiffness "
          "is MPE's",
          "[physics][predator_prey]") {
  for (double h : {0.01, 0.02, 0.05, 0.1}) {
    INFO("timestep " << h);
    MjPredatorPreyConfig c = mj_config(Sizes{});
    c.timestep = h;
    MjPredatorPreyEnv env(c);
    const mjModel* m = env.model();
    REQUIRE(m->opt.timestep == h);
    CHECK(env.substeps() == static_cast<int>(std::lround(0.1 / h)));
    // MuJoCo silently raises a time constant below 2 timesteps (refsafe).
    for (int g = 0; g < m->ngeom; ++g) CHECK(m->geom_solref[mjNREF * g] >= 2 * h);
    for (int j = 0; j < m->njnt; ++j) CHECK(m->jnt_limited[j] == 0);  // so no joint solref is used
    CHECK((m->opt.disableflags & mjDSBL_REFSAFE) == 0);
    CHECK(m->npair == 0);
    CHECK(m->neq == 0);
    CHECK(m->ntendon == 0);
  }
  // The contact of two geoms mixes their solref by solmix (MuJoCo's rule);
  // its natural frequency squared, 1 / (timeconst dampratio)^2, is the
  // stiffness per unit of the contact's mass: MPE's 100 N/m on each of two
  // 1 kg particles is 200 /s^2 of relative acceleration, and 100 /s^2
  // against an obstacle. The damping 2 / timeconst is 0.2 /s.
  MjPredatorPreyEnv env(mj_config(Sizes{}));
  const mjModel* m = env.model();
  auto stiffness = [m](int g1, int g2) {
    const double w1 = m->geom_solmix[g1], w2 = m->geom_solmix[g2];
    const double mix = w1 / (w1 + w2);
    const double tc = mix * m->geom_solref[mjNREF * g1] + (1 - mix) * m->geom_solref[mjNREF * g2];
    const double zeta = mix * m->geom_solref[mjNREF * g1 + 1] + (1 - mix) * m->geom_solref[mjNREF * g2 + 1];
    return 1 / (tc * zeta * tc * zeta);
  };
  const int pred = mj_name2id(m, mjOBJ_GEOM, "predator0"), pred1 = mj_name2id(m, mjOBJ_GEOM, "predator1");
  const int prey = mj_name2id(m, mjOBJ_GEOM, "prey0"), obst = mj_name2id(m, mjOBJ_GEOM, "obstacle0");
  CHECK(stiffness(pred, pred1) == Approx(200).epsilon(1e-3));
  CHECK(stiffness(pred, prey) == Approx(200).epsilon(1e-3));
  CHECK(stiffness(pred, obst) == Approx(100).epsilon(1e-3));
  CHECK(stiffness(obst, prey) == Approx(100).epsilon(1e-3));
  CHECK(2 / m->geom_solref[mjNREF * pred] == Approx(0.2));
  // Impedance 0.02 at every depth: 98% of the other forces along the normal
  // pass the contact, as they pass MPE's penalty force.
  CHECK(m->geom_solimp[mjNIMP * pred] == 0.02);
  CHECK(m->geom_solimp[mjNIMP * pred + 1] == 0.02);
}

TEST_CASE("mj-predator-prey-v1: without contacts, the port's trajectories within 1e-6 m over 25 steps",
          "[physics][predator_prey][calibration]") {
  const Control mode = GENERATE(Control::kDiscrete, Control::kContinuous);
  INFO("control " << seac::sim::physics::control_name(mode));
  Rng rng(mode == Control::kDiscrete ? 17 : 18);
  double worst_pos = 0, worst_vel = 0, worst_obs = 0;
  int accepted = 0, tried = 0;
  while (accepted < 20) {
    ++tried;
    REQUIRE(tried < 2000);
    // Entities spread over [-4, 4]^2, random starting velocities, random
    // actions for 25 steps; a draw in which any two entities come within
    // 0.02 of touching at any time is drawn again.
    std::vector<Agent> agents(4);
    std::vector<Point> landmarks(2);
    for (auto& a : agents) a = {rng.uniform() * 8 - 4, rng.uniform() * 8 - 4, rng.uniform() * 2 - 1, rng.uniform() * 2 - 1};
    for (auto& l : landmarks) l = {rng.uniform() * 8 - 4, rng.uniform() * 8 - 4};
    std::vector<int> acts(25 * 3), prey(25);
    for (int& a : acts) a = static_cast<int>(rng.below(5));
    for (int& a : prey) a = static_cast<int>(rng.below(5));
    Sizes s;
    s.control = mode;
    Twins w(s, agents, landmarks);
    w.port.set_prey_policy(std::make_shared<ReplayPrey>(prey));
    w.mj.set_prey_policy(std::make_shared<ReplayPrey>(prey));
    // First the port alone, to see whether the draw stays apart.
    MpeSimpleTagEnv probe(port_config(s));
    probe.set_state(w.port.state());
    probe.set_prey_policy(std::make_shared<ReplayPrey>(prey));
    bool apart = true;
    for (int t = 0; t < 25 && apart; ++t) {
      const std::vector<double> before = positions(probe);
      probe.step(acts.data() + 3 * t);
      apart = min_gap_over_step(probe, before) > 0.02;
    }
    if (!apart) continue;
    ++accepted;
    for (int t = 0; t < 25; ++t) {
      w.port.step(acts.data() + 3 * t);
      if (mode == Control::kDiscrete) {
        w.mj.step(acts.data() + 3 * t);
      } else {  // the discrete action's u as a Box action
        float u[6];
        for (int i = 0; i < 3; ++i) seac::sim::adapter::particle_controls(acts[3 * t + i], u + 2 * i);
        w.mj.step(u);
      }
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 2; ++k) {
          worst_pos = std::max(worst_pos, std::fabs(w.mj.pos(i, k) - w.port.pos(i)[k]));
          worst_vel = std::max(worst_vel, std::fabs(w.mj.vel(i, k) - w.port.vel(i)[k]));
        }
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 16; ++k)
          worst_obs = std::max(worst_obs, static_cast<double>(std::fabs(w.mj.obs(i)[k] - w.port.obs(i)[k])));
      for (int i = 0; i < 3; ++i) REQUIRE(w.mj.rewards()[i] == Approx(w.port.rewards()[i]).margin(1e-6));
      REQUIRE(w.mj.truncated() == w.port.truncated());
    }
    CHECK(w.mj.steps() == 25);
  }
  INFO("worst position error " << worst_pos << " m, velocity " << worst_vel << " m/s, observation " << worst_obs);
  CHECK(worst_pos < 1e-6);
  CHECK(worst_vel < 1e-6);
  CHECK(worst_obs < 1e-5);  // float observations of coordinates up to ~8
  // In fact the worlds agree to rounding.
  CHECK(worst_pos < 1e-12);
  CHECK(worst_vel < 1e-12);
}

TEST_CASE("mj-predator-prey-v1: MPE's per-step velocity rule, discrete mapping and the Box",
          "[physics][predator_prey]") {
  const std::vector<Agent> apart = {{-2, -2, 0, 0}, {2, 2, 0, 0}, {2, -2, 0, 0}, {-2, 2, 0, 0}};
  const std::vector<Point> lm = {{0, 3}, {3, 0}};
  SECTION("from rest, one step of action k gives 0.3 m/s along MPE's axis k (v0 gave 0.254)") {
    const int a = GENERATE(1, 2, 3, 4);
    Twins w(Sizes{}, apart, lm);
    const int acts[3] = {a, 0, 0};
    w.mj.step(acts);
    const double want[5][2] = {{0, 0}, {0.3, 0}, {-0.3, 0}, {0, 0.3}, {0, -0.3}};
    CHECK(w.mj.vel(0, 0) == Approx(want[a][0]).margin(1e-12));
    CHECK(w.mj.vel(0, 1) == Approx(want[a][1]).margin(1e-12));
    CHECK(w.mj.pos(0, 0) == Approx(-2 + 0.1 * want[a][0]).margin(1e-12));
    CHECK(w.mj.pos(0, 1) == Approx(-2 + 0.1 * want[a][1]).margin(1e-12));
  }
  SECTION("damping 0.25 per step and the speed clip at max speed") {
    std::vector<Agent> fast = apart;
    fast[0] = {-2, -2, 0.8, 0};
    fast[3] = {-2, 2, 2.0, 0};  // the prey, beyond its max speed
    Twins w(Sizes{}, fast, lm);
    const int none[3] = {0, 0, 0};
    w.mj.step(none);
    CHECK(w.mj.vel(0, 0) == Approx(0.6).margin(1e-12));
    CHECK(w.mj.vel(3, 0) == Approx(1.3).margin(1e-12));  // 0.75 * 2 = 1.5, clipped to 1.3
    const int right[3] = {1, 0, 0};
    for (int t = 0; t < 10; ++t) w.mj.step(right);
    CHECK(std::hypot(w.mj.vel(0, 0), w.mj.vel(0, 1)) == Approx(1.0).margin(1e-12));
  }
  SECTION("control=continuous: u in [-1, 1]^2, force accel * u, clipped, NaN refused") {
    Sizes s;
    s.control = Control::kContinuous;
    Twins w(s, apart, lm);
    REQUIRE_FALSE(w.mj.action_space().discrete());
    CHECK(w.mj.action_space().low == std::vector<float>{-1.0f, -1.0f});
    CHECK(w.mj.action_space().high == std::vector<float>{1.0f, 1.0f});
    CHECK(w.mj.state()["params"]["control"] == "continuous");
    const json start = w.mj.state();
    const float u[6] = {0.5f, -0.25f, 5.0f, 0, 0, -7.0f};
    w.mj.step(u);
    CHECK(w.mj.vel(0, 0) == Approx(0.15).margin(1e-12));   // 3 * 0.5 * 0.1
    CHECK(w.mj.vel(0, 1) == Approx(-0.075).margin(1e-12));
    CHECK(w.mj.vel(1, 0) == Approx(0.3).margin(1e-12));    // 5 clipped to 1
    CHECK(w.mj.vel(2, 1) == Approx(-0.3).margin(1e-12));   // -7 clipped to -1
    w.mj.set_state(start);
    const float nan[6] = {0, 0, 0, std::numeric_limits<float>::quiet_NaN(), 0, 0};
    CHECK_THROWS_WITH(w.mj.step(nan), Contains("control 1 of agent 1 is NaN"));
    const float inf[6] = {0, 0, 0, 0, -std::numeric_limits<float>::infinity(), 0};
    CHECK_THROWS_WITH(w.mj.step(inf), Contains("control 0 of agent 2 is -infinity"));
    CHECK(w.mj.state() == start);
    const int ints[3] = {0, 0, 0};
    CHECK_THROWS_WITH(w.mj.step(ints), Contains("takes float actions"));
  }
}

// The measured differences between MuJoCo's contacts and MPE's penalty
// force (models/predator_prey/README.md). Distances in m, steps of 0.1 s.
TEST_CASE("mj-predator-prey-v1: contacts differ from MPE's penalty force by the measured amounts",
          "[physics][predator_prey][contact]") {
  SECTION("a predator driven into the still prey (action +x every step)") {
    const Scenario s = run_scenario({{-0.5, 0, 0, 0}, {-0.8, 0.8, 0, 0}, {0, 0, 0, 0}}, {}, {{1, 0}}, 0, 2, 20);
    // MPE: the first touch after 6 steps, then 10 of the 20 steps touching
    // (bounces), overlap up to 0.057.
    CHECK(s.port.first == 6);
    CHECK(s.port.steps == 10);
    CHECK(s.port.max_overlap == Approx(0.0567).margin(5e-4));
    // MuJoCo: the same first step and count, overlap up to 0.043.
    CHECK(s.mj.first == 6);
    CHECK(s.mj.steps == Approx(10).margin(1));
    CHECK(s.mj.max_overlap == Approx(0.0431).margin(3e-3));
  }
  SECTION("a push of three steps, then coasting: how long one touch lasts") {
    const Scenario s =
        run_scenario({{-0.3, 0, 0, 0}, {-0.8, 0.8, 0, 0}, {0, 0, 0, 0}}, {}, {{1, 0}, {1, 0}, {1, 0}, {0, 0}}, 0, 2, 20);
    CHECK(s.port.first == 4);
    CHECK(s.port.steps == 2);
    CHECK(s.port.max_overlap == Approx(0.0289).margin(5e-4));
    CHECK(s.mj.first == 4);
    CHECK(s.mj.steps == 2);
    CHECK(s.mj.max_overlap == Approx(0.0247).margin(2e-3));
  }
  SECTION("two predators head-on at full speed, both pushing on") {
    const Scenario s =
        run_scenario({{-0.4, 0, 1, 0}, {0.4, 0, -1, 0}, {0, 0.8, 0, 0}}, {}, {{1, 2}}, 0, 1, 15);
    // MPE: the centres meet (overlap 0.15, the sum of radii), 7 touching
    // steps from step 4 to 15.
    CHECK(s.port.first == 4);
    CHECK(s.port.steps == 7);
    CHECK(s.port.max_overlap == Approx(0.15).margin(5e-4));
    CHECK(s.mj.first == 4);
    CHECK(s.mj.steps == Approx(7).margin(1));
    CHECK(s.mj.max_overlap == Approx(0.111).margin(5e-3));
  }
  SECTION("a predator pushing into an obstacle") {
    const Scenario s = run_scenario({{-0.6, 0, 0, 0}, {-0.8, 0.8, 0, 0}, {0.8, -0.8, 0, 0}}, {{0, 0}}, {{1, 0}}, 0, -1, 30);
    CHECK(s.port.max_overlap == Approx(0.1033).margin(1e-3));
    CHECK(s.mj.max_overlap == Approx(0.0752).margin(5e-3));
    // In touch from step 5 on, with short bounces off: 23 of the 26 steps
    // in MPE, 24 in MuJoCo.
    CHECK(s.port.first == 5);
    CHECK(s.port.last == 30);
    CHECK(s.port.steps == 23);
    CHECK(s.mj.first == 5);
    CHECK(s.mj.last == 30);
    CHECK(s.mj.steps == Approx(24).margin(1));
  }
  SECTION("touch rates under random play, the same episodes in both worlds") {
    Sizes sz;
    sz.prey_kind = PreyKind::kRandom;
    MpeSimpleTagEnv port(port_config(sz));
    MjPredatorPreyEnv mj(mj_config(sz));
    Rng r(1);
    long steps = 0, port_touches = 0, mj_touches = 0, port_obst = 0, mj_obst = 0;
    double port_depth = 0, mj_depth = 0;
    for (int e = 0; e < 400; ++e) {
      port.reset(static_cast<std::uint64_t>(e));
      mj.reset(static_cast<std::uint64_t>(e));
      for (int t = 0; t < 25; ++t) {
        int a[3];
        for (int& x : a) x = static_cast<int>(r.below(5));
        port.step(a);
        mj.step(a);
        ++steps;
        for (int i = 0; i < 3; ++i) {
          if (port_touch(port, i, 3)) {
            ++port_touches;
            port_depth += 0.125 - std::hypot(port.pos(i)[0] - port.pos(3)[0], port.pos(i)[1] - port.pos(3)[1]);
          }
          if (mj.is_collision(i, 3)) {
            ++mj_touches;
            mj_depth += 0.125 - std::hypot(mj.pos(i, 0) - mj.pos(3, 0), mj.pos(i, 1) - mj.pos(3, 1));
          }
        }
        for (int i = 0; i < 4; ++i)
          for (int l = 4; l < 6; ++l) {
            port_obst += port_touch(port, i, l) ? 1 : 0;
            mj_obst += mj.is_collision(i, l) ? 1 : 0;
          }
      }
    }
    const double pr = static_cast<double>(port_touches) / steps, mr = static_cast<double>(mj_touches) / steps;
    INFO("predator-prey touches per step: port " << pr << ", v1 " << mr << "; mean overlap port "
                                                 << port_depth / port_touches << ", v1 " << mj_depth / mj_touches);
    CHECK(mr == Approx(pr).epsilon(0.25));
    CHECK(static_cast<double>(mj_obst) / steps == Approx(static_cast<double>(port_obst) / steps).epsilon(0.1));
    // Touches are shallower in MuJoCo (its spring acts within the step).
    CHECK(mj_depth / mj_touches < port_depth / port_touches);
  }
}

TEST_CASE("mj-predator-prey-v1: a touch is counted once per step, after it (MPE's is_collision)",
          "[physics][predator_prey][sparse]") {
  const std::vector<Point> lm = {{0.8, 0.8}, {-0.8, 0.8}};
  SECTION("two predators that overlap the prey during the step but not after it: no catch") {
    // Overlapping by 0.005 each at the start, leaving at full speed.
    Twins w(Sizes{}, {{-0.12, 0, -1, 0}, {0.12, 0, 1, 0}, {-0.8, -0.8, 0, 0}, {0, 0, 0, 0}}, lm);
    const int away[3] = {2, 1, 0};
    w.mj.step(away);
    CHECK_FALSE(w.mj.is_collision(0, 3));
    CHECK_FALSE(w.mj.is_collision(1, 3));
    for (int i = 0; i < 3; ++i) CHECK(w.mj.rewards()[i] == 0.0f);
  }
  SECTION("two predators overlapping the prey after the step: +1 each (sparse), 10 per pair (dense)") {
    const std::vector<Agent> at = {{-0.2, 0, 1, 0}, {0.2, 0, -1, 0}, {-0.8, -0.8, 0, 0}, {0, 0, 0, 0}};
    Twins w(Sizes{}, at, lm);
    const int in[3] = {1, 2, 0};
    w.mj.step(in);
    REQUIRE(w.mj.is_collision(0, 3));
    REQUIRE(w.mj.is_collision(1, 3));
    for (int i = 0; i < 3; ++i) CHECK(w.mj.rewards()[i] == 1.0f);
    CHECK(w.mj.world_rewards()[3] == -20.0);  // the prey's dense reward: -10 per touching predator
    Sizes dense;
    dense.reward = MpeReward::kDense;
    Twins d(dense, at, lm);
    d.mj.step(in);
    for (int i = 0; i < 3; ++i) CHECK(d.mj.rewards()[i] == 20.0f);
    // One predator alone earns nothing.
    Twins one(Sizes{}, {{-0.2, 0, 1, 0}, {0.7, 0, 0, 0}, {-0.8, -0.8, 0, 0}, {0, 0, 0, 0}}, lm);
    one.mj.step(in);
    REQUIRE(one.mj.is_collision(0, 3));
    for (int i = 0; i < 3; ++i) CHECK(one.mj.rewards()[i] == 0.0f);
  }
  SECTION("the sparse reward's own-bound penalty, as the port's") {
    const std::vector<Agent> at = {{1.3, 0, 0, 0}, {0.95, -0.5, 0, 0}, {-0.5, 0, 0, 0}, {0, 0.5, 0, 0}};
    Twins w(Sizes{}, at, {{-0.6, -0.6}, {0.6, 0.6}});
    const int none[3] = {0, 0, 0};
    w.port.step(none);
    w.mj.step(none);
    CHECK(w.mj.rewards()[0] == Approx(-std::min(std::exp(2 * 1.3 - 2), 10.0)).epsilon(1e-6));
    CHECK(w.mj.rewards()[1] == Approx(-0.5).epsilon(1e-6));
    CHECK(w.mj.rewards()[2] == 0.0f);
    for (int i = 0; i < 3; ++i) CHECK(w.mj.rewards()[i] == w.port.rewards()[i]);
  }
}

TEST_CASE("mj-predator-prey-v1: observations are the port's, for predators and the prey", "[physics][predator_prey]") {
  Sizes s;
  s.prey = 2;
  MpeSimpleTagEnv port(port_config(s));
  MjPredatorPreyEnv mj(mj_config(s));
  port.reset(4);
  json st = port.state();
  st["env"] = "mj-predator-prey";
  st["params"] = mj.config().to_json();
  for (auto& a : st["agents"]) a["p_vel"] = {0.25, -0.5};
  mj.set_state(st);
  port.set_state([&] {
    json p = st;
    p["env"] = "mpe-simple-tag";
    p["params"] = port.config().to_json();
    return p;
  }());
  REQUIRE(mj.obs_size() == port.obs_size());
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < mj.obs_size(); ++k) CHECK(mj.obs(i)[k] == port.obs(i)[k]);
  for (int i = 0; i < 5; ++i) {
    REQUIRE(mj.world_obs_size(i) == port.world_obs_size(i));
    for (int k = 0; k < mj.world_obs_size(i); ++k) CHECK(mj.world_obs(i)[k] == port.world_obs(i)[k]);
  }
}

TEST_CASE("mj-predator-prey-v1: reset draws the port's initial states", "[physics][predator_prey]") {
  MpeSimpleTagEnv port(port_config(Sizes{}));
  MjPredatorPreyEnv mj(mj_config(Sizes{}));
  for (std::uint64_t seed : {0u, 1u, 7u, 123u}) {
    port.reset(seed);
    mj.reset(seed);
    const json a = port.state(), b = mj.state();
    CHECK(a["agents"] == b["agents"]);
    CHECK(a["landmarks"] == b["landmarks"]);
    CHECK(b["step"] == 0);
  }
  // Distributions: agents in [-1, 1)^2, landmarks in [-0.9, 0.9)^2, at rest;
  // overlapping draws are kept (MPE does not draw again).
  double lo = 1, hi = -1, llo = 1, lhi = -1;
  int overlaps = 0;
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    mj.reset(seed);
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 2; ++k) {
        lo = std::min(lo, mj.pos(i, k));
        hi = std::max(hi, mj.pos(i, k));
        REQUIRE(mj.vel(i, k) == 0.0);
      }
    for (int l = 0; l < 2; ++l)
      for (int k = 0; k < 2; ++k) {
        llo = std::min(llo, mj.landmark_pos(l, k));
        lhi = std::max(lhi, mj.landmark_pos(l, k));
      }
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 6; ++b) overlaps += mj.is_collision(a, b) ? 1 : 0;
  }
  CHECK(lo >= -1.0);
  CHECK(lo < -0.98);
  CHECK(hi < 1.0);
  CHECK(hi > 0.98);
  CHECK(llo >= -0.9);
  CHECK(lhi < 0.9);
  CHECK(overlaps > 0);
  // An overlap from the reset is pushed apart without a MuJoCo warning.
  Twins deep(Sizes{}, {{0.05, 0, 0, 0}, {0.5, 0.5, 0, 0}, {-0.5, 0.5, 0, 0}, {0.5, -0.5, 0, 0}}, {{0, 0}, {-0.6, -0.6}});
  const int none[3] = {0, 0, 0};
  // 0.225 m deep: MPE's force 22.5 N is clipped to 1 m/s in its first step;
  // MuJoCo's spring acts within the step, so the predator leaves faster
  // (2.56 m/s after the step) and is outside after 2 steps.
  deep.mj.step(none);
  CHECK(std::hypot(deep.mj.vel(0, 0), deep.mj.vel(0, 1)) == Approx(2.56).margin(0.05));
  deep.mj.step(none);
  CHECK(std::hypot(deep.mj.pos(0, 0), deep.mj.pos(0, 1)) > 0.275);
  deep.port.step(none);
  CHECK(std::hypot(deep.port.vel(0)[0], deep.port.vel(0)[1]) == Approx(1.0));
  CHECK(warning_count(deep.mj.data()) == 0);
}

TEST_CASE("mj-predator-prey-v1: max_cycles sets truncated only; the episode may go on", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(mj_config(Sizes{}));
  env.reset(6);
  const int a[3] = {1, 2, 3};
  for (int t = 0; t < 24; ++t) {
    env.step(a);
    REQUIRE_FALSE(env.truncated());
    REQUIRE_FALSE(env.done());
  }
  env.step(a);
  CHECK(env.truncated());
  CHECK_FALSE(env.done());
  env.step(a);
  CHECK(env.truncated());
  CHECK(env.steps() == 26);
  env.reset();
  CHECK_FALSE(env.truncated());
  CHECK(env.steps() == 0);
}

TEST_CASE("mj-predator-prey-v1: the prey's policies and the set_prey_policy hook", "[physics][predator_prey]") {
  const std::vector<Agent> at = {{-0.4, 0, 0, 0}, {-0.5, 0.1, 0, 0}, {-0.5, -0.1, 0, 0}, {0, 0, 0, 0}};
  const std::vector<Point> lm = {{0, 0.8}, {0, -0.8}};
  const int none[3] = {0, 0, 0};
  SECTION("scripted flees from the predators (MPE's actions: +x here)") {
    Sizes s;
    s.prey_kind = PreyKind::kScripted;
    Twins w(s, at, lm);
    w.port.step(none);
    w.mj.step(none);
    CHECK(w.mj.vel(3, 0) == Approx(0.4).margin(1e-12));  // accel 4 * 0.1
    CHECK(w.mj.vel(3, 0) == Approx(w.port.vel(3)[0]).margin(1e-12));
  }
  SECTION("still stays") {
    Twins w(Sizes{}, at, lm);
    w.mj.step(none);
    CHECK(w.mj.vel(3, 0) == 0.0);
    CHECK(w.mj.vel(3, 1) == 0.0);
  }
  SECTION("random draws from the env's generator, as the port's") {
    Sizes s;
    s.prey_kind = PreyKind::kRandom;
    Twins w(s, {{-2, -2, 0, 0}, {2, 2, 0, 0}, {2, -2, 0, 0}, {0, 0, 0, 0}}, {{0, 3}, {3, 0}});
    w.port.seed(9);
    w.mj.seed(9);
    for (int t = 0; t < 10; ++t) {
      w.port.step(none);
      w.mj.step(none);
      REQUIRE(w.mj.vel(3, 0) == Approx(w.port.vel(3)[0]).margin(1e-12));
      REQUIRE(w.mj.vel(3, 1) == Approx(w.port.vel(3)[1]).margin(1e-12));
    }
  }
  SECTION("a PreyPolicy replaces the parameter's choice and sees the prey's float64 observation") {
    class Recorder final : public seac::sim::PreyPolicy {
     public:
      int act(int k, const double* obs, int n, Rng&) override {
        seen_k = k;
        size = n;
        first = {obs[0], obs[1], obs[2], obs[3]};
        return 4;  // -y
      }
      int seen_k = -1, size = 0;
      std::array<double, 4> first{};
    };
    Twins w(Sizes{}, at, lm);
    auto rec = std::make_shared<Recorder>();
    w.mj.set_prey_policy(rec);
    w.mj.step(none);
    CHECK(rec->seen_k == 0);
    CHECK(rec->size == 14);
    CHECK(rec->first == std::array<double, 4>{0, 0, 0, 0});
    CHECK(w.mj.vel(3, 1) == Approx(-0.4).margin(1e-12));
    w.mj.set_prey_policy(nullptr);  // back to still
    w.mj.step(none);
    CHECK(w.mj.vel(3, 1) == Approx(-0.3).margin(1e-12));
    class Bad final : public seac::sim::PreyPolicy {
     public:
      int act(int, const double*, int, Rng&) override { return 7; }
    };
    w.mj.set_prey_policy(std::make_shared<Bad>());
    CHECK_THROWS_WITH(w.mj.step(none), Contains("prey policy chose action 7"));
  }
}

TEST_CASE("mj-predator-prey-v1: the state JSON is the port's schema and round-trips bit for bit",
          "[physics][predator_prey]") {
  MjPredatorPreyConfig c = mj_config(Sizes{});
  c.prey = PreyKind::kRandom;
  MjPredatorPreyEnv a(c), b(c);
  a.reset(11);
  Rng r(5);
  for (int t = 0; t < 8; ++t) {
    int act[3];
    for (int& x : act) x = static_cast<int>(r.below(5));
    a.step(act);
  }
  const json s = a.state();
  CHECK(s["env"] == "mj-predator-prey");
  CHECK(s["step"] == 8);
  CHECK(s["agents"].size() == 4);
  CHECK(s["agents"][0].contains("p_pos"));
  CHECK(s["agents"][0].contains("p_vel"));
  CHECK(s["landmarks"].size() == 2);
  CHECK(s["params"]["prey"] == "random");
  b.set_state(json::parse(s.dump()));
  CHECK(b.state() == s);
  b.set_rng(a.rng());
  for (int t = 0; t < 40; ++t) {  // through contacts and the time limit
    int act[3];
    for (int& x : act) x = static_cast<int>(r.below(5));
    a.step(act);
    b.step(act);
    REQUIRE(a.state() == b.state());
  }
  // A state of the port's with this env's name and params is accepted.
  MpeSimpleTagEnv port(port_config(Sizes{}));
  port.reset(3);
  json ps = port.state();
  ps["env"] = "mj-predator-prey";
  ps["params"] = a.config().to_json();
  a.set_state(ps);
  CHECK(a.state()["agents"] == port.state()["agents"]);
}

TEST_CASE("mj-predator-prey-v1: bad parameters, states and actions are one-line errors", "[physics][predator_prey]") {
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"num_adversaries", 0}}), Contains("num_adversaries"));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"num_good", 17}}), Contains("num_good"));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"prey_speed", 1}}), Contains("unknown parameter \"prey_speed\""));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"timestep", 0.03}}), Contains("timestep"));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"reward", "shaped"}}), Contains("reward"));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"prey", "smart"}}),
                    Contains("prey must be \"trained\", \"scripted\", \"random\" or \"still\""));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"control", "analog"}}),
                    Contains("control must be \"discrete\" or \"continuous\", got \"analog\""));
  MjPredatorPreyEnv env(mj_config(Sizes{}));
  env.reset(1);
  const json good = env.state();
  const int bad[3] = {0, 5, 0};
  CHECK_THROWS_WITH(env.step(bad), Contains("action of agent 1 is out of range: 5"));
  const float c[6] = {0, 0, 0.5f, 0, 0, 0};
  CHECK_THROWS_WITH(env.step(c), Contains("takes integer actions") && Contains("control=continuous"));
  auto refused = [&](const std::function<void(json&)>& edit, const std::string& what) {
    json s = good;
    edit(s);
    CHECK_THROWS_WITH(env.set_state(s), Contains(what));
    CHECK(env.state() == good);
  };
  refused([](json& s) { s["bogus"] = 1; }, "unknown key \"bogus\"");
  refused([](json& s) { s.erase("landmarks"); }, "missing field \"landmarks\"");
  refused([](json& s) { s["env"] = "mpe-simple-tag"; }, "\"env\" must be \"mj-predator-prey\"");
  refused([](json& s) { s["params"]["num_obstacles"] = 3; }, "num_obstacles");
  refused([](json& s) { s["step"] = -1; }, "\"step\"");
  refused([](json& s) { s["agents"].erase(0); }, "\"agents\" must be a list of 4 agents");
  refused([](json& s) { s["agents"][2]["p_vel"] = {1, "x"}; }, "agents[2].p_vel");
  refused([](json& s) { s["agents"][1]["p_pos"] = {1e300, 0}; }, "agents[1].p_pos");
  refused([](json& s) { s["agents"][1]["spin"] = 0; }, "agents[1].spin");
  refused([](json& s) { s["landmarks"][1] = json::object(); }, "landmarks[1].p_pos");
}

TEST_CASE("mj-predator-prey-v1: a simulated minute of random play without MuJoCo warnings",
          "[physics][predator_prey]") {
  const Control mode = GENERATE(Control::kDiscrete, Control::kContinuous);
  Sizes s;
  s.prey_kind = PreyKind::kScripted;
  s.control = mode;
  MjPredatorPreyEnv env(mj_config(s));
  env.reset(21);
  Rng r(21);
  for (int t = 0; t < 600; ++t) {  // 600 x 0.1 s
    if (env.truncated()) env.reset();
    if (mode == Control::kDiscrete) {
      int act[3];
      for (int& x : act) x = static_cast<int>(r.below(5));
      env.step(act);
    } else {
      float act[6];
      for (float& x : act) x = static_cast<float>(r.uniform() * 2.4 - 1.2);
      env.step(act);
    }
    INFO(warning_text(env.data()));
    REQUIRE(warning_count(env.data()) == 0);
    for (int e = 0; e < 4; ++e) REQUIRE((std::abs(env.pos(e, 0)) < 5.0 && std::abs(env.pos(e, 1)) < 5.0));
    for (int e = 0; e < 4; ++e) REQUIRE(std::hypot(env.vel(e, 0), env.vel(e, 1)) < 5.0);
  }
}

TEST_CASE("mj-predator-prey-v1: the registry id", "[physics][predator_prey][registry]") {
  auto env = seac::sim::make_env("mj-predator-prey-v1", {"prey=random", "num_good=2"});
  CHECK(env->family() == "mj-predator-prey");
  CHECK(env->num_agents() == 3);
  CHECK(env->obs_size() == 20);
  CHECK_THROWS_WITH(seac::sim::make_env("mj-predator-prey-v0"), Contains("mj-predator-prey-v1"));
}
