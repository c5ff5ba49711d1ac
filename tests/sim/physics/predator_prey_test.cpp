#include "sim/physics/predator_prey.h"

#include <cmath>
#include <limits>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "sim/adapter/particle_actions.h"

using seac::sim::Error;
using seac::sim::MjPredatorPreyConfig;
using seac::sim::MjPredatorPreyEnv;
using seac::sim::physics::warning_count;
using seac::sim::physics::warning_text;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {

// A state with the given particle positions (predators then prey) at rest.
json placed(const MjPredatorPreyEnv& env, const std::vector<std::pair<double, double>>& at,
            const std::vector<std::pair<double, double>>& obstacles) {
  json s = env.state();
  auto qpos = s["qpos"].get<std::vector<double>>();
  for (std::size_t e = 0; e < at.size(); ++e) {
    qpos[2 * e] = at[e].first;
    qpos[2 * e + 1] = at[e].second;
  }
  s["qpos"] = qpos;
  s["qvel"] = std::vector<double>(qpos.size(), 0.0);
  s["qacc_warmstart"] = std::vector<double>(qpos.size(), 0.0);
  json o = json::array();
  for (const auto& p : obstacles) o.push_back({p.first, p.second});
  s["obstacles"] = o;
  return s;
}

}  // namespace

TEST_CASE("predator-prey: spaces and observation layout", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  REQUIRE(env.num_agents() == 3);
  REQUIRE(env.obs_size() == 16);
  REQUIRE(env.action_space().nvec == std::vector<int>{5});
  REQUIRE(env.model() != nullptr);
  REQUIRE(env.radius(0) == Approx(0.075));
  REQUIRE(env.radius(3) == Approx(0.05));
  REQUIRE(env.radius(4) == Approx(0.2));
  env.reset(7);
  const float* o = env.obs(1);
  CHECK(o[2] == Approx(env.pos(1, 0)));
  CHECK(o[3] == Approx(env.pos(1, 1)));
  CHECK(o[4] == Approx(env.obstacle_pos(0, 0) - env.pos(1, 0)));
  // other agents of predator 1: predator 0, predator 2, prey
  CHECK(o[8] == Approx(env.pos(0, 0) - env.pos(1, 0)));
  CHECK(o[10] == Approx(env.pos(2, 0) - env.pos(1, 0)));
  CHECK(o[12] == Approx(env.pos(3, 0) - env.pos(1, 0)));
}

TEST_CASE("predator-prey: discrete actions accelerate along the MPE axes", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  env.reset(1);
  // Keep predator 0 far from everything.
  env.set_state(placed(env, {{-0.6, -0.6}, {0.6, 0.6}, {0.6, -0.6}, {0.0, 0.6}}, {{-0.6, 0.6}, {0.3, 0.0}}));
  const double x0 = env.pos(0, 0), y0 = env.pos(0, 1);
  int a[3] = {2, 0, 0};  // +x
  env.step(a);
  CHECK(env.vel(0, 0) > 0.2);
  CHECK(std::abs(env.vel(0, 1)) < 1e-9);
  CHECK(env.pos(0, 0) > x0);
  int b[3] = {3, 0, 0};  // -y
  env.step(b);
  CHECK(env.vel(0, 1) < -0.2);
  CHECK(env.pos(0, 1) < y0);
}

TEST_CASE("predator-prey: the speed governor caps a predator near 1.0 m/s", "[physics][predator_prey]") {
  MjPredatorPreyConfig c;
  c.max_cycles = 40;
  MjPredatorPreyEnv env(c);
  env.reset(2);
  env.set_state(placed(env, {{-0.9, -0.9}, {0.9, 0.9}, {0.9, -0.9}, {-0.9, 0.9}}, {{0.0, 0.9}, {0.9, 0.0}}));
  int a[3] = {2, 0, 0};
  double top = 0.0;
  for (int i = 0; i < 15; ++i) {
    env.step(a);
    top = std::max(top, std::hypot(env.vel(0, 0), env.vel(0, 1)));
  }
  CHECK(top > 0.9);
  CHECK(top < 1.05);
}

TEST_CASE("predator-prey: +1 to every predator when two touch the prey", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  env.reset(3);
  // Two predators sandwich the prey, the third is far away.
  env.set_state(placed(env, {{-0.13, 0.0}, {0.13, 0.0}, {-0.8, -0.8}, {0.0, 0.0}}, {{0.8, 0.8}, {-0.8, 0.8}}));
  int a[3] = {2, 1, 0};  // push towards each other
  env.step(a);
  CHECK(env.caught());
  for (int i = 0; i < 3; ++i) CHECK(env.rewards()[i] == 1.0f);
  SECTION("one predator alone earns nothing") {
    env.set_state(placed(env, {{-0.13, 0.0}, {0.7, 0.0}, {-0.8, -0.8}, {0.0, 0.0}}, {{0.8, 0.8}, {-0.8, 0.8}}));
    env.step(a);
    CHECK_FALSE(env.caught());
    for (int i = 0; i < 3; ++i) CHECK(env.rewards()[i] == 0.0f);
  }
}

TEST_CASE("predator-prey: leaving the arena is penalised", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  env.reset(4);
  env.set_state(placed(env, {{1.3, 0.0}, {0.0, -0.5}, {-0.5, 0.0}, {0.0, 0.5}}, {{-0.6, -0.6}, {0.6, 0.6}}));
  int a[3] = {0, 0, 0};
  env.step(a);
  const double x = env.pos(0, 0);
  REQUIRE(x > 1.0);
  CHECK(env.rewards()[0] == Approx(-std::min(std::exp(2 * x - 2), 10.0)).epsilon(1e-5));
  CHECK(env.rewards()[1] == 0.0f);
}

TEST_CASE("predator-prey: the prey flees", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  env.reset(5);
  env.set_state(placed(env, {{-0.4, 0.0}, {-0.5, 0.1}, {-0.5, -0.1}, {0.0, 0.0}}, {{0.0, 0.8}, {0.0, -0.8}}));
  int a[3] = {0, 0, 0};
  env.step(a);
  CHECK(env.vel(3, 0) > 0.05);
}

TEST_CASE("predator-prey: episodes end after max_cycles as a time limit", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  env.reset(6);
  int a[3] = {1, 2, 3};
  for (int t = 0; t < 24; ++t) {
    env.step(a);
    REQUIRE_FALSE(env.truncated());
  }
  env.step(a);
  CHECK(env.truncated());
  CHECK_FALSE(env.done());  // no terminal state: the learners bootstrap the end
  CHECK_THROWS_AS(env.step(a), Error);
}

TEST_CASE("predator-prey: same seed, same trajectory; save/load round trip", "[physics][predator_prey]") {
  MjPredatorPreyEnv a(MjPredatorPreyConfig{}), b(MjPredatorPreyConfig{});
  a.reset(11);
  b.reset(11);
  seac::sim::Rng r(5);
  json mid;
  for (int t = 0; t < 25; ++t) {
    int act[3];
    for (int& x : act) x = static_cast<int>(r.below(5));
    if (t == 10) mid = a.state();
    a.step(act);
    b.step(act);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < a.obs_size(); ++k) REQUIRE(a.obs(i)[k] == b.obs(i)[k]);
  }
  MjPredatorPreyEnv c(MjPredatorPreyConfig{});
  c.reset(99);
  CHECK((c.state()["qpos"] != a.state()["qpos"]));
  // Replaying from the saved state gives the same numbers bit for bit.
  MjPredatorPreyEnv d(MjPredatorPreyConfig{});
  d.set_state(mid);
  a.reset(11);
  seac::sim::Rng r2(5);
  for (int t = 0; t < 25; ++t) {
    int act[3];
    for (int& x : act) x = static_cast<int>(r2.below(5));
    a.step(act);
    if (t >= 10) {
      d.step(act);
      REQUIRE((d.state() == a.state()));
    }
  }
}

TEST_CASE("predator-prey: bad input is a clear error", "[physics][predator_prey]") {
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"n_predators", 1}}), Contains("n_predators"));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"speed", 1}}), Contains("unknown parameter \"speed\""));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"timestep", 0.03}}), Contains("timestep"));
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  int bad[3] = {0, 5, 0};
  CHECK_THROWS_WITH(env.step(bad), Contains("agent 1"));
  float c[6] = {0, 0, 0.5f, 0, 0, 0};
  CHECK_THROWS_WITH(env.step(c), Contains("takes integer actions") && Contains("control=continuous"));
  CHECK_THROWS_WITH(MjPredatorPreyConfig::from_json(json{{"control", "analog"}}),
                    Contains("control must be \"discrete\" or \"continuous\", got \"analog\""));
  json s = env.state();
  s["qpos"] = json::array({1, 2});
  CHECK_THROWS_WITH(env.set_state(s), Contains("qpos"));
  json t = env.state();
  t["bogus"] = 1;
  CHECK_THROWS_WITH(env.set_state(t), Contains("bogus"));
}

MjPredatorPreyConfig continuous_config() {
  MjPredatorPreyConfig c;
  c.control = seac::sim::physics::Control::kContinuous;
  return c;
}

TEST_CASE("predator-prey: continuous controls", "[physics][predator_prey]") {
  MjPredatorPreyEnv env(continuous_config());
  REQUIRE(env.action_space().discrete() == false);
  REQUIRE(env.action_space().low == std::vector<float>{-1.0f, -1.0f});
  REQUIRE(env.action_space().high == std::vector<float>{1.0f, 1.0f});
  REQUIRE(env.state()["params"]["control"] == "continuous");
  env.reset(8);
  const json start = placed(env, {{-0.6, -0.6}, {0.6, 0.6}, {0.6, -0.6}, {0.0, 0.6}}, {{-0.6, 0.6}, {0.3, 0.0}});
  env.set_state(start);
  float c[6] = {0.5f, -0.5f, 0, 0, 0, 0};
  env.step(c);
  CHECK(env.vel(0, 0) > 0.05);
  CHECK(env.vel(0, 1) < -0.05);
  CHECK(env.vel(0, 0) == Approx(-env.vel(0, 1)));
  // MPE's discrete force, as a Box action, gives the discrete world's trajectory
  MjPredatorPreyEnv discrete(MjPredatorPreyConfig{});
  json ds = start;
  ds["params"]["control"] = "discrete";
  discrete.set_state(ds);
  env.set_state(start);
  int right[3] = {1, 0, 0};  // MPE action 1 of sim/adapter/particle_actions.h
  float right_c[6] = {0, 0, 0, 0, 0, 0};
  seac::sim::adapter::particle_controls(1, right_c);
  discrete.step(right);
  env.step(right_c);
  CHECK(env.pos(0, 0) == discrete.pos(0, 0));
  CHECK(env.pos(0, 1) == discrete.pos(0, 1));
  // outside the Box is clipped: 5 acts as 1
  env.set_state(start);
  float big[6] = {5.0f, 0, 0, 0, 0, 0};
  env.step(big);
  MjPredatorPreyEnv one(continuous_config());
  one.set_state(start);
  float unit[6] = {1.0f, 0, 0, 0, 0, 0};
  one.step(unit);
  CHECK(env.pos(0, 0) == one.pos(0, 0));
  // NaN or infinity names agent and component; nothing is stepped
  env.set_state(start);
  float nan[6] = {0, 0, 0, std::numeric_limits<float>::quiet_NaN(), 0, 0};
  CHECK_THROWS_WITH(env.step(nan), Contains("control 1 of agent 1 is NaN"));
  float inf[6] = {0, 0, 0, 0, -std::numeric_limits<float>::infinity(), 0};
  CHECK_THROWS_WITH(env.step(inf), Contains("control 0 of agent 2 is -infinity"));
  CHECK(env.steps() == 0);
  int ints[3] = {0, 0, 0};
  CHECK_THROWS_WITH(env.step(ints), Contains("takes float actions"));
}

TEST_CASE("predator-prey: a simulated minute of random actions without MuJoCo warnings",
          "[physics][predator_prey]") {
  MjPredatorPreyEnv env(MjPredatorPreyConfig{});
  env.reset(21);
  seac::sim::Rng r(21);
  for (int t = 0; t < 600; ++t) {  // 600 x 0.1 s
    if (env.truncated()) {
      REQUIRE(warning_count(env.data()) == 0);
      env.reset();
    }
    int act[3];
    for (int& x : act) x = static_cast<int>(r.below(5));
    env.step(act);
    INFO(warning_text(env.data()));
    REQUIRE(warning_count(env.data()) == 0);
    for (int e = 0; e < 4; ++e) REQUIRE(std::abs(env.pos(e, 0)) < 5.0);
  }
}
