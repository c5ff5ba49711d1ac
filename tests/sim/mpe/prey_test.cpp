// The predator-prey worlds' prey (sim/mpe/prey.*): the kinds' names, the
// seac-actor-mlp-1 policy (forward pass on a hand-computed network, sampling,
// file errors), the scripted fleer's choices, the missing-file message, and
// the shipped trained prey (models/prey/trained.json): it fits the default
// world and evades chasing predators better than a random prey.
#include <catch2/catch.hpp>

#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/mpe/prey.h"
#include "sim/mpe/simple_tag.h"
#include "sim/model_files.h"
#include "sim/registry.h"

namespace {

using nlohmann::json;
using seac::sim::MlpPrey;
using seac::sim::PreyKind;
using seac::sim::PreyObsLayout;
using seac::sim::Rng;

// obs 14 -> hidden [2] -> 5 logits. Hidden 0 = obs[0] - 1 (ReLU), hidden 1 =
// -obs[1]; logit a = (a + 1) * h0 + bias_a, bias 0 except logit 4 = 0.5.
json small_net() {
  json w1 = json::array();
  std::vector<double> r0(14, 0.0), r1(14, 0.0);
  r0[0] = 1;
  r1[1] = -1;
  w1.push_back(r0);
  w1.push_back(r1);
  json w2 = json::array();
  for (int a = 0; a < 5; ++a) w2.push_back({a + 1.0, 0.0});
  return json{{"format", "seac-actor-mlp-1"},
              {"obs_size", 14},
              {"actions", 5},
              {"hidden", {2}},
              {"layers",
               {{{"weight", w1}, {"bias", {-1.0, 0.0}}}, {{"weight", w2}, {"bias", {0, 0, 0, 0, 0.5}}}}}};
}

// Predators 0..2 step toward the prey along the axis of the larger gap.
void chase(const seac::sim::MpeSimpleTagEnv& env, int* actions) {
  for (int i = 0; i < 3; ++i) {
    const double dx = env.pos(3)[0] - env.pos(i)[0], dy = env.pos(3)[1] - env.pos(i)[1];
    actions[i] = std::fabs(dx) > std::fabs(dy) ? (dx > 0 ? 1 : 2) : (dy > 0 ? 3 : 4);
  }
}

// Mean touches of the prey per 25-step episode against chasing predators.
double touches_per_episode(const std::string& prey, int episodes) {
  auto made = seac::sim::make_env("mpe-simple-tag-v0", {"prey=" + prey, "reward=dense"});
  auto& env = dynamic_cast<seac::sim::MpeSimpleTagEnv&>(*made);
  env.reset(11);
  double touches = 0;
  int actions[3];
  for (int e = 0; e < episodes; ++e) {
    env.reset();
    for (int t = 0; t < 25; ++t) {
      chase(env, actions);
      env.step(actions);
      touches += -env.world_rewards()[3] >= 10 ? std::floor(-env.world_rewards()[3] / 10) : 0;
    }
  }
  return touches / episodes;
}

}  // namespace

TEST_CASE("prey: kind names round-trip, unknown names are refused", "[mpe][prey]") {
  for (PreyKind k : {PreyKind::kTrained, PreyKind::kScripted, PreyKind::kRandom, PreyKind::kStill})
    CHECK(seac::sim::parse_prey_kind(seac::sim::prey_kind_name(k)) == k);
  CHECK_FALSE(seac::sim::parse_prey_kind("maddpg").has_value());
  CHECK(PreyObsLayout{}.size() == 14);
  CHECK(PreyObsLayout{4, 2, 3}.size() == 4 + 6 + 10 + 2);
}

TEST_CASE("prey: the MLP policy computes its layers and samples its softmax", "[mpe][prey]") {
  MlpPrey net(small_net(), "small");
  CHECK(net.obs_size() == 14);
  std::vector<double> obs(14, 0.0);
  float z[5];
  obs[0] = 3;  // h0 = 2, h1 = relu(-0) = 0
  net.logits(obs.data(), z);
  for (int a = 0; a < 4; ++a) CHECK(z[a] == Approx(2.0 * (a + 1)));
  CHECK(z[4] == Approx(10.5));
  obs[0] = 0.5;  // h0 = relu(-0.5) = 0: every logit is its bias
  net.logits(obs.data(), z);
  CHECK(z[0] == 0.0f);
  CHECK(z[4] == 0.5f);

  // Sampling: logits 0,0,0,0,0.5 -> p(4) = e^0.5 / (4 + e^0.5) = 0.2919.
  Rng rng(5);
  int four = 0;
  const int n = 20000;
  for (int t = 0; t < n; ++t) four += net.act(0, obs.data(), 14, rng) == 4 ? 1 : 0;
  CHECK(four / static_cast<double>(n) == Approx(std::exp(0.5) / (4 + std::exp(0.5))).margin(0.01));
  // A dominant logit is always chosen; the same generator state, the same draws.
  obs[0] = 100;
  for (int t = 0; t < 100; ++t) CHECK(net.act(0, obs.data(), 14, rng) == 4);
  Rng r1(9), r2(9);
  obs[0] = 1.2;
  for (int t = 0; t < 100; ++t) CHECK(net.act(0, obs.data(), 14, r1) == net.act(0, obs.data(), 14, r2));
  CHECK_THROWS_WITH(net.act(0, obs.data(), 12, rng), Catch::Contains("14") && Catch::Contains("12"));
}

TEST_CASE("prey: a malformed policy file is refused naming the field", "[mpe][prey][errors]") {
  auto refuse = [](json f, const std::string& needle) {
    INFO(needle);
    CHECK_THROWS_WITH(MlpPrey(f, "prey.json"), Catch::Contains("prey.json") && Catch::Contains(needle));
  };
  json f = small_net();
  f["format"] = "seac-actor-mlp-0";
  refuse(f, "format");
  f = small_net();
  f.erase("obs_size");
  refuse(f, "obs_size");
  f = small_net();
  f["actions"] = 4;
  refuse(f, "actions");
  f = small_net();
  f["hidden"] = {2, 3};
  refuse(f, "layers");
  f = small_net();
  f["layers"][0]["weight"][1] = std::vector<double>(13, 0.0);
  refuse(f, "layers[0].weight[1]");
  f = small_net();
  f["layers"][1]["bias"][2] = "x";
  refuse(f, "layers[1].bias[2]");
  f = small_net();
  f["layers"][1]["bias"][2] = 1e300;
  refuse(f, "finite");
}

TEST_CASE("prey: the scripted prey flees predators, obstacles and the border", "[mpe][prey]") {
  auto policy = seac::sim::make_prey_policy(PreyKind::kScripted, PreyObsLayout{});
  Rng rng(1);
  // obs: vel, pos, 2 landmarks (rel), 3 predators (rel); landmarks far off.
  auto obs_with = [](double px, double py, std::vector<std::vector<double>> preds) {
    std::vector<double> o = {0, 0, px, py, 5, 5, -5, 5};
    for (auto& p : preds) {
      o.push_back(p[0]);
      o.push_back(p[1]);
    }
    return o;
  };
  // A predator close on +x: go -x (action 2); on -y: go +y (3).
  auto o = obs_with(0, 0, {{0.2, 0.0}, {3, 3}, {-3, 3}});
  CHECK(policy->act(0, o.data(), 14, rng) == 2);
  o = obs_with(0, 0, {{0.0, -0.2}, {3, 3}, {-3, 3}});
  CHECK(policy->act(0, o.data(), 14, rng) == 3);
  // At the +x border with predators far away: back inside (-x).
  o = obs_with(0.97, 0, {{-1.9, 1.5}, {-1.9, -1.5}, {-1.95, 0.1}});
  CHECK(policy->act(0, o.data(), 14, rng) == 2);
  // The still kind has no policy (no-op).
  CHECK(seac::sim::make_prey_policy(PreyKind::kStill, PreyObsLayout{}) == nullptr);
}

TEST_CASE("prey: a missing trained prey names the file and the command that makes it", "[mpe][prey][errors]") {
  const std::string dir = (std::filesystem::temp_directory_path() / "seac-no-models").string();
  const char* old = std::getenv("SEAC_MODELS_DIR");
  const std::string keep = old ? old : "";
  ::setenv("SEAC_MODELS_DIR", dir.c_str(), 1);
  CHECK_THROWS_WITH(seac::sim::make_env("mpe-simple-tag-v0", {}),
                    Catch::Contains(dir + "/prey/trained.json") && Catch::Contains("scripts/train-prey"));
  if (old) ::setenv("SEAC_MODELS_DIR", keep.c_str(), 1);
  else ::unsetenv("SEAC_MODELS_DIR");
}

TEST_CASE("prey: the shipped trained prey fits the default world and evades better than random", "[mpe][prey]") {
  auto prey = seac::sim::trained_prey(14);
  CHECK(prey->obs_size() == 14);
  CHECK(prey->actions() == 5);
  // Another world size: both sizes named.
  CHECK_THROWS_WITH(seac::sim::make_env("mpe-simple-tag-v0", {"num_obstacles=3"}),
                    Catch::Contains("14") && Catch::Contains("16"));
  const double trained = touches_per_episode("trained", 400);
  const double random = touches_per_episode("random", 400);
  INFO("touches per episode: trained " << trained << ", random " << random);
  // Measured when it was shipped: 1.5 against 7.5 (docs/data/prey-stats.csv).
  CHECK(trained < 0.5 * random);
}
