// IQL and SEQL through the Learner interface on a small synthetic task:
// determinism, the two backends, upstream's epsilon schedule and warm-up,
// the final observation of an ended episode, save/load with the replay
// buffer, errors, no allocation per step, and that both learn.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "agents/learner.h"
#include "agents/learner_file.h"
#include "agents/learner_internal.h"
#include "agents/q_net.h"
#include "tests/agents/test_util.h"
#include "tests/counting_allocator.h"

using namespace seac::agents;
using namespace seac::agents::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// E copies of an N-agent task with random observations in [-1, 1]: agent a
// earns 1 for the action equal to the argmax of its first A features; copy
// e's episode ends every 3 + e steps, the even ends by the time limit. The
// final observation of an ended episode is its own draw (`final_obs`), the
// next episode's first is another.
struct FakeEnv {
  int E, N, D, A;
  std::mt19937 gen;
  std::vector<float> obs, final_obs, rewards;
  std::vector<std::uint8_t> ended, truncated;
  std::vector<int> steps;
  FakeEnv(int e, int n, int d, int a, unsigned seed)
      : E(e), N(n), D(d), A(a), gen(seed), obs(e * n * d), final_obs(e * n * d), rewards(e * n), ended(e),
        truncated(e), steps(e) {
    fill(obs);
  }
  void fill(std::vector<float>& v) {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (auto& x : v) x = u(gen);
  }
  int best(int e, int a) const {
    const float* o = obs.data() + (e * N + a) * D;
    int b = 0;
    for (int j = 1; j < A && j < D; ++j)
      if (o[j] > o[b]) b = j;
    return b;
  }
  void step(const int* actions) {
    for (int e = 0; e < E; ++e) {
      for (int a = 0; a < N; ++a) rewards[e * N + a] = actions[e * N + a] == best(e, a) ? 1.f : 0.f;
      ++steps[e];
      ended[e] = steps[e] % (3 + e) == 0;
      truncated[e] = ended[e] && (steps[e] / (3 + e)) % 2 == 0;
    }
    fill(final_obs);
    fill(obs);
  }
};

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

LearnerShape shape_of(const FakeEnv& env) { return {env.N, env.D, env.A, env.E}; }

// `steps` act/step/observe rounds, updating every num_steps; returns the
// actions taken (and every update's stats into `stats`).
std::vector<int> run(Learner& l, FakeEnv& env, int steps, int* in_rollout, std::vector<UpdateStats>* stats = nullptr) {
  std::vector<int> all, actions(static_cast<std::size_t>(env.E * env.N));
  const int T = l.hyperparams().num_steps;
  for (int s = 0; s < steps; ++s) {
    l.act(actions.data());
    all.insert(all.end(), actions.begin(), actions.end());
    env.step(actions.data());
    l.observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data(), env.final_obs.data());
    if (++*in_rollout == T) {
      UpdateStats st = l.update();
      if (stats) stats->push_back(st);
      *in_rollout = 0;
    }
  }
  return all;
}

struct QParams {
  std::vector<float> online, target;
};
QParams q_params_of(Learner& l) {
  QBackend& b = q_learner_backend(l);
  const std::size_t n = static_cast<std::size_t>(b.num_nets()) * b.layout().count;
  QParams p{std::vector<float>(n), std::vector<float>(n)};
  b.get_params(p.online.data(), p.target.data());
  return p;
}

}  // namespace

TEST_CASE("dqn: same seed gives identical runs, another seed differs", "[agents][dqn]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  INFO(algo_name(algo));
  FakeEnv e1(2, 2, 6, 4, 11), e2(2, 2, 6, 4, 11), e3(2, 2, 6, 4, 11);
  auto a = Learner::create(q_hp(algo), shape_of(e1), 5);
  auto b = Learner::create(q_hp(algo), shape_of(e2), 5);
  auto c = Learner::create(q_hp(algo), shape_of(e3), 6);
  for (auto* l : {a.get(), b.get(), c.get()}) l->start(e1.obs.data());
  int sa = 0, sb = 0, sc = 0;
  const auto ra = run(*a, e1, 60, &sa);
  const auto rb = run(*b, e2, 60, &sb);
  const auto rc = run(*c, e3, 60, &sc);
  CHECK(ra == rb);
  CHECK(q_params_of(*a).online == q_params_of(*b).online);
  CHECK(ra != rc);
  CHECK(q_params_of(*a).online != q_params_of(*c).online);
}

TEST_CASE("dqn: the fast backend follows the LibTorch reference through training", "[agents][dqn]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  const std::string targets = GENERATE("simple", "double", "our-double", "our-clipped");
  const bool mask = GENERATE(false, true);
  INFO(algo_name(algo) << " " << targets << " done_mask " << mask);
  FakeEnv e1(2, 2, 6, 4, 3), e2(2, 2, 6, 4, 3);
  Hyperparams hf = q_hp(algo, Backend::kFast), ht = q_hp(algo, Backend::kTorch);
  for (Hyperparams* h : {&hf, &ht}) {
    h->targets = targets;
    h->done_mask = mask;
    h->epsilon = 0;  // greedy from the start: the actions depend on the Q-values
  }
  auto f = Learner::create(hf, shape_of(e1), 9);
  auto t = Learner::create(ht, shape_of(e2), 9);
  CHECK(q_params_of(*f).online == q_params_of(*t).online);
  f->start(e1.obs.data());
  t->start(e2.obs.data());
  int sf = 0, st = 0;
  std::vector<UpdateStats> stf, stt;
  const auto af = run(*f, e1, 40, &sf, &stf);
  const auto at = run(*t, e2, 40, &st, &stt);
  CHECK(af == at);
  REQUIRE(stf.size() == stt.size());
  int optimised = 0;
  for (std::size_t u = 0; u < stf.size(); ++u) {
    REQUIRE(stf[u].optimised == stt[u].optimised);
    if (!stf[u].optimised) continue;
    ++optimised;
    for (std::size_t i = 0; i < 2; ++i) {
      CHECK_THAT(stf[u].value_loss[i], WithinRel(stt[u].value_loss[i], 1e-4f) || WithinAbs(stt[u].value_loss[i], 1e-6));
      CHECK_THAT(stf[u].seac_value_loss[i],
                 WithinRel(stt[u].seac_value_loss[i], 1e-4f) || WithinAbs(stt[u].seac_value_loss[i], 1e-6));
    }
  }
  CHECK(optimised == 18);  // 20 updates, the first 2 before 12 transitions (the warm-up) are stored
  const QParams pf = q_params_of(*f), pt = q_params_of(*t);
  for (std::size_t k = 0; k < pf.online.size(); ++k) {
    CHECK_THAT(pf.online[k], WithinAbs(pt.online[k], 2e-5));
    CHECK_THAT(pf.target[k], WithinAbs(pt.target[k], 2e-5));
  }
}

TEST_CASE("dqn: epsilon follows upstream's schedules, from the end of the warm-up", "[agents][dqn]") {
  const bool slow = GENERATE(false, true);
  INFO("epsilon_anneal_slow " << slow);
  FakeEnv env(2, 2, 6, 4, 1);
  Hyperparams hp = q_hp(Algo::kIql);
  hp.epsilon_anneal_slow = slow;
  hp.epsilon_steps = 30;
  auto l = Learner::create(hp, shape_of(env), 2);
  l->start(env.obs.data());
  int s = 0;
  run(*l, env, 6, &s);  // 12 transitions: the warm-up, epsilon untouched
  CHECK(q_learner_epsilon(*l) == 1.0);
  std::vector<int> eval(2 * 2);
  l->act_eval(env.obs.data(), 2, eval.data(), false);  // evaluation never anneals
  CHECK(q_learner_epsilon(*l) == 1.0);
  const double f = slow ? std::pow(10.0, 1.0 / 30) : std::pow(0.01, 1.0 / 30);
  double eps = 1.0, c = f;
  for (int k = 1; k <= 45; ++k) {
    run(*l, env, 1, &s);
    if (slow) {
      c *= f;
      eps = std::max(0.1 + (10.0 - c) / 10.0, 0.01);
    } else {
      eps *= f;
    }
    CHECK_THAT(q_learner_epsilon(*l), WithinRel(eps, 1e-12));
  }
  // plain: goal_epsilon after epsilon_steps calls, and on below it (upstream never clamps)
  if (!slow) CHECK(q_learner_epsilon(*l) < 0.01);
  // slow: 0.1 after epsilon_steps calls, clamped at goal_epsilon afterwards
  if (slow) CHECK(q_learner_epsilon(*l) >= 0.01);
}

TEST_CASE("dqn: warm-up acts uniformly and does not learn; then updates start", "[agents][dqn]") {
  FakeEnv env(2, 2, 6, 4, 4);
  Hyperparams hp = q_hp(Algo::kSeql);
  hp.warmup = 20;
  auto l = Learner::create(hp, shape_of(env), 2);
  l->start(env.obs.data());
  const QParams before = q_params_of(*l);
  int s = 0;
  std::vector<UpdateStats> st;
  const auto acts = run(*l, env, 8, &s, &st);  // 16 transitions per agent, 4 updates
  for (const auto& u : st) {
    CHECK_FALSE(u.optimised);
    CHECK(u.value_loss.empty());
  }
  CHECK(q_params_of(*l).online == before.online);
  std::vector<int> count(4);
  for (int a : acts) ++count[static_cast<std::size_t>(a)];
  for (int c : count) CHECK(c > 0);
  st.clear();
  run(*l, env, 2, &s, &st);  // 20 stored: the update after them learns
  REQUIRE(st.size() == 1);
  CHECK(st[0].optimised);
  CHECK(st[0].value_loss.size() == 2);
  CHECK(st[0].policy_loss.empty());
  CHECK(st[0].entropy.empty());
  CHECK(q_params_of(*l).online != before.online);
  CHECK(q_params_of(*l).target != before.target);  // the soft update moved the targets
}

TEST_CASE("dqn: SEQL learns from the other agents' transitions, IQL does not", "[agents][dqn]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  FakeEnv env(2, 2, 6, 4, 6);
  auto l = Learner::create(q_hp(algo), shape_of(env), 2);
  l->start(env.obs.data());
  int s = 0;
  std::vector<UpdateStats> st;
  run(*l, env, 30, &s, &st);
  for (const auto& u : st) {
    if (!u.optimised) continue;
    for (std::size_t i = 0; i < 2; ++i) {
      if (algo == Algo::kIql)
        CHECK(u.seac_value_loss[i] == 0.f);
      else
        CHECK(u.seac_value_loss[i] > 0.f);
      CHECK(u.value_loss[i] > 0.f);
    }
  }
}

TEST_CASE("dqn: an ended episode's next state is its final observation", "[agents][dqn]") {
  // Two runs differing only in the final observations they are given: the
  // learning differs, so those are what the transitions store.
  FakeEnv e1(2, 2, 6, 4, 7), e2(2, 2, 6, 4, 7);
  auto a = Learner::create(q_hp(Algo::kIql), shape_of(e1), 2);
  auto b = Learner::create(q_hp(Algo::kIql), shape_of(e2), 2);
  a->start(e1.obs.data());
  b->start(e2.obs.data());
  std::vector<int> actions(4);
  for (int k = 0; k < 30; ++k) {
    a->act(actions.data());
    e1.step(actions.data());
    a->observe(e1.obs.data(), e1.rewards.data(), e1.ended.data(), e1.truncated.data(), e1.final_obs.data());
    b->act(actions.data());
    e2.step(actions.data());
    b->observe(e2.obs.data(), e2.rewards.data(), e2.ended.data(), e2.truncated.data(), e2.obs.data());
    if (k % 2 == 1) {
      a->update();
      b->update();
    }
  }
  CHECK(q_params_of(*a).online != q_params_of(*b).online);
  // Without final observations an ended step is refused.
  auto c = Learner::create(q_hp(Algo::kIql), shape_of(e1), 2);
  c->start(e1.obs.data());
  std::vector<std::uint8_t> ended = {1, 0}, truncated = {0, 0};
  c->act(actions.data());
  CHECK_THROWS_WITH(c->observe(e1.obs.data(), e1.rewards.data(), ended.data(), truncated.data()),
                    Contains("final_obs"));
}

TEST_CASE("dqn: save/load with the replay buffer continues identically", "[agents][dqn]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  FakeEnv env(2, 2, 6, 4, 8);
  Hyperparams hp = q_hp(algo, backend);
  hp.buffer_capacity = 16;  // wraps around before the save
  auto a = Learner::create(hp, shape_of(env), 3);
  a->start(env.obs.data());
  int s = 0;
  run(*a, env, 23, &s);  // mid-rollout (num_steps 2)
  const std::string path = temp_path("dqn_roundtrip");
  a->save(path);
  FakeEnv env_b = env;
  int s_b = s;
  const auto ra = run(*a, env, 25, &s);
  std::vector<int> eval_a(2 * 2), eval_b(2 * 2);
  a->act_eval(env.obs.data(), 2, eval_a.data(), false);

  auto b = Learner::create(hp, shape_of(env_b), 77);  // other seed: everything comes from the file
  b->load(path);
  const auto rb = run(*b, env_b, 25, &s_b);
  b->act_eval(env_b.obs.data(), 2, eval_b.data(), false);
  CHECK(ra == rb);
  CHECK(q_params_of(*a).online == q_params_of(*b).online);
  CHECK(q_params_of(*a).target == q_params_of(*b).target);
  CHECK(q_learner_epsilon(*a) == q_learner_epsilon(*b));
  CHECK(eval_a == eval_b);
  std::remove(path.c_str());
}

TEST_CASE("dqn: bad checkpoints are refused by name and leave the learner unchanged", "[agents][dqn]") {
  FakeEnv env(2, 2, 6, 4, 1);
  auto iql = Learner::create(q_hp(Algo::kIql), shape_of(env), 1);
  iql->start(env.obs.data());
  int s = 0;
  run(*iql, env, 10, &s);
  const std::string bytes = iql->to_bytes();
  const QParams before = q_params_of(*iql);

  // another algorithm, both ways
  auto seql = Learner::create(q_hp(Algo::kSeql), shape_of(env), 1);
  CHECK_THROWS_WITH(seql->from_bytes(bytes, "x.bin"), Contains("algorithm 'iql'") && Contains("seql"));
  Hyperparams ac;
  ac.num_processes = 2;
  ac.hidden = 16;
  auto seac = Learner::create(ac, shape_of(env), 1);
  CHECK_THROWS_WITH(seac->from_bytes(bytes, "x.bin"), Contains("algorithm 'iql'") && Contains("seac"));
  CHECK_THROWS_WITH(iql->from_bytes(seac->to_bytes(), "y.bin"), Contains("algorithm 'seac'") && Contains("iql"));
  // another buffer capacity
  Hyperparams hp = q_hp(Algo::kIql);
  hp.buffer_capacity = 60;
  auto other = Learner::create(hp, shape_of(env), 1);
  CHECK_THROWS_WITH(other->from_bytes(bytes, "x.bin"), Contains("buffer_capacity 50") && Contains("60"));
  // a flipped byte in the buffer, a truncated file
  std::string bad = bytes;
  bad[bad.size() - 100] ^= 0x20;
  CHECK_THROWS_WITH(iql->from_bytes(bad, "x.bin"), Contains("checksum"));
  CHECK_THROWS(iql->from_bytes(bytes.substr(0, bytes.size() / 2), "x.bin"));
  CHECK(q_params_of(*iql).online == before.online);
  CHECK(iql->to_bytes() == bytes);
}

TEST_CASE("dqn: bad settings get one-line errors naming the value", "[agents][dqn]") {
  FakeEnv env(2, 3, 6, 4, 1);
  Hyperparams hp = q_hp(Algo::kSeql);
  hp.batch_size = 8;
  CHECK_THROWS_WITH(Learner::create(hp, shape_of(env), 1), Contains("batch_size") && Contains("divisible by 3") &&
                                                                  Contains("got 8"));
  hp.batch_size = 9;
  CHECK_NOTHROW(Learner::create(hp, shape_of(env), 1));
  FakeEnv one(2, 1, 6, 4, 1);
  Hyperparams h1 = q_hp(Algo::kIql);
  h1.targets = "our-double";
  CHECK_THROWS_WITH(Learner::create(h1, shape_of(one), 1), Contains("our-double") && Contains("1"));
  Hyperparams hc = q_hp(Algo::kIql);
  CHECK_THROWS_WITH(Learner::create(hc, LearnerShape{2, 6, 0, 2, 3}, 1), Contains("Discrete") && Contains("Box"));
  hc.epsilon_steps = 0;
  CHECK_THROWS_WITH(Learner::create(hc, shape_of(env), 1), Contains("epsilon_steps"));
  Hyperparams big = q_hp(Algo::kIql);
  big.buffer_capacity = 100'000'000;
  CHECK_THROWS_WITH(Learner::create(big, LearnerShape{4, 71, 5, 2}, 1), Contains("buffer_capacity"));
  auto l = Learner::create(q_hp(Algo::kIql), shape_of(env), 1);
  std::vector<float> f(64);
  l->start(env.obs.data());
  CHECK_THROWS_WITH(l->act(f.data()), Contains("Discrete"));
}

TEST_CASE("dqn: acting, observing and updating do not allocate", "[agents][dqn]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  const std::string targets = GENERATE("simple", "double", "our-clipped");
  INFO(algo_name(algo) << " " << targets);
  FakeEnv env(2, 2, 6, 4, 5);
  Hyperparams hp = q_hp(algo);
  hp.targets = targets;
  auto l = Learner::create(hp, shape_of(env), 1);
  l->start(env.obs.data());
  int s = 0;
  run(*l, env, 20, &s);  // past the warm-up
  std::vector<int> actions(4);
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 20; ++k) {
    l->act(actions.data());
    l->observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data(), env.final_obs.data());
    if (k % 2 == 1) (void)l->update().optimised;
  }
  g_counting = false;
  // update() returns its stats in vectors: 3 per update, nothing else
  CHECK(g_allocations == 10 * 3);
}

TEST_CASE("dqn: IQL and SEQL learn a contextual bandit", "[agents][dqn]") {
  const Algo algo = GENERATE(Algo::kIql, Algo::kSeql);
  INFO(algo_name(algo));
  FakeEnv env(2, 2, 6, 4, 12);
  Hyperparams hp = q_hp(algo);
  hp.gamma = 0;  // Q = the immediate reward
  hp.buffer_capacity = 4000;
  hp.batch_size = 32;
  hp.epsilon_steps = 1500;
  hp.num_steps = 1;
  auto l = Learner::create(hp, shape_of(env), 4);
  l->start(env.obs.data());
  int s = 0;
  run(*l, env, 2500, &s);
  // greedy on fresh observations: the best action far above chance (1/4)
  FakeEnv test(200, 2, 6, 4, 99);
  std::vector<int> actions(200 * 2);
  l->act_eval(test.obs.data(), 200, actions.data(), true);
  int right = 0;
  for (int e = 0; e < 200; ++e)
    for (int a = 0; a < 2; ++a) right += actions[static_cast<std::size_t>(e * 2 + a)] == test.best(e, a);
  CHECK(right > 0.8 * 400);
}

TEST_CASE("dqn: mutated learner files load or are refused, never crash", "[agents][dqn][fuzz]") {
  // The fuzz harness's check in miniature (tests/fuzz/learner_load_fuzz.cpp):
  // random byte changes with the word checksum fixed, so they reach every field.
  FakeEnv env(2, 2, 6, 4, 3);
  Hyperparams hp = q_hp(Algo::kSeql);
  hp.buffer_capacity = 16;
  auto l = Learner::create(hp, shape_of(env), 1);
  l->start(env.obs.data());
  int s = 0;
  run(*l, env, 11, &s);
  const std::string good = l->to_bytes();
  auto target = Learner::create(hp, shape_of(env), 2);
  std::mt19937 gen(5);
  int loaded = 0;
  for (int k = 0; k < 3000; ++k) {
    std::string bad = good;
    if (k % 10 == 0) {
      bad.resize(std::uniform_int_distribution<std::size_t>(16, good.size() - 1)(gen));
    } else {
      const int flips = 1 + static_cast<int>(gen() % 4);
      for (int f = 0; f < flips; ++f) {
        // mostly in the header and small fields, where the sizes and positions are
        const std::size_t span = gen() % 2 ? std::min<std::size_t>(600, bad.size() - 8) : bad.size() - 8;
        bad[8 + gen() % (span - 8)] = static_cast<char>(gen());
      }
    }
    const std::uint64_t h = fnv1a_words(bad.data(), bad.size() - 8);
    std::memcpy(bad.data() + bad.size() - 8, &h, 8);
    try {
      target->from_bytes(bad, "mutated.bin");
      ++loaded;
      target->from_bytes(target->to_bytes(), "resaved.bin");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find('\n') == std::string::npos);
    }
  }
  CHECK(loaded > 0);  // changes to values (parameters, observations) load
}
