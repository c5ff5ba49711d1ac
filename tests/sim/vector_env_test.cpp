// VectorEnv: seeding seed + rank, automatic reset, the time-limit wrapper's
// truncation semantics, episode statistics and checkpoint round trip.
#include <catch2/catch.hpp>

#include <memory>
#include <nlohmann/json.hpp>

#include "sim/env.h"
#include "sim/registry.h"
#include "sim/vector_env.h"

namespace {

using seac::sim::ActionSpace;
using seac::sim::BoxSpace;
using seac::sim::Env;
using seac::sim::VectorEnv;

// A two-agent counter: observation [step, seed-derived value]; each agent is
// rewarded its action; the episode ends by itself after `length` steps.
// With `box`, actions are one float per agent in [-1, 2] (clipped).
class CounterEnv final : public Env {
 public:
  explicit CounterEnv(int length, bool box = false) : length_(length) {
    init_buffers(2, BoxSpace{{0, 0}, {1000, 1e9f}},
                 box ? ActionSpace{{}, {-1.0f}, {2.0f}} : ActionSpace{{3}, {}, {}});
  }
  std::string family() const override { return "counter"; }
  void seed(std::uint64_t s) override { rng_.reseed(s); }
  using Env::reset;
  void reset() override {
    step_ = 0;
    value_ = static_cast<float>(rng_.below(1000000));
    set_done(false);
    write_observations();
  }
  void step_discrete(const int* actions) override {
    ++step_;
    for (int i = 0; i < 2; ++i) rewards_mut()[i] = static_cast<float>(actions[i]);
    set_done(step_ >= length_);
    write_observations();
  }
  void step_box(const float* actions) override {
    float clipped[2];
    clip_to_box(actions, clipped);
    ++step_;
    for (int i = 0; i < 2; ++i) rewards_mut()[i] = clipped[i];
    set_done(step_ >= length_);
    write_observations();
  }
  nlohmann::json state() const override { return {{"env", "counter"}, {"step", step_}, {"value", value_}}; }
  void set_state(const nlohmann::json& s) override {
    step_ = s.at("step").get<int>();
    value_ = s.at("value").get<float>();
    write_observations();
  }
  void write_observations() override {
    for (int i = 0; i < 2; ++i) {
      obs_mut(i)[0] = static_cast<float>(step_);
      obs_mut(i)[1] = value_;
    }
  }

 private:
  int length_;
  int step_ = 0;
  float value_ = 0;
};

std::unique_ptr<VectorEnv> make(int n, int length, int limit, bool box = false) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(std::make_unique<CounterEnv>(length, box));
  return std::make_unique<VectorEnv>(std::move(envs), limit);
}

}  // namespace

TEST_CASE("copies are seeded seed + rank", "[vector_env]") {
  auto v = make(3, 10, 0);
  v->reset(7);
  CounterEnv single(10);
  for (int i = 0; i < 3; ++i) {
    single.reset(7 + i);
    CHECK(v->obs()[i * 2 * 2 + 1] == single.obs(0)[1]);
  }
  CHECK(v->obs()[1] != v->obs()[2 * 2 + 1]);
}

TEST_CASE("float actions reach every copy in [env][agent] order, clipped to the Box", "[vector_env]") {
  auto v = make(2, 10, 0, true);
  v->reset(3);
  const float actions[4] = {0.5f, -3.0f, 1.5f, 7.0f};
  v->step(actions);
  CHECK(v->rewards()[0] == 0.5f);
  CHECK(v->rewards()[1] == -1.0f);
  CHECK(v->rewards()[2] == 1.5f);
  CHECK(v->rewards()[3] == 2.0f);
  const int ints[4] = {0, 0, 0, 0};
  CHECK_THROWS_WITH(v->step(ints), Catch::Matchers::Contains("takes float actions"));
  auto d = make(1, 10, 0);
  d->reset(3);
  CHECK_THROWS_WITH(d->step(actions), Catch::Matchers::Contains("takes integer actions"));
}

TEST_CASE("an environment's own end is done, not truncated, and resets the copy", "[vector_env]") {
  auto v = make(2, 3, 0);
  v->reset(1);
  const int actions[4] = {1, 2, 0, 1};
  v->step(actions);
  v->step(actions);
  CHECK(v->ended()[0] == 0);
  v->step(actions);
  CHECK(v->ended()[0] == 1);
  CHECK(v->truncated()[0] == 0);
  REQUIRE(v->finished().size() == 2);
  CHECK(v->finished()[0].length == 3);
  CHECK(v->finished()[0].returns == std::vector<float>{3, 6});
  CHECK(v->finished()[1].returns == std::vector<float>{0, 3});
  CHECK(v->finished()[0].total() == 9);
  // The observation slot already holds the new episode's first observation;
  // final_obs the ended episode's last one, for both agents of both copies.
  CHECK(v->obs()[0] == 0.0f);
  CHECK(v->episode_step(0) == 0);
  for (int k = 0; k < 4; ++k) CHECK(v->final_obs()[2 * k] == 3.0f);
  CHECK(v->final_obs()[1] != v->obs()[1]);  // the old episode's value, not the new one's
  CHECK(v->final_obs()[1] == v->final_obs()[3]);
}

TEST_CASE("final observations are those of the episode that ended, by limit too", "[vector_env]") {
  auto v = make(2, 4, 3);  // copy ends by the limit at 3 steps
  v->reset(5);
  const int actions[4] = {0, 0, 0, 0};
  const float value0 = v->obs()[1];
  v->step(actions);
  v->step(actions);
  v->step(actions);
  REQUIRE(v->ended()[0] == 1);
  REQUIRE(v->truncated()[0] == 1);
  CHECK(v->final_obs()[0] == 3.0f);
  CHECK(v->final_obs()[1] == value0);
  CHECK(v->obs()[0] == 0.0f);
}

TEST_CASE("the time limit truncates unless the environment ends on that step", "[vector_env]") {
  SECTION("limit before the environment's end: truncated") {
    auto v = make(1, 50, 25);
    v->reset(0);
    const int actions[2] = {0, 0};
    for (int t = 0; t < 24; ++t) {
      v->step(actions);
      REQUIRE(v->ended()[0] == 0);
    }
    v->step(actions);
    CHECK(v->ended()[0] == 1);
    CHECK(v->truncated()[0] == 1);
    CHECK(v->finished().at(0).length == 25);
  }
  SECTION("environment ends exactly at the limit: a true end") {
    auto v = make(1, 25, 25);
    v->reset(0);
    const int actions[2] = {0, 0};
    for (int t = 0; t < 25; ++t) v->step(actions);
    CHECK(v->ended()[0] == 1);
    CHECK(v->truncated()[0] == 0);
  }
  SECTION("no limit: only the environment ends episodes") {
    auto v = make(1, 40, 0);
    v->reset(0);
    const int actions[2] = {0, 0};
    for (int t = 0; t < 39; ++t) {
      v->step(actions);
      REQUIRE(v->ended()[0] == 0);
    }
    v->step(actions);
    CHECK(v->ended()[0] == 1);
    CHECK(v->truncated()[0] == 0);
  }
}

TEST_CASE("save and load continue identically", "[vector_env]") {
  auto a = make(2, 7, 5);
  a->reset(3);
  const int actions[4] = {1, 2, 2, 1};
  for (int t = 0; t < 4; ++t) a->step(actions);
  const nlohmann::json saved = a->save();
  auto b = make(2, 7, 5);
  b->reset(99);
  b->load(saved);
  for (int t = 0; t < 20; ++t) {
    a->step(actions);
    b->step(actions);
    for (int k = 0; k < 2 * 2 * 2; ++k) REQUIRE(a->obs()[k] == b->obs()[k]);
    for (int k = 0; k < 2; ++k) REQUIRE(a->ended()[k] == b->ended()[k]);
  }
  auto c = make(3, 7, 5);
  CHECK_THROWS_WITH(c->load(saved), Catch::Contains("expected 3 environments"));
}

TEST_CASE("bad construction is rejected", "[vector_env]") {
  std::vector<std::unique_ptr<Env>> none;
  CHECK_THROWS_WITH(VectorEnv(std::move(none), 0), Catch::Contains("at least one"));
  std::vector<std::unique_ptr<Env>> one;
  one.push_back(std::make_unique<CounterEnv>(3));
  CHECK_THROWS_WITH(VectorEnv(std::move(one), -1), Catch::Contains("time limit"));
}

// Fuzz finding (tests/fuzz/checkpoint_fuzz.cpp): nlohmann's get<uint64_t>()
// of a float like 7.87e39 in "rng" (or get<int>() of "episode_step") is an
// out-of-range cast, undefined behaviour; such fields are now an Error.

TEST_CASE("vector env checkpoints with out-of-range numbers are refused", "[vector_env][fuzz]") {
  auto make = [] {
    std::vector<std::unique_ptr<Env>> envs;
    for (int i = 0; i < 2; ++i) envs.push_back(seac::sim::make_env("Foraging-5x5-2p-1f-v3"));
    return VectorEnv(std::move(envs), 25);
  };
  VectorEnv v = make();
  v.reset(1);
  const nlohmann::json good = v.save();
  for (const auto& [field, value] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"rng", nlohmann::json::array({7.8705e39, 1, 2, 3})},
           {"rng", nlohmann::json::array({-1, 1, 2, 3})},
           {"rng", nlohmann::json::array({1, 2, 3})},
           {"episode_step", 1e40},
           {"episode_step", -2}}) {
    nlohmann::json j = good;
    j["envs"][1][field] = value;
    INFO(j["envs"][1][field].dump());
    CHECK_THROWS_AS(v.load(j), seac::sim::Error);
    CHECK_THROWS_WITH(v.load(j), Catch::Contains(field));
  }
  nlohmann::json j = good;
  j["time_limit"] = 1e40;
  CHECK_THROWS_WITH(v.load(j), Catch::Contains("time limit"));
  CHECK_NOTHROW(v.load(good));
}
