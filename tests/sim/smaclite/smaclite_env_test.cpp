// SmacliteEnv around the world: sizes, the sparse reward and the time limit,
// masks, state JSON round trips, seac conform, determinism and bad input.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/conform.h"
#include "sim/registry.h"
#include "sim/smaclite/data.h"
#include "sim/smaclite/smaclite_env.h"

using nlohmann::json;
using seac::sim::Error;
using seac::sim::SmacliteConfig;
using seac::sim::SmacliteEnv;
using seac::sim::SmacReward;

namespace {

std::unique_ptr<SmacliteEnv> make(const std::string& map, SmacReward reward = SmacReward::kSparse, int limit = -1) {
  SmacliteConfig c;
  c.map = map;
  c.reward = reward;
  c.time_limit = limit;
  return std::make_unique<SmacliteEnv>(c);
}

// A uniformly random available action per agent.
std::vector<int> random_actions(const SmacliteEnv& env, std::mt19937& g) {
  std::vector<int> a(static_cast<std::size_t>(env.num_agents()));
  for (int i = 0; i < env.num_agents(); ++i) {
    std::vector<int> avail;
    for (int k = 0; k < env.action_space().n(); ++k)
      if (env.action_mask(i)[k]) avail.push_back(k);
    a[static_cast<std::size_t>(i)] = avail[g() % avail.size()];
  }
  return a;
}

// Every living agent attacks the lowest-numbered enemy it may, else moves east.
std::vector<int> focus_fire(const SmacliteEnv& env) {
  std::vector<int> a(static_cast<std::size_t>(env.num_agents()), 0);
  for (int i = 0; i < env.num_agents(); ++i) {
    const std::uint8_t* m = env.action_mask(i);
    if (!m[1]) continue;  // dead: no-op
    a[static_cast<std::size_t>(i)] = m[4] ? 4 : 1;
    for (int k = 6; k < env.action_space().n(); ++k)
      if (m[k]) {
        a[static_cast<std::size_t>(i)] = k;
        break;
      }
  }
  return a;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() / ("seac-smaclite-" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

}  // namespace

TEST_CASE("smaclite: 3m has SMAC's sizes and limit", "[smaclite]") {
  auto env = seac::sim::make_env("smaclite-3m-v0");
  CHECK(env->family() == "smaclite");
  CHECK(env->num_agents() == 3);
  CHECK(env->obs_size() == 30);  // SMAC's 3m: obs 30, state 48, 9 actions
  CHECK(env->action_space().n() == 9);
  auto* s = dynamic_cast<SmacliteEnv*>(env.get());
  REQUIRE(s != nullptr);
  CHECK(s->world().state_size() == 48);
  CHECK(s->time_limit() == 60);
  REQUIRE(env->action_mask() != nullptr);
  // At reset every agent may stop and move, and no enemy is within 6.
  for (int i = 0; i < 3; ++i) {
    CHECK(env->action_mask(i)[0] == 0);
    CHECK(env->action_mask(i)[1] == 1);
    for (int k = 6; k < 9; ++k) CHECK(env->action_mask(i)[k] == 0);
  }
  CHECK(seac::sim::make_env("smaclite-MMM-v0")->num_agents() == 10);
  CHECK(seac::sim::make_env("smaclite-27m_vs_30m-v0")->num_agents() == 27);
}

TEST_CASE("smaclite: the sparse reward is +1 for a win, -1 for a loss, 0 otherwise", "[smaclite]") {
  SECTION("focused fire wins 3m") {
    auto env = make("3m");
    env->reset(4);
    int steps = 0;
    while (!env->done() && !env->truncated()) {
      const auto a = focus_fire(*env);
      env->step(a.data());
      ++steps;
      for (int i = 0; i < 3; ++i) CHECK(env->rewards()[i] == env->rewards()[0]);
      if (!env->done()) CHECK(env->rewards()[0] == 0.0f);
    }
    CHECK(env->done());
    CHECK(env->battle_won());
    CHECK(env->rewards()[0] == 1.0f);
    CHECK(steps < 60);
  }
  SECTION("standing still loses") {
    auto env = make("3m");
    env->reset(4);
    const std::vector<int> stop{1, 1, 1};
    while (!env->done() && !env->truncated()) {
      std::vector<int> a(3);
      for (int i = 0; i < 3; ++i) a[static_cast<std::size_t>(i)] = env->action_mask(i)[1] ? 1 : 0;
      env->step(a.data());
    }
    CHECK(env->done());
    CHECK_FALSE(env->battle_won());
    CHECK(env->rewards()[0] == -1.0f);
  }
  SECTION("the time limit is a draw and a truncation") {
    auto env = make("3m", SmacReward::kSparse, 3);
    env->reset(4);
    const std::vector<int> stop{1, 1, 1};
    for (int t = 0; t < 3; ++t) {
      CHECK_FALSE(env->truncated());
      env->step(stop.data());
      CHECK(env->rewards()[0] == 0.0f);
      CHECK_FALSE(env->done());
    }
    CHECK(env->truncated());
  }
  SECTION("dense is upstream's scaled reward; a won battle's dense return is 20") {
    auto env = make("3m", SmacReward::kDense);
    env->reset(4);
    double total = 0;
    while (!env->done()) {
      const auto a = focus_fire(*env);
      env->step(a.data());
      CHECK(static_cast<double>(env->rewards()[0]) == Approx(env->dense_reward()));
      total += env->dense_reward();
    }
    REQUIRE(env->battle_won());
    // every enemy's hp, 10 per kill and 200 for the win, over max_reward / 20
    CHECK(total == Approx(20.0).margin(1e-9));
  }
}

TEST_CASE("smaclite: an unavailable action is refused in one line, the world unchanged", "[smaclite]") {
  auto env = make("3m");
  env->reset(2);
  const json before = env->state();
  const std::vector<int> attack{6, 1, 1};  // no enemy is within range at reset
  const std::string msg = error_of([&] { env->step(attack.data()); });
  CHECK(msg.find("action 6 of agent 0 is unavailable") != std::string::npos);
  CHECK(msg.find('\n') == std::string::npos);
  CHECK(env->state() == before);
  const std::vector<int> noop{0, 1, 1};  // no-op is only for the dead
  CHECK(error_of([&] { env->step(noop.data()); }).find("unavailable") != std::string::npos);
  const std::vector<int> out{1, 1, 9};
  CHECK(!error_of([&] { env->step(out.data()); }).empty());
}

TEST_CASE("smaclite: same seed, same trajectory; the generator goes on across resets", "[smaclite]") {
  auto a = make("2s3z"), b = make("2s3z");
  std::mt19937 ga(7), gb(7);
  a->reset(11);
  b->reset(11);
  for (int t = 0; t < 150; ++t) {
    const auto x = random_actions(*a, ga), y = random_actions(*b, gb);
    REQUIRE(x == y);
    a->step(x.data());
    b->step(y.data());
    REQUIRE(a->state() == b->state());
    if (a->done() || a->truncated()) {
      a->reset();
      b->reset();
    }
  }
  auto c = make("2s3z");
  c->reset(12);
  CHECK(c->state().at("np_random") != make("2s3z")->state().at("np_random"));
}

TEST_CASE("smaclite: state JSON round-trips and a loaded env continues identically", "[smaclite]") {
  for (const std::string map : {"3m", "mmm", "2s3z", "bane_vs_bane", "corridor"}) {
    DYNAMIC_SECTION(map) {
      auto env = make(map, SmacReward::kDense, 0);
      std::unique_ptr<seac::sim::Env> follower;  // loaded from env's state, stepped alongside
      std::mt19937 g(3);
      env->reset(5);
      int compared = 0;
      for (int t = 0; t < 60; ++t) {
        if (t % 7 == 3) {
          const json s = env->state();
          follower = seac::sim::make_env_from_state(s);
          REQUIRE(follower->state() == s);
          std::mt19937 g2 = g;
          const auto a = random_actions(*env, g2);
          const json answer = seac::sim::conform_case(json{{"state", s}, {"actions", a}}.dump());
          REQUIRE_FALSE(answer.contains("error"));
          auto probe = seac::sim::make_env_from_state(s);
          probe->step(a.data());
          CHECK(answer.at("next_state") == probe->state());
          CHECK(answer.at("dense_reward").get<double>() == dynamic_cast<SmacliteEnv&>(*probe).dense_reward());
        }
        const auto a = random_actions(*env, g);
        env->step(a.data());
        if (follower) {
          follower->step(a.data());
          REQUIRE(follower->state() == env->state());
          for (int i = 0; i < env->num_agents(); ++i)
            REQUIRE(std::vector<float>(follower->obs(i), follower->obs(i) + env->obs_size()) ==
                    std::vector<float>(env->obs(i), env->obs(i) + env->obs_size()));
          ++compared;
        }
        if (env->done()) {
          env->reset();
          follower.reset();
        }
      }
      CHECK(compared > 10);
    }
  }
}

TEST_CASE("smaclite: an inconsistent state is refused naming the field", "[smaclite]") {
  auto env = make("3m");
  env->reset(1);
  const json good = env->state();
  auto refuse = [&](const std::function<void(json&)>& edit, const std::string& expect) {
    json s = good;
    edit(s);
    const std::string msg = error_of([&] { env->set_state(s); });
    INFO(msg);
    CHECK(msg.find(expect) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
    CHECK(env->state() == good);
  };
  refuse([](json& s) { s["units"][0]["hp"] = 46; }, "units[0].hp");
  refuse([](json& s) { s["units"][0]["hp"] = 0; }, "alive");
  refuse([](json& s) { s["units"][1]["pos"] = {1.1, 2.0}; }, "float32");
  refuse([](json& s) { s["units"].erase(5); }, "6 units");
  refuse([](json& s) { s["units"][3]["faction"] = "ALLY"; }, "units[3].faction");
  refuse([](json& s) { s["units"][2]["target"] = 17; }, "units[2].target");
  refuse([](json& s) { s["units"][0]["velocity_dtype"] = "float16"; }, "velocity_dtype");
  refuse([](json& s) { s["last_actions"] = {0, 1}; }, "last_actions");
  refuse([](json& s) { s["np_random"]["state"]["inc"] = "zz"; }, "inc");
  refuse([](json& s) { s["params"]["map"] = "mmm"; }, "map");
  refuse([](json& s) { s["units"][0]["speed"] = 2; }, "speed");
}

TEST_CASE("smaclite: malformed unit, map and terrain files name the file, field and value", "[smaclite]") {
  using seac::sim::smaclite::load_map_file;
  TempDir dir;
  const std::string unit_ok = R"({"hp": 45, "armor": 0, "damage": 6, "cooldown": 0.61, "speed": 3.15,
      "attack_range": 5, "size": 0.75, "attributes": ["LIGHT"], "valid_targets": ["GROUND"]})";
  auto map_with = [&](const std::string& units, const std::string& extra = "") {
    return std::string(R"({"name": "t", "num_allied_units": 1, "num_enemy_units": 1, "terrain_preset": "SIMPLE",
      "attack_point": [9, 16], "ally_has_shields": false, "enemy_has_shields": false, "num_unit_types": 0,)") +
           extra + R"("groups": [{"x": 9, "y": 16, "faction": "ALLY", "units": {)" + units +
           R"(: 1}}, {"x": 23, "y": 16, "faction": "ENEMY", "units": {"MARINE": 1}}]})";
  };
  // a custom unit works
  dir.write("mine.json", unit_ok);
  const std::string ok_map = dir.write("ok.json", map_with(R"("mine")"));
  CHECK(load_map_file(ok_map).types.front().name == "mine");
  SmacliteConfig c;
  c.map_file = ok_map;
  CHECK(SmacliteEnv(c).num_agents() == 1);

  auto refuse_unit = [&](const std::string& text, const std::string& expect) {
    dir.write("bad.json", text);
    const std::string map = dir.write("m.json", map_with(R"("bad")"));
    const std::string msg = error_of([&] { load_map_file(map); });
    INFO(msg);
    CHECK(msg.find("bad.json") != std::string::npos);
    CHECK(msg.find(expect) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  };
  refuse_unit(R"({"hp": 45})", "armor: missing");
  refuse_unit(unit_ok.substr(0, unit_ok.size() - 1) + R"(, "plane": "SPACE"})", "plane: unknown plane \"SPACE\"");
  refuse_unit(unit_ok.substr(0, unit_ok.size() - 1) + R"(, "wings": 2})", "wings: unknown field");
  refuse_unit(R"({"hp": -4, "armor": 0, "damage": 6, "cooldown": 0.61, "speed": 3.15, "attack_range": 5,
      "size": 0.75, "attributes": [], "valid_targets": []})", "hp: must be positive, got -4");
  refuse_unit(unit_ok.substr(0, unit_ok.size() - 1) + R"(, "targeter": "KAMIKAZE"})", "targeter_kwargs.radius: missing");
  refuse_unit("{not json", "not valid JSON");

  auto refuse_map = [&](const std::string& text, const std::string& expect) {
    const std::string map = dir.write("m2.json", text);
    const std::string msg = error_of([&] { load_map_file(map); });
    INFO(msg);
    CHECK(msg.find("m2.json") != std::string::npos);
    CHECK(msg.find(expect) != std::string::npos);
  };
  refuse_map(map_with(R"("MARINE")", R"("width": 0,)"), "width: out of range: 0");
  refuse_map(map_with(R"("TANK")"), "unknown unit \"TANK\"");
  std::string wrong_count = map_with(R"("MARINE")");
  wrong_count.replace(wrong_count.find("\"num_allied_units\": 1"), 21, "\"num_allied_units\": 2");
  refuse_map(wrong_count, "num_allied_units: 2, but the ALLY groups have 1 units");
  std::string bad_preset = map_with(R"("MARINE")");
  bad_preset.replace(bad_preset.find("SIMPLE"), 6, "SWAMP");
  refuse_map(bad_preset, "terrain_preset: unknown preset \"SWAMP\"");
  std::string inline_terrain = map_with(R"("MARINE")");
  inline_terrain.replace(inline_terrain.find(R"("terrain_preset": "SIMPLE")"), 26, R"("terrain": ["__", "_Q"])");
  refuse_map(inline_terrain, "terrain[1][1]: unknown terrain \"Q\"");

  // terrain text
  const std::string msg = error_of([] { seac::sim::smaclite::parse_terrain("__X\n_?_\n", "t.slt"); });
  CHECK(msg.find("t.slt") != std::string::npos);
  CHECK(msg.find("'?'") != std::string::npos);
  CHECK(error_of([] { seac::sim::smaclite::parse_terrain("___\n__\n", "r.slt"); }).find("r.slt: line") != std::string::npos);

  CHECK(error_of([] { seac::sim::make_env("smaclite-4m-v0"); }).find("smaclite-4m-v0") != std::string::npos);
  CHECK(error_of([] { seac::sim::make_env("smaclite-3m-v0", {"reward=shaped"}); }).find("reward") != std::string::npos);
}

// The three outcomes of 3m under scripted play, 100 episodes each (seeds
// 1000-1099): random available actions lose, focused fire (every agent
// attacks the lowest-numbered enemy in range, else moves east) wins, and
// retreating west until the 60-step limit draws. The README quotes these.
TEST_CASE("smaclite: 3m under scripted play: random loses, focused fire wins, retreat draws", "[smaclite]") {
  auto env = make("3m");
  std::mt19937 g(1);
  for (int policy = 0; policy < 3; ++policy) {
    int won = 0, lost = 0, drawn = 0;
    for (int ep = 0; ep < 100; ++ep) {
      env->reset(static_cast<std::uint64_t>(1000 + ep));
      while (!env->done() && !env->truncated()) {
        std::vector<int> a;
        if (policy == 0) a = random_actions(*env, g);
        else if (policy == 1) a = focus_fire(*env);
        else
          for (int i = 0; i < 3; ++i) a.push_back(!env->action_mask(i)[1] ? 0 : env->action_mask(i)[5] ? 5 : 1);
        env->step(a.data());
      }
      const float r = env->rewards()[0];
      (r > 0 ? won : r < 0 ? lost : drawn) += 1;
    }
    INFO("policy " << policy << ": " << won << " won, " << lost << " lost, " << drawn << " drawn");
    if (policy == 0) CHECK(lost >= 80);  // measured: 90 lost, 10 drawn
    if (policy == 1) CHECK(won == 100);
    if (policy == 2) CHECK(drawn == 100);
  }
}
