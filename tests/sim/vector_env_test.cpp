// VectorEnv: seeding seed + rank, automatic reset, the time-limit wrapper's
// truncation semantics, episode statistics, checkpoint round trip, and the
// action masks of worlds that have them.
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

// The counter with action masks that change with the state: 4 actions;
// in a state (step, value) agent i may take action j when
// (step + value + i + j) % 3 != 0, and always action 0 (so every row has
// one). Its end comes after `length` steps.
class MaskedCounterEnv final : public Env {
 public:
  explicit MaskedCounterEnv(int length, bool masks = true) : length_(length) {
    init_buffers(2, BoxSpace{{0, 0}, {1000, 1e9f}}, ActionSpace{{4}, {}, {}});
    if (masks) enable_action_mask();
  }
  std::string family() const override { return "masked-counter"; }
  void seed(std::uint64_t s) override { rng_.reseed(s); }
  using Env::reset;
  void reset() override {
    step_ = 0;
    value_ = static_cast<int>(rng_.below(1000));
    set_done(false);
    write_observations();
  }
  void step_discrete(const int* actions) override {
    ++step_;
    for (int i = 0; i < 2; ++i) rewards_mut()[i] = static_cast<float>(actions[i]);
    set_done(step_ >= length_);
    write_observations();
  }
  nlohmann::json state() const override { return {{"env", "masked-counter"}, {"step", step_}, {"value", value_}}; }
  void set_state(const nlohmann::json& s) override {
    step_ = s.at("step").get<int>();
    value_ = s.at("value").get<int>();
    write_observations();
  }
  // Observations and masks (the masks are recomputed from the state).
  void write_observations() override {
    for (int i = 0; i < 2; ++i) {
      obs_mut(i)[0] = static_cast<float>(step_);
      obs_mut(i)[1] = static_cast<float>(value_);
      if (!action_mask()) continue;
      for (int j = 0; j < 4; ++j) action_mask_mut(i)[j] = j == 0 || (step_ + value_ + i + j) % 3 != 0 ? 1 : 0;
    }
  }
  static std::uint8_t expected(int step, int value, int i, int j) {
    return j == 0 || (step + value + i + j) % 3 != 0 ? 1 : 0;
  }

 private:
  int length_;
  int step_ = 0;
  int value_ = 0;
};

std::unique_ptr<VectorEnv> make_masked(int n, int length, int limit) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(std::make_unique<MaskedCounterEnv>(length));
  return std::make_unique<VectorEnv>(std::move(envs), limit);
}

// Every copy's mask slot (only the ended copies' with `ended_only`) equals
// what its observation's state gives.
void check_masks_match_obs(const VectorEnv& v, const std::uint8_t* masks, const float* obs, bool ended_only = false) {
  for (int e = 0; e < v.num_envs(); ++e)
    for (int i = 0; i < 2; ++i) {
      if (ended_only && !v.ended()[e]) continue;
      const int step = static_cast<int>(obs[(e * 2 + i) * 2]);
      const int value = static_cast<int>(obs[(e * 2 + i) * 2 + 1]);
      for (int j = 0; j < 4; ++j) {
        INFO("env " << e << " agent " << i << " action " << j);
        REQUIRE(masks[(e * 2 + i) * 4 + j] == MaskedCounterEnv::expected(step, value, i, j));
      }
    }
}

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

TEST_CASE("worlds without masks have none", "[vector_env][mask]") {
  auto v = make(2, 5, 0);
  v->reset(1);
  CHECK(v->action_mask() == nullptr);
  CHECK(v->final_action_mask() == nullptr);
  CHECK_FALSE(v->has_action_masks());
}

TEST_CASE("masks: [env][agent][n] for the observation to act on, the new episode's after a reset", "[vector_env][mask]") {
  auto v = make_masked(3, 4, 0);
  v->reset(11);
  REQUIRE(v->has_action_masks());
  REQUIRE(v->action_mask() != nullptr);
  check_masks_match_obs(*v, v->action_mask(), v->obs());
  for (int e = 0; e < 3; ++e)
    for (int k = 0; k < 2 * 4; ++k) CHECK(v->action_mask()[e * 8 + k] == v->env(e).action_mask()[k]);
  bool saw_unavailable = false;
  int ends = 0;
  for (int t = 0; t < 11; ++t) {
    int actions[3 * 2];
    for (int e = 0; e < 3; ++e)
      for (int i = 0; i < 2; ++i) {
        // the last available action of each row (they vary with the state)
        int a = 0;
        for (int j = 0; j < 4; ++j)
          if (v->action_mask()[(e * 2 + i) * 4 + j]) a = j;
          else saw_unavailable = true;
        actions[e * 2 + i] = a;
      }
    v->step(actions);
    check_masks_match_obs(*v, v->action_mask(), v->obs());
    for (int e = 0; e < 3; ++e)
      if (v->ended()[e]) {
        ++ends;
        // The ended episode's last mask is beside its final observation; the
        // slot to act on holds the new episode's first (step 0).
        CHECK(v->obs()[e * 4] == 0.0f);
        CHECK(v->final_obs()[e * 4] == 4.0f);
      }
    check_masks_match_obs(*v, v->final_action_mask(), v->final_obs(), /*ended_only=*/true);
  }
  CHECK(saw_unavailable);
  CHECK(ends == 6);
  // The environment refuses an unavailable action through the vector env too.
  int bad[6] = {0, 0, 0, 0, 0, 0};
  int e = -1, i = -1, j = -1;
  for (int r = 0; r < 6 && e < 0; ++r)
    for (int a = 0; a < 4; ++a)
      if (!v->action_mask()[r * 4 + a]) {
        e = r / 2, i = r % 2, j = a;
        break;
      }
  REQUIRE(e >= 0);
  bad[e * 2 + i] = j;
  CHECK_THROWS_WITH(v->step(bad), Catch::Contains("unavailable"));
}

TEST_CASE("masks: a loaded vector env has the saved state's masks and continues identically", "[vector_env][mask]") {
  auto a = make_masked(2, 7, 5);
  a->reset(3);
  const int actions[4] = {0, 0, 0, 0};
  for (int t = 0; t < 4; ++t) a->step(actions);
  const nlohmann::json saved = nlohmann::json::parse(a->save().dump());
  auto b = make_masked(2, 7, 5);
  b->reset(99);  // other masks than a's
  b->load(saved);
  for (int k = 0; k < 2 * 2 * 4; ++k) REQUIRE(a->action_mask()[k] == b->action_mask()[k]);
  for (int t = 0; t < 20; ++t) {
    a->step(actions);
    b->step(actions);
    for (int k = 0; k < 2 * 2 * 2; ++k) REQUIRE(a->obs()[k] == b->obs()[k]);
    for (int k = 0; k < 2 * 2 * 4; ++k) REQUIRE(a->action_mask()[k] == b->action_mask()[k]);
    for (int k = 0; k < 2; ++k) {
      REQUIRE(a->ended()[k] == b->ended()[k]);
      if (a->ended()[k])
        for (int m = 0; m < 2 * 4; ++m) REQUIRE(a->final_action_mask()[k * 8 + m] == b->final_action_mask()[k * 8 + m]);
    }
  }
}

TEST_CASE("masks: copies with and without masks do not mix", "[vector_env][mask]") {
  std::vector<std::unique_ptr<Env>> envs;
  envs.push_back(std::make_unique<MaskedCounterEnv>(3));
  envs.push_back(std::make_unique<MaskedCounterEnv>(3, /*masks=*/false));
  CHECK_THROWS_WITH(VectorEnv(std::move(envs), 0), Catch::Contains("action masks in some copies but not in others"));
}
