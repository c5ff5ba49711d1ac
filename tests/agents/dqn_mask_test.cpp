// Available-action masks in IQL / SEQL (agents/dqn_learner.cpp): no
// unavailable action is ever taken (warm-up, exploration, greedy,
// evaluation), exploration is uniform over the available actions, greedy
// is the best available Q-value, the replay buffer stores each transition's
// next-state mask (an ended episode's final one), save/load keeps the masks.
// The targets' masked max / argmax are in q_backend_test.cpp.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "agents/action_mask.h"
#include "agents/learner.h"
#include "agents/learner_internal.h"
#include "agents/q_net.h"
#include "tests/agents/masked_env.h"
#include "tests/agents/test_util.h"

using namespace seac::agents;
using namespace seac::agents::test;
using Catch::Matchers::Contains;

namespace {

Hyperparams q_hp(Algo algo, Backend backend = Backend::kFast) {
  Hyperparams hp = Hyperparams::for_algo(algo);
  hp.backend = backend;
  hp.num_processes = 2;
  hp.num_steps = 2;
  hp.hidden = 16;
  hp.batch_size = 8;
  hp.buffer_capacity = 50;
  hp.warmup = 12;
  hp.epsilon_steps = 200;
  hp.lr = 1e-3;
  return hp;
}

LearnerShape masked_shape(const MaskedFakeEnv& env) {
  LearnerShape s{env.N, env.D, env.A, env.E};
  s.action_masks = true;
  return s;
}

std::vector<float> online_of(Learner& l) {
  QBackend& b = q_learner_backend(l);
  const std::size_t n = static_cast<std::size_t>(b.num_nets()) * b.layout().count;
  std::vector<float> on(n), tg(n);
  b.get_params(on.data(), tg.data());
  return on;
}

// One act/step/observe round (and an update at the rollout's end).
void round(Learner& l, MaskedFakeEnv& env, std::vector<int>& actions, int* in_rollout) {
  l.act(actions.data());
  env.step(actions.data());
  l.observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data(), env.final_obs.data(),
            env.mask.data(), env.final_mask.data());
  if (++*in_rollout == l.hyperparams().num_steps) {
    l.update();
    *in_rollout = 0;
  }
}

std::vector<int> run(Learner& l, MaskedFakeEnv& env, int steps, int* in_rollout) {
  std::vector<int> all, actions(static_cast<std::size_t>(env.E * env.N));
  for (int s = 0; s < steps; ++s) {
    round(l, env, actions, in_rollout);
    all.insert(all.end(), actions.begin(), actions.end());
  }
  return all;
}

}  // namespace

TEST_CASE("dqn masks: IQL / SEQL never take an unavailable action", "[agents][dqn][mask]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  MaskedFakeEnv env(2, 2, 6, 5, 21);
  auto l = Learner::create(q_hp(algo, backend), masked_shape(env), 3);
  l->start(env.obs.data(), env.mask.data());
  int s = 0;
  run(*l, env, 300, &s);  // warm-up, then epsilon from 1 down
  CHECK(env.actions_seen == 1200);
  CHECK(env.violations == 0);
  MaskedFakeEnv many(400, 2, 6, 5, 5);
  std::vector<int> actions(800);
  l->seed_eval(2);
  for (const bool greedy : {false, true}) {
    l->act_eval(many.obs.data(), 400, actions.data(), greedy, many.mask.data());
    many.step(actions.data());
  }
  CHECK(many.violations == 0);
}

TEST_CASE("dqn masks: greedy actions are the best available Q-value", "[agents][dqn][mask]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  INFO(algo_name(algo));
  MaskedFakeEnv env(2, 2, 6, 5, 22);
  Hyperparams hp = q_hp(algo);
  hp.epsilon = 0;  // after the warm-up every action is greedy
  auto l = Learner::create(hp, masked_shape(env), 4);
  l->start(env.obs.data(), env.mask.data());
  int s = 0;
  run(*l, env, 20, &s);  // past the warm-up of 12 transitions (2 per step)
  std::vector<int> actions(4);
  std::vector<float> q(4 * 5), values(4);
  int differs_from_unmasked = 0;
  for (int t = 0; t < 100; ++t) {
    l->forward_eval(env.obs.data(), 2, q.data(), values.data());  // Q-values of the observations to act on
    const std::vector<std::uint8_t> mask = env.mask;
    round(*l, env, actions, &s);
    for (int r = 0; r < 4; ++r) {
      const float* qr = q.data() + r * 5;
      CHECK(actions[static_cast<std::size_t>(r)] == masked_argmax(qr, mask.data() + r * 5, 5));
      differs_from_unmasked += actions[static_cast<std::size_t>(r)] != masked_argmax(qr, nullptr, 5);
    }
  }
  CHECK(differs_from_unmasked > 40);
  CHECK(env.violations == 0);
  // Evaluation's greedy choice too.
  std::vector<int> g(4);
  l->act_eval(env.obs.data(), 2, g.data(), true, env.mask.data());
  l->forward_eval(env.obs.data(), 2, q.data(), values.data());
  for (int r = 0; r < 4; ++r) CHECK(g[static_cast<std::size_t>(r)] == masked_argmax(q.data() + r * 5, env.mask.data() + r * 5, 5));
}

TEST_CASE("dqn masks: random exploration is uniform over the available actions", "[agents][dqn][mask]") {
  // Warm-up only (uniform random actions): each action's count is the sum,
  // over the draws where it was available, of 1 / (available actions);
  // action 4 is never available.
  MaskedFakeEnv env(2, 2, 6, 5, 23, /*never_last=*/true);
  Hyperparams hp = q_hp(Algo::kIql);
  hp.warmup = 1000000;
  hp.buffer_capacity = 64;
  auto l = Learner::create(hp, masked_shape(env), 5);
  l->start(env.obs.data(), env.mask.data());
  std::vector<double> expected(5, 0.0);
  std::vector<long> seen(5, 0);
  std::vector<int> actions(4);
  int s = 0;
  for (int t = 0; t < 3000; ++t) {
    const std::vector<std::uint8_t> mask = env.mask;
    round(*l, env, actions, &s);
    for (int r = 0; r < 4; ++r) {
      const std::uint8_t* m = mask.data() + r * 5;
      const int c = count_available(m, 5);
      for (int j = 0; j < 5; ++j) expected[static_cast<std::size_t>(j)] += m[j] ? 1.0 / c : 0.0;
      ++seen[static_cast<std::size_t>(actions[static_cast<std::size_t>(r)])];
    }
  }
  CHECK(env.violations == 0);
  CHECK(seen[4] == 0);
  for (int j = 0; j < 4; ++j) {
    INFO("action " << j << " seen " << seen[static_cast<std::size_t>(j)] << " expected " << expected[static_cast<std::size_t>(j)]);
    CHECK(std::fabs(seen[static_cast<std::size_t>(j)] - expected[static_cast<std::size_t>(j)]) <
          4.5 * std::sqrt(expected[static_cast<std::size_t>(j)]));
  }
}

TEST_CASE("dqn masks: an ended episode's next-state mask is its final mask", "[agents][dqn][mask]") {
  // Two runs that differ only in the final masks they are given: the
  // learning differs, so those are what the transitions store.
  MaskedFakeEnv e1(2, 2, 6, 5, 7), e2(2, 2, 6, 5, 7);
  auto a = Learner::create(q_hp(Algo::kIql), masked_shape(e1), 2);
  auto b = Learner::create(q_hp(Algo::kIql), masked_shape(e2), 2);
  a->start(e1.obs.data(), e1.mask.data());
  b->start(e2.obs.data(), e2.mask.data());
  const std::vector<std::uint8_t> ones(e1.mask.size(), 1);
  std::vector<int> actions(4);
  for (int k = 0; k < 40; ++k) {
    a->act(actions.data());
    e1.step(actions.data());
    a->observe(e1.obs.data(), e1.rewards.data(), e1.ended.data(), e1.truncated.data(), e1.final_obs.data(),
               e1.mask.data(), e1.final_mask.data());
    b->act(actions.data());
    e2.step(actions.data());
    b->observe(e2.obs.data(), e2.rewards.data(), e2.ended.data(), e2.truncated.data(), e2.final_obs.data(),
               e2.mask.data(), ones.data());
    if (k % 2 == 1) {
      a->update();
      b->update();
    }
  }
  CHECK(online_of(*a) != online_of(*b));
  // Without final masks an ended step is refused.
  auto c = Learner::create(q_hp(Algo::kIql), masked_shape(e1), 2);
  c->start(e1.obs.data(), e1.mask.data());
  std::vector<std::uint8_t> ended = {1, 0}, truncated = {0, 0};
  c->act(actions.data());
  CHECK_THROWS_WITH(c->observe(e1.obs.data(), e1.rewards.data(), ended.data(), truncated.data(), e1.final_obs.data(),
                               e1.mask.data(), nullptr),
                    Contains("final_mask"));
  CHECK_THROWS_WITH(c->observe(e1.obs.data(), e1.rewards.data(), ended.data(), truncated.data(), e1.final_obs.data()),
                    Contains("next_mask must be given"));
}

TEST_CASE("dqn masks: save/load with the masked replay buffer continues identically", "[agents][dqn][mask]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  MaskedFakeEnv env(2, 2, 6, 5, 8);
  Hyperparams hp = q_hp(algo, backend);
  hp.buffer_capacity = 16;  // wraps around before the save
  auto a = Learner::create(hp, masked_shape(env), 3);
  a->start(env.obs.data(), env.mask.data());
  int s = 0;
  run(*a, env, 23, &s);  // mid-rollout
  const std::string path = temp_path("dqn_mask_roundtrip");
  a->save(path);
  MaskedFakeEnv env_b = env;
  int s_b = s;
  const auto ra = run(*a, env, 25, &s);
  auto b = Learner::create(hp, masked_shape(env_b), 77);
  b->load(path);
  const auto rb = run(*b, env_b, 25, &s_b);
  CHECK(ra == rb);
  CHECK(online_of(*a) == online_of(*b));
  CHECK(env.violations == 0);

  // Masked and unmasked files do not load into each other, by name.
  auto plain = Learner::create(hp, LearnerShape{2, 6, 5, 2}, 3);
  CHECK_THROWS_WITH(plain->load(path), Contains("with action masks does not fit this learner without"));
  const std::string plain_path = temp_path("dqn_mask_plain");
  plain->save(plain_path);
  CHECK_THROWS_WITH(b->load(plain_path), Contains("without action masks does not fit this learner with"));
  std::remove(plain_path.c_str());
  std::remove(path.c_str());
}

TEST_CASE("dqn masks: all-ones masks give the unmasked learner's run, bit for bit", "[agents][dqn][mask]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  INFO(algo_name(algo));
  MaskedFakeEnv e1(2, 2, 6, 5, 9), e2(2, 2, 6, 5, 9);
  auto masked = Learner::create(q_hp(algo), masked_shape(e1), 6);
  auto plain = Learner::create(q_hp(algo), LearnerShape{2, 6, 5, 2}, 6);
  const std::vector<std::uint8_t> ones(e1.mask.size(), 1);
  masked->start(e1.obs.data(), ones.data());
  plain->start(e2.obs.data());
  std::vector<int> a1(4), a2(4);
  for (int t = 0; t < 60; ++t) {
    masked->act(a1.data());
    plain->act(a2.data());
    REQUIRE(a1 == a2);
    e1.step(a1.data());
    e2.step(a2.data());
    masked->observe(e1.obs.data(), e1.rewards.data(), e1.ended.data(), e1.truncated.data(), e1.final_obs.data(),
                    ones.data(), ones.data());
    plain->observe(e2.obs.data(), e2.rewards.data(), e2.ended.data(), e2.truncated.data(), e2.final_obs.data());
    if (t % 2 == 1) {
      masked->update();
      plain->update();
    }
  }
  CHECK(online_of(*masked) == online_of(*plain));
}
