// mpe-simple-tag-v0 (sim/mpe/simple_tag.*): upstream's own answers
// (tests/data/conform-mpe, made by make_cases.py from openai/
// multiagent-particle-envs) within 1e-12, the sparse reward and the
// map-leaving penalty on hand-checked states, set_state errors, reset
// distributions, the prey modes and the time limit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/conform.h"
#include "sim/mpe/simple_tag.h"
#include "sim/registry.h"

namespace {

using nlohmann::json;
using seac::sim::MpeSimpleTagEnv;
using seac::sim::MpeTagConfig;

constexpr double kTol = 1e-12;

std::vector<json> read_jsonl(const std::string& name) {
  std::ifstream in(std::string(SEAC_TEST_DATA) + "/conform-mpe/" + name);
  REQUIRE(in.good());
  std::vector<json> out;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(json::parse(line));
  return out;
}

// Largest |ours - ref| over two JSON values of the same shape; a shape or
// non-number mismatch is reported in `why` and counts as infinite.
double max_diff(const json& ours, const json& ref, const std::string& path, std::string& why) {
  if (ref.is_number()) {
    if (!ours.is_number()) {
      why = path + ": not a number: " + ours.dump();
      return INFINITY;
    }
    const double d = std::fabs(ours.get<double>() - ref.get<double>());
    return std::isnan(d) ? INFINITY : d;
  }
  if (ref.is_array()) {
    if (!ours.is_array() || ours.size() != ref.size()) {
      why = path + ": shape " + ours.dump() + " vs " + ref.dump();
      return INFINITY;
    }
    double m = 0;
    for (std::size_t i = 0; i < ref.size(); ++i)
      m = std::max(m, max_diff(ours[i], ref[i], path + "[" + std::to_string(i) + "]", why));
    return m;
  }
  if (ref.is_object()) {
    if (!ours.is_object() || ours.size() != ref.size()) {
      why = path + ": keys of " + ours.dump() + " vs " + ref.dump();
      return INFINITY;
    }
    double m = 0;
    for (auto it = ref.begin(); it != ref.end(); ++it) {
      if (!ours.contains(it.key())) {
        why = path + "." + it.key() + " missing";
        return INFINITY;
      }
      m = std::max(m, max_diff(ours[it.key()], it.value(), path + "." + it.key(), why));
    }
    return m;
  }
  if (ours != ref) {
    why = path + ": " + ours.dump() + " vs " + ref.dump();
    return INFINITY;
  }
  return 0;
}

std::unique_ptr<MpeSimpleTagEnv> make(const std::vector<std::string>& overrides = {}) {
  auto env = seac::sim::make_env("mpe-simple-tag-v0", overrides);
  auto* p = dynamic_cast<MpeSimpleTagEnv*>(env.get());
  REQUIRE(p != nullptr);
  env.release();
  return std::unique_ptr<MpeSimpleTagEnv>(p);
}

// A state of the default world: agents (x, y, vx, vy), landmarks (x, y).
json state_of(const MpeSimpleTagEnv& env, const std::vector<std::vector<double>>& agents,
              const std::vector<std::vector<double>>& landmarks, int step = 0) {
  json s = env.state();
  s["step"] = step;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    s["agents"][i]["p_pos"] = {agents[i][0], agents[i][1]};
    s["agents"][i]["p_vel"] = {agents[i][2], agents[i][3]};
  }
  for (std::size_t l = 0; l < landmarks.size(); ++l) s["landmarks"][l]["p_pos"] = {landmarks[l][0], landmarks[l][1]};
  return s;
}

// Landmarks far from everything in the hand-made states below.
const std::vector<std::vector<double>> kFarLandmarks = {{-0.7, -0.7}, {-0.7, 0.7}};

}  // namespace

TEST_CASE("mpe: every upstream case agrees within 1e-12 through seac conform", "[mpe][conform]") {
  const auto cases = read_jsonl("cases.jsonl");
  REQUIRE(cases.size() >= 50);
  double worst = 0;
  int contacts = 0, bounds = 0;
  for (const json& c : cases) {
    INFO("case " << c["id"].get<std::string>());
    const json in{{"state", c["state"]}, {"actions", c["actions"]}};
    const json ours = seac::sim::conform_case(in.dump());
    REQUIRE_FALSE(ours.contains("error"));
    CHECK(ours["done"] == c["done"]);
    CHECK(ours["next_state"]["step"] == c["next_state"]["step"]);
    for (const char* key : {"obs", "rewards", "next_state", "next_obs"}) {
      std::string why;
      const double d = max_diff(ours[key], c[key], key, why);
      INFO(key << " " << why);
      CHECK(d <= kTol);
      worst = std::max(worst, d);
    }
    for (const auto& r : c["rewards"]) {
      const double v = r.get<double>();
      if (v >= 10) ++contacts;
      if (v != std::floor(v)) ++bounds;
    }
  }
  // The cases exercise catches and the prey's bound penalty.
  CHECK(contacts >= 10);
  CHECK(bounds >= 5);
  std::printf("mpe: %zu upstream cases, largest difference %.3g\n", cases.size(), worst);
}

TEST_CASE("mpe: whole upstream episodes agree within 1e-12 without resynchronising", "[mpe]") {
  const auto episodes = read_jsonl("episodes.jsonl");
  REQUIRE(episodes.size() >= 5);
  double worst = 0;
  std::size_t steps = 0;
  for (const json& e : episodes) {
    INFO("episode " << e["id"].get<std::string>());
    auto base = seac::sim::make_env_from_state(e["state"]);
    auto* env = dynamic_cast<MpeSimpleTagEnv*>(base.get());
    REQUIRE(env != nullptr);
    for (const json& s : e["steps"]) {
      const std::vector<int> actions = s["actions"].get<std::vector<int>>();
      REQUIRE(static_cast<int>(actions.size()) == env->num_world_agents());
      env->step_all(actions.data());
      std::string why;
      const double ds = max_diff(env->state(), s["state"], "state", why);
      json rewards = json::array();
      for (int i = 0; i < env->num_world_agents(); ++i) rewards.push_back(env->world_rewards()[i]);
      const double dr = max_diff(rewards, s["rewards"], "rewards", why);
      INFO("step " << steps << " " << why);
      REQUIRE(ds <= kTol);
      REQUIRE(dr <= kTol);
      worst = std::max({worst, ds, dr});
      ++steps;
    }
  }
  std::printf("mpe: %zu upstream episode steps, largest difference %.3g\n", steps, worst);
}

TEST_CASE("mpe: sizes, spaces and the float buffers", "[mpe]") {
  auto env = make();
  CHECK(env->family() == "mpe-simple-tag");
  CHECK(env->num_agents() == 3);
  CHECK(env->num_world_agents() == 4);
  CHECK(env->obs_size() == 16);
  CHECK(env->world_obs_size(0) == 16);
  CHECK(env->world_obs_size(3) == 14);
  CHECK(env->action_space().nvec == std::vector<int>{5});
  CHECK(env->config().reward == seac::sim::MpeReward::kSparse);
  env->reset(7);
  const int actions[] = {1, 3, 4};
  for (int t = 0; t < 5; ++t) env->step(actions);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 16; ++k) CHECK(env->obs(i)[k] == static_cast<float>(env->world_obs(i)[k]));
    CHECK(env->rewards()[i] == static_cast<float>(env->world_rewards()[i]));
  }
  // The prey's observation: no velocity of another prey (there is none).
  const double* o = env->world_obs(3);
  CHECK(o[0] == env->vel(3)[0]);
  CHECK(o[2] == env->pos(3)[0]);
  CHECK(o[12] == env->pos(2)[0] - env->pos(3)[0]);
  // A predator's last two values are the prey's velocity.
  CHECK(env->world_obs(0)[14] == env->vel(3)[0]);
  CHECK(env->world_obs(0)[15] == env->vel(3)[1]);
}

TEST_CASE("mpe: sparse reward, +1 to every predator when two touch the prey", "[mpe][sparse]") {
  auto env = make({"prey=still"});
  // Prey at rest at the origin; predators 0 and 1 at 0.1 on either side
  // pushing towards it (accel 3), predator 2 far away.
  //   contact: penetration ~ 0.125 - 0.1 = 0.025 -> push 100 * 0.025 = 2.5 outwards
  //   predator 0: F = 3 - 2.5 = 0.5, v = 0.05, x = -0.1 + 0.005 = -0.095
  //   the prey's two pushes cancel: it stays at the origin.
  // Distances 0.095 < 0.125 = 0.075 + 0.05: two predators touch it.
  env->set_state(state_of(*env, {{-0.1, 0, 0, 0}, {0.1, 0, 0, 0}, {0.5, 0.5, 0, 0}, {0, 0, 0, 0}}, kFarLandmarks));
  const int push[] = {1, 2, 0};
  env->step(push);
  CHECK_THAT(env->pos(0)[0], Catch::Matchers::WithinAbs(-0.095, 1e-6));
  CHECK_THAT(env->vel(0)[0], Catch::Matchers::WithinAbs(0.05, 1e-6));
  CHECK_THAT(env->pos(3)[0], Catch::Matchers::WithinAbs(0.0, 1e-200));  // far pairs push ~1e-250
  for (int i = 0; i < 3; ++i) CHECK(env->rewards()[i] == 1.0f);
  CHECK(env->world_rewards()[3] == -20.0);  // the prey keeps upstream's dense reward

  SECTION("one predator touching is not a catch") {
    env->set_state(state_of(*env, {{-0.1, 0, 0, 0}, {0.3, 0, 0, 0}, {0.5, 0.5, 0, 0}, {0, 0, 0, 0}}, kFarLandmarks));
    env->step(push);
    for (int i = 0; i < 3; ++i) CHECK(env->rewards()[i] == 0.0f);
    CHECK(env->world_rewards()[3] == -10.0);
  }
  SECTION("dense: +10 per touching pair to every predator") {
    auto dense = make({"prey=still", "reward=dense"});
    dense->set_state(state_of(*dense, {{-0.1, 0, 0, 0}, {0.1, 0, 0, 0}, {0.5, 0.5, 0, 0}, {0, 0, 0, 0}}, kFarLandmarks));
    dense->step(push);
    for (int i = 0; i < 3; ++i) CHECK(dense->rewards()[i] == 20.0f);
  }
}

TEST_CASE("mpe: sparse reward, a predator leaving the map pays simple_tag's bound", "[mpe][sparse]") {
  auto env = make({"prey=still"});
  // Everything at rest and far apart, no-op actions: nothing moves.
  // bound(|x|): 0 below 0.9, 10 (x - 0.9) below 1, min(exp(2x - 2), 10) beyond.
  env->set_state(state_of(*env, {{0.95, 0.2, 0, 0}, {-1.5, 0.2, 0, 0}, {0.3, -3.0, 0, 0}, {0, 0, 0, 0}},
                          kFarLandmarks));
  const int none[] = {0, 0, 0};
  env->step(none);
  CHECK(env->pos(0)[0] == 0.95);
  CHECK_THAT(env->world_rewards()[0], Catch::Matchers::WithinAbs(-0.5, 1e-12));
  CHECK_THAT(env->world_rewards()[1], Catch::Matchers::WithinAbs(-std::exp(1.0), 1e-12));
  CHECK(env->world_rewards()[2] == -10.0);  // exp(4) capped at 10
  CHECK(env->world_rewards()[3] == 0.0);    // the prey at the centre
  CHECK(MpeSimpleTagEnv::bound(0.9) == 0.0);
  CHECK(MpeSimpleTagEnv::bound(0.89) == 0.0);
  CHECK(MpeSimpleTagEnv::bound(1.0) == 1.0);
  SECTION("a catch near the border: +1 minus the border penalty") {
    env->set_state(state_of(*env, {{0.85, 0.3, 0, 0}, {1.05, 0.3, 0, 0}, {0, 0, 0, 0}, {0.95, 0.3, 0, 0}},
                            kFarLandmarks));
    const int push[] = {1, 2, 0};
    env->step(push);
    CHECK_THAT(env->world_rewards()[0], Catch::Matchers::WithinAbs(1.0, 1e-12));
    const double x1 = env->pos(1)[0];
    CHECK(x1 > 1.0);
    CHECK_THAT(env->world_rewards()[1], Catch::Matchers::WithinAbs(1.0 - std::exp(2 * x1 - 2), 1e-12));
    CHECK(env->world_rewards()[2] == 1.0);
  }
}

TEST_CASE("mpe: reset draws upstream's distributions", "[mpe]") {
  auto env = make();
  double lo_a = 1, hi_a = -1, lo_l = 1, hi_l = -1, sum = 0;
  int n = 0;
  for (int r = 0; r < 2000; ++r) {
    env->reset(static_cast<std::uint64_t>(r));
    CHECK(env->steps() == 0);
    for (int e = 0; e < 6; ++e)
      for (int k = 0; k < 2; ++k) {
        const double v = env->pos(e)[k];
        if (e < 4) {
          lo_a = std::min(lo_a, v);
          hi_a = std::max(hi_a, v);
          sum += v;
          ++n;
          CHECK(env->vel(e)[k] == 0.0);
        } else {
          lo_l = std::min(lo_l, v);
          hi_l = std::max(hi_l, v);
        }
      }
  }
  CHECK(lo_a >= -1.0);
  CHECK(hi_a < 1.0);
  CHECK(lo_a < -0.99);
  CHECK(hi_a > 0.99);
  CHECK(lo_l >= -0.9);
  CHECK(hi_l < 0.9);
  CHECK(lo_l < -0.89);
  CHECK(hi_l > 0.89);
  CHECK(std::fabs(sum / n) < 0.03);
  // Same seed, same episode; the generator continues otherwise.
  env->reset(5);
  const json a = env->state();
  env->reset();
  CHECK(env->state() != a);
  env->reset(5);
  CHECK(env->state() == a);
}

TEST_CASE("mpe: prey behaviours and the hook for a prey policy", "[mpe]") {
  const auto start = [](MpeSimpleTagEnv& env) {
    env.set_state(state_of(env, {{0.5, 0.5, 0, 0}, {-0.5, 0.5, 0, 0}, {0.5, -0.5, 0, 0}, {0, 0, 0, 0}},
                           kFarLandmarks));
  };
  const int none[] = {0, 0, 0};
  SECTION("still: the prey never moves by itself") {
    auto env = make({"prey=still"});
    start(*env);
    for (int t = 0; t < 10; ++t) env->step(none);
    CHECK_THAT(env->pos(3)[0], Catch::Matchers::WithinAbs(0.0, 1e-200));  // far pairs push ~1e-250
    CHECK_THAT(env->pos(3)[1], Catch::Matchers::WithinAbs(0.0, 1e-200));
  }
  SECTION("random: uniform actions from the env's generator") {
    auto env = make({"prey=random"});
    env->seed(3);
    start(*env);
    int counts[5] = {0, 0, 0, 0, 0};
    for (int t = 0; t < 2000; ++t) {
      const double vx = env->vel(3)[0] * 0.75, vy = env->vel(3)[1] * 0.75;
      env->step(none);
      // Far from everything (velocities are small and the prey is re-placed):
      // the velocity change is the action's accel * dt = 0.4 along one axis.
      const double dx = env->vel(3)[0] - vx, dy = env->vel(3)[1] - vy;
      const int a = dx > 0.2 ? 1 : dx < -0.2 ? 2 : dy > 0.2 ? 3 : dy < -0.2 ? 4 : 0;
      ++counts[a];
      start(*env);
    }
    for (int a = 0; a < 5; ++a) CHECK(counts[a] > 330);
  }
  SECTION("a prey policy replaces the built-in behaviour and sees the prey's observation") {
    struct AlwaysPlusY : seac::sim::PreyPolicy {
      int calls = 0;
      double seen = 0;
      int act(int k, const double* obs, int obs_size, seac::sim::Rng&) override {
        ++calls;
        seen = obs[obs_size - 1];  // the last relative y (predator 2 seen from the prey)
        return k == 0 ? 3 : 0;
      }
    };
    auto env = make({"prey=still"});
    auto policy = std::make_shared<AlwaysPlusY>();
    env->set_prey_policy(policy);
    start(*env);
    env->step(none);
    CHECK(policy->calls == 1);
    CHECK(policy->seen == -0.5);
    CHECK_THAT(env->vel(3)[1], Catch::Matchers::WithinAbs(0.4, 1e-15));
    env->set_prey_policy(nullptr);
    const double y = env->pos(3)[1];
    env->step(none);
    CHECK(policy->calls == 1);
    CHECK(env->pos(3)[1] > y);  // coasting, no new push
  }
}

TEST_CASE("mpe: learners=all makes every agent a learner, the prey's row padded with zeros", "[mpe]") {
  auto all = make({"learners=all", "reward=dense"});
  auto ref = make({"prey=still", "reward=dense"});
  CHECK(all->num_agents() == 4);
  CHECK(all->obs_size() == 16);
  CHECK(all->config().to_json()["learners"] == "all");
  const std::vector<std::vector<double>> agents = {
      {-0.1, 0, 0, 0}, {0.1, 0.02, 0.3, 0}, {0.5, 0.5, 0, 0}, {0.02, 0.01, 0, 0.2}};
  all->set_state(state_of(*all, agents, kFarLandmarks));
  ref->set_state(state_of(*ref, agents, kFarLandmarks));
  // The prey's action comes from the learners' actions: +y (3).
  const int acts[] = {1, 2, 0, 3};
  all->step(acts);
  ref->step_all(acts);
  json sa = all->state(), sr = ref->state();
  sa.erase("params");
  sr.erase("params");
  CHECK(sa == sr);
  for (int i = 0; i < 4; ++i) CHECK(all->rewards()[i] == static_cast<float>(ref->world_rewards()[i]));
  CHECK(all->rewards()[3] < 0);  // touched by two predators: the prey's own dense reward
  for (int i = 0; i < 4; ++i) {
    const double* w = ref->world_obs(i);
    const int n = ref->world_obs_size(i);
    for (int k = 0; k < n; ++k) CHECK(all->obs(i)[k] == static_cast<float>(w[k]));
    for (int k = n; k < 16; ++k) CHECK(all->obs(i)[k] == 0.0f);
  }
  // An out-of-range prey action is refused like a predator's.
  const int bad[] = {0, 0, 0, 5};
  CHECK_THROWS_WITH(all->step(bad), Catch::Contains("agent 3") && Catch::Contains("5"));
}

TEST_CASE("mpe: episodes end by the time limit, not by the world", "[mpe]") {
  auto env = make();
  env->reset(1);
  const int actions[] = {0, 1, 2};
  for (int t = 1; t <= 25; ++t) {
    env->step(actions);
    CHECK_FALSE(env->done());
    CHECK(env->truncated() == (t == 25));
    CHECK(env->episode_over() == (t == 25));
  }
  // seac conform reports the state format's done on the 25th step.
  json s = env->state();
  s["step"] = 24;
  const json answer = seac::sim::conform_case(json{{"state", s}, {"actions", {0, 0, 0, 0}}}.dump());
  REQUIRE_FALSE(answer.contains("error"));
  CHECK(answer["done"] == true);
  CHECK(answer["obs"].size() == 4);
  CHECK(answer["obs"][3].size() == 14);
  CHECK(answer["next_state"]["step"] == 25);
}

TEST_CASE("mpe: bad parameters, states and actions get one-line errors, state unchanged", "[mpe]") {
  CHECK_THROWS_WITH(make({"reward=shaped"}), Catch::Contains("\"reward\"") && Catch::Contains("shaped"));
  CHECK_THROWS_WITH(make({"prey=clever"}),
                    Catch::Contains("\"prey\"") && Catch::Contains("clever") && Catch::Contains("scripted"));
  CHECK_THROWS_WITH(make({"learners=prey"}), Catch::Contains("\"learners\"") && Catch::Contains("prey"));
  CHECK_THROWS_WITH(make({"num_adversaries=0"}), Catch::Contains("num_adversaries"));
  CHECK_THROWS_WITH(make({"num_obstacles=-1"}), Catch::Contains("num_obstacles"));
  CHECK_THROWS_WITH(make({"max_cycles=2.5"}), Catch::Contains("max_cycles"));

  auto env = make();
  env->reset(2);
  const json good = env->state();
  using Mut = void (*)(json&);
  const std::vector<std::pair<Mut, const char*>> bad = {
      {[](json& s) { s["extra"] = 1; }, "extra"},
      {[](json& s) { s.erase("landmarks"); }, "landmarks"},
      {[](json& s) { s["env"] = "lbf"; }, "\"env\""},
      {[](json& s) { s["params"]["reward"] = "dense"; }, "reward"},
      {[](json& s) { s["params"]["num_good"] = 2; }, "num_good"},
      {[](json& s) { s["step"] = -1; }, "\"step\""},
      {[](json& s) { s["step"] = 1.5; }, "\"step\""},
      {[](json& s) { s["agents"].erase(3); }, "\"agents\""},
      {[](json& s) { s["agents"][1]["p_pos"] = {0.1}; }, "agents[1].p_pos"},
      {[](json& s) { s["agents"][2]["p_vel"] = {0.1, "x"}; }, "agents[2].p_vel"},
      {[](json& s) { s["agents"][0]["p_pos"] = {1e300, 0}; }, "agents[0].p_pos"},
      {[](json& s) { s["agents"][0]["c"] = {0, 0}; }, "agents[0].c"},
      {[](json& s) { s["agents"][3].erase("p_vel"); }, "agents[3].p_vel"},
      {[](json& s) { s["landmarks"][1]["p_vel"] = {0, 0}; }, "landmarks[1].p_vel"},
      {[](json& s) { s["landmarks"][0]["p_pos"] = nullptr; }, "landmarks[0].p_pos"},
      {[](json& s) { s["agents"][2]["p_pos"] = s["landmarks"][0]["p_pos"]; }, "landmarks[0].p_pos"},
  };
  for (const auto& [mutate, field] : bad) {
    json s = good;
    mutate(s);
    INFO(s.dump());
    try {
      env->set_state(s);
      FAIL("accepted");
    } catch (const seac::sim::Error& e) {
      const std::string msg = e.what();
      CHECK(msg.find(field) != std::string::npos);
      CHECK(msg.find('\n') == std::string::npos);
    }
    CHECK(env->state() == good);
  }
  const int out_of_range[] = {0, 5, 0};
  CHECK_THROWS_WITH(env->step(out_of_range), Catch::Contains("agent 1") && Catch::Contains("5"));
  CHECK(env->state() == good);
  // conform: every world agent's action is needed, the prey's included.
  const json answer = seac::sim::conform_case(json{{"state", good}, {"actions", {0, 0, 0}}}.dump());
  REQUIRE(answer.contains("error"));
  CHECK_THAT(answer["error"].get<std::string>(), Catch::Contains("4 agents"));
}
