// The Learner interface end to end on a small synthetic task: determinism,
// lambda 0 = IAC, SNAC sharing, save/load, errors, and that it learns.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "agents/learner.h"
#include "agents/learner_internal.h"
#include "tests/agents/test_util.h"

using namespace seac::agents;
using namespace seac::agents::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

// E copies of an N-agent task: observations are random, agent a is rewarded
// 1 for the action equal to the argmax of its first A observation features;
// copy e ends an episode every 3 + e steps, the even ends being time limits.
struct FakeEnv {
  int E, N, D, A;
  std::mt19937 gen;
  std::vector<float> obs, rewards;
  std::vector<std::uint8_t> ended, truncated;
  std::vector<int> steps;
  FakeEnv(int e, int n, int d, int a, unsigned seed)
      : E(e), N(n), D(d), A(a), gen(seed), obs(e * n * d), rewards(e * n), ended(e), truncated(e),
        steps(e) {
    fill_obs();
  }
  void fill_obs() {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (auto& x : obs) x = u(gen);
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
    fill_obs();
  }
};

Hyperparams small_hp(Algo algo, Backend backend = Backend::kFast) {
  Hyperparams hp;
  hp.algo = algo;
  hp.backend = backend;
  hp.num_processes = 3;
  hp.num_steps = 4;
  hp.hidden = 16;
  return hp;
}

LearnerShape shape_of(const FakeEnv& env) { return {env.N, env.D, env.A, env.E}; }

// Runs `steps` act/step/observe rounds (updating whenever the rollout is
// full); returns every action taken.
std::vector<int> run(Learner& l, FakeEnv& env, int steps, int* step_in_rollout,
                     std::vector<UpdateStats>* stats = nullptr) {
  std::vector<int> all, actions(env.E * env.N);
  const int T = l.hyperparams().num_steps;
  for (int s = 0; s < steps; ++s) {
    l.act(actions.data());
    all.insert(all.end(), actions.begin(), actions.end());
    env.step(actions.data());
    l.observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data());
    if (++*step_in_rollout == T) {
      UpdateStats st = l.update();
      if (stats) stats->push_back(st);
      *step_in_rollout = 0;
    }
  }
  return all;
}

}  // namespace

TEST_CASE("learner: same seed gives identical runs, another seed differs", "[agents][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  INFO(algo_name(algo));
  FakeEnv e1(3, 2, 6, 4, 11), e2(3, 2, 6, 4, 11), e3(3, 2, 6, 4, 11);
  auto a = Learner::create(small_hp(algo), shape_of(e1), 5);
  auto b = Learner::create(small_hp(algo), shape_of(e2), 5);
  auto c = Learner::create(small_hp(algo), shape_of(e3), 6);
  a->start(e1.obs.data());
  b->start(e2.obs.data());
  c->start(e3.obs.data());
  int sa = 0, sb = 0, sc = 0;
  const auto ra = run(*a, e1, 40, &sa);
  const auto rb = run(*b, e2, 40, &sb);
  const auto rc = run(*c, e3, 40, &sc);
  CHECK(ra == rb);
  CHECK(params_of(*a) == params_of(*b));
  CHECK(ra != rc);
  CHECK(params_of(*a) != params_of(*c));
}

TEST_CASE("learner: SEAC with lambda 0 equals IAC", "[agents][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(backend));
  FakeEnv e1(3, 3, 6, 4, 2), e2(3, 3, 6, 4, 2);
  Hyperparams hs = small_hp(Algo::kSeac, backend);
  hs.seac_coef = 0;
  auto seac = Learner::create(hs, shape_of(e1), 9);
  auto iac = Learner::create(small_hp(Algo::kIac, backend), shape_of(e2), 9);
  CHECK(params_of(*seac) == params_of(*iac));
  seac->start(e1.obs.data());
  iac->start(e2.obs.data());
  int s1 = 0, s2 = 0;
  std::vector<UpdateStats> st1, st2;
  CHECK(run(*seac, e1, 8, &s1, &st1) == run(*iac, e2, 8, &s2, &st2));
  const auto p1 = params_of(*seac), p2 = params_of(*iac);
  REQUIRE(p1.size() == p2.size());
  for (std::size_t i = 0; i < p1.size(); ++i) CHECK_THAT(p1[i], WithinAbs(p2[i], 1e-6));
  // Same own losses; SEAC still reports the (unweighted) other-agent terms.
  CHECK_THAT(st1[1].policy_loss[2], WithinAbs(st2[1].policy_loss[2], 1e-6));
  CHECK(st1[1].seac_value_loss[0] > 0.f);
  CHECK(st2[1].seac_value_loss[0] == 0.f);
  CHECK(st2[1].importance_weight_mean == 0.f);
  // And with lambda 1 SEAC moves differently.
  FakeEnv e3(3, 3, 6, 4, 2);
  auto seac1 = Learner::create(small_hp(Algo::kSeac, backend), shape_of(e3), 9);
  seac1->start(e3.obs.data());
  int s3 = 0;
  run(*seac1, e3, 8, &s3);
  CHECK(params_of(*seac1) != p2);
}

TEST_CASE("learner: SNAC shares one network", "[agents][learner]") {
  FakeEnv env(3, 3, 6, 4, 4);
  auto l = Learner::create(small_hp(Algo::kSnac), shape_of(env), 1);
  REQUIRE(learner_backend(*l).num_nets() == 1);
  l->start(env.obs.data());
  int s = 0;
  std::vector<UpdateStats> stats;
  run(*l, env, 12, &s, &stats);
  CHECK(stats.back().grad_norm[0] == stats.back().grad_norm[2]);
  // Every agent acts with the same network: identical observations for all
  // agents give identical greedy actions.
  std::vector<float> obs(50 * 3 * 6);
  std::mt19937 gen(3);
  std::normal_distribution<float> nd;
  for (int r = 0; r < 50; ++r)
    for (int j = 0; j < 6; ++j) {
      const float x = 30.f * nd(gen);
      for (int a = 0; a < 3; ++a) obs[(r * 3 + a) * 6 + j] = x;
    }
  std::vector<int> act(50 * 3);
  l->act_eval(obs.data(), 50, act.data(), true);
  for (int r = 0; r < 50; ++r) {
    CHECK(act[r * 3] == act[r * 3 + 1]);
    CHECK(act[r * 3] == act[r * 3 + 2]);
  }
  // SEAC on the same data keeps one network per agent.
  auto seac = Learner::create(small_hp(Algo::kSeac), shape_of(env), 1);
  CHECK(learner_backend(*seac).num_nets() == 3);
}

TEST_CASE("learner: save/load mid-rollout continues identically", "[agents][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kSnac);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  FakeEnv env(3, 2, 6, 4, 8);
  Hyperparams hp = small_hp(algo, backend);
  hp.use_gae = true;
  auto a = Learner::create(hp, shape_of(env), 3);
  a->start(env.obs.data());
  int s = 0;
  run(*a, env, 14, &s);  // 3 updates and 2 steps into the fourth rollout
  const std::string path = temp_path("roundtrip");
  a->save(path);
  FakeEnv env_b = env;
  int s_b = s;
  const auto ra = run(*a, env, 13, &s);
  std::vector<int> eval_a(10 * 2), eval_b(10 * 2);
  a->act_eval(env.obs.data(), 3, eval_a.data(), false);

  auto b = Learner::create(hp, shape_of(env_b), 77);  // other seed: everything comes from the file
  b->load(path);
  const auto rb = run(*b, env_b, 13, &s_b);
  b->act_eval(env_b.obs.data(), 3, eval_b.data(), false);
  CHECK(ra == rb);
  CHECK(params_of(*a) == params_of(*b));
  CHECK(eval_a == eval_b);
  std::remove(path.c_str());
}

TEST_CASE("learner: a fast checkpoint loads into the LibTorch reference", "[agents][learner]") {
  FakeEnv env(3, 2, 6, 4, 8);
  auto a = Learner::create(small_hp(Algo::kSeac, Backend::kFast), shape_of(env), 3);
  a->start(env.obs.data());
  int s = 0;
  run(*a, env, 8, &s);
  const std::string path = temp_path("cross");
  a->save(path);
  auto b = Learner::create(small_hp(Algo::kSeac, Backend::kTorch), shape_of(env), 4);
  b->load(path);
  CHECK(params_of(*a) == params_of(*b));
  FakeEnv env_b = env;
  int s_b = s;
  run(*a, env, 4, &s);
  run(*b, env_b, 4, &s_b);
  const auto pa = params_of(*a), pb = params_of(*b);
  for (std::size_t i = 0; i < pa.size(); ++i) CHECK_THAT(pa[i], WithinAbs(pb[i], 1e-5));
  std::remove(path.c_str());
}

TEST_CASE("learner: bad checkpoints are refused and leave the learner unchanged",
          "[agents][learner]") {
  FakeEnv env2(3, 2, 6, 4, 1);
  auto two = Learner::create(small_hp(Algo::kSeac), shape_of(env2), 1);
  const std::string path = temp_path("two_agents");
  two->save(path);

  FakeEnv env3(3, 3, 6, 4, 1);
  auto three = Learner::create(small_hp(Algo::kSeac), shape_of(env3), 2);
  const auto before = params_of(*three);
  CHECK_THROWS_WITH(three->load(path), Contains("agent count 2") && Contains("3"));
  CHECK(params_of(*three) == before);

  auto iac = Learner::create(small_hp(Algo::kIac), shape_of(env2), 2);
  CHECK_THROWS_WITH(iac->load(path), Contains("algorithm 'seac'"));
  Hyperparams wide = small_hp(Algo::kSeac);
  wide.hidden = 32;
  auto big = Learner::create(wide, shape_of(env2), 2);
  CHECK_THROWS_WITH(big->load(path), Contains("hidden size"));

  // Corrupt one byte in the middle.
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  bytes[bytes.size() / 2] ^= 0x5a;
  const std::string bad = temp_path("corrupt");
  {
    std::ofstream f(bad, std::ios::binary);
    f << bytes;
  }
  auto other = Learner::create(small_hp(Algo::kSeac), shape_of(env2), 5);
  const auto other_before = params_of(*other);
  CHECK_THROWS_WITH(other->load(bad), Contains("checksum"));
  CHECK_THROWS_WITH(other->load(temp_path("missing")), Contains("cannot open"));
  {
    std::ofstream f(bad, std::ios::binary);
    f << "SEACLRN1";
  }
  CHECK_THROWS_WITH(other->load(bad), Contains(bad));
  CHECK(params_of(*other) == other_before);
  std::remove(path.c_str());
  std::remove(bad.c_str());
}

TEST_CASE("learner: non-finite loss throws naming the agent", "[agents][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  FakeEnv env(3, 2, 6, 4, 1);
  auto l = Learner::create(small_hp(Algo::kIac, backend), shape_of(env), 1);
  l->start(env.obs.data());
  std::vector<int> act(6);
  const auto before = params_of(*l);
  for (int t = 0; t < 4; ++t) {
    l->act(act.data());
    env.step(act.data());
    if (t == 2) env.rewards[1] = std::numeric_limits<float>::infinity();  // env 0, agent 1
    l->observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data());
  }
  CHECK_THROWS_WITH(l->update(), Contains("agent 1"));
  CHECK(params_of(*l) == before);
}

TEST_CASE("learner: own-critic targets (paper variant)", "[agents][learner]") {
  FakeEnv e1(3, 3, 6, 4, 6), e2(3, 3, 6, 4, 6), e3(3, 3, 6, 4, 6), e4(3, 3, 6, 4, 6);
  Hyperparams own = small_hp(Algo::kSeac);
  own.seac_own_critic_targets = true;
  auto a = Learner::create(small_hp(Algo::kSeac), shape_of(e1), 4);
  auto b = Learner::create(own, shape_of(e2), 4);
  // Distinct critics: the targets of the other agents' samples differ.
  a->start(e1.obs.data());
  b->start(e2.obs.data());
  int s1 = 0, s2 = 0;
  run(*a, e1, 4, &s1);
  run(*b, e2, 4, &s2);
  CHECK(params_of(*a) != params_of(*b));
  // With every agent holding the same network V_i = V_k, both variants agree.
  auto c = Learner::create(small_hp(Algo::kSeac), shape_of(e3), 4);
  auto d = Learner::create(own, shape_of(e4), 4);
  for (Learner* l : {c.get(), d.get()}) {
    auto p = params_of(*l);
    const int count = learner_backend(*l).layout().count;
    for (int n = 1; n < 3; ++n) std::copy(p.begin(), p.begin() + count, p.begin() + n * count);
    learner_backend(*l).set_params(p.data());
  }
  c->start(e3.obs.data());
  d->start(e4.obs.data());
  int s3 = 0, s4 = 0;
  run(*c, e3, 4, &s3);
  run(*d, e4, 4, &s4);
  const auto pc = params_of(*c), pd = params_of(*d);
  for (std::size_t i = 0; i < pc.size(); ++i) CHECK_THAT(pc[i], WithinAbs(pd[i], 1e-6));
}

TEST_CASE("learner: misuse and bad construction give clear errors", "[agents][learner]") {
  FakeEnv env(3, 2, 6, 4, 1);
  auto l = Learner::create(small_hp(Algo::kSeac), shape_of(env), 1);
  std::vector<int> act(6);
  CHECK_THROWS_WITH(l->act(act.data()), Contains("start"));
  l->start(env.obs.data());
  CHECK_THROWS_WITH(l->observe(env.obs.data(), env.rewards.data(), env.ended.data(),
                               env.truncated.data()),
                    Contains("act"));
  l->act(act.data());
  l->observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data());
  CHECK_THROWS_WITH(l->update(), Contains("1 of 4"));
  Hyperparams hp = small_hp(Algo::kSeac);
  hp.lr = -1;
  CHECK_THROWS_WITH(Learner::create(hp, shape_of(env), 1), Contains("lr"));
  LearnerShape sh = shape_of(env);
  sh.num_envs = 4;
  CHECK_THROWS_WITH(Learner::create(small_hp(Algo::kSeac), sh, 1), Contains("num_processes"));
  sh = shape_of(env);
  sh.num_actions = 0;
  CHECK_THROWS_WITH(Learner::create(small_hp(Algo::kSeac), sh, 1), Contains("num_actions"));
}

TEST_CASE("learner: every algorithm learns a contextual bandit", "[agents][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  INFO(algo_name(algo));
  FakeEnv env(4, 2, 4, 4, 21);
  Hyperparams hp = small_hp(algo);
  hp.num_processes = 4;
  hp.num_steps = 5;
  hp.lr = 3e-3;
  auto l = Learner::create(hp, shape_of(env), 2);
  l->start(env.obs.data());
  int s = 0;
  run(*l, env, 3000, &s);
  // Greedy accuracy on fresh contexts.
  FakeEnv test(200, 2, 4, 4, 99);
  std::vector<int> act(200 * 2);
  l->act_eval(test.obs.data(), 200, act.data(), true);
  int right = 0;
  for (int e = 0; e < 200; ++e)
    for (int a = 0; a < 2; ++a) right += act[e * 2 + a] == test.best(e, a);
  CHECK(right > 0.85 * 400);
}

// Fuzz finding (tests/fuzz/checkpoint_fuzz.cpp): a trainer.json with valid but
// huge num_processes x num_steps made Learner::create allocate gigabytes.
TEST_CASE("learner: absurd rollout or network sizes are refused before allocating", "[agents][learner][fuzz]") {
  Hyperparams hp;
  hp.num_processes = 1024;
  hp.num_steps = 10000;
  CHECK_THROWS_WITH(Learner::create(hp, LearnerShape{2, 9, 6, 1024}, 1),
                    Contains("rollout storage") && Contains("10000 steps") && Contains("1024 envs"));
  hp = Hyperparams{};
  hp.hidden = 4096;
  CHECK_THROWS_WITH(Learner::create(hp, LearnerShape{8, 9, 6, 4}, 1), Contains("too many parameters"));
  hp.hidden = 64;
  CHECK_NOTHROW(Learner::create(hp, LearnerShape{8, 9, 6, 4}, 1));
}

// Found by fuzzing (learner_load): the stored algorithm name is quoted in the
// error, so a name with a line break made the error two lines.
TEST_CASE("learner: a checkpoint's bytes quoted in an error stay one line", "[agents][learner][fuzz]") {
  FakeEnv env(3, 2, 6, 4, 1);
  auto l = Learner::create(small_hp(Algo::kSeac), shape_of(env), 1);
  std::string bytes = l->to_bytes();
  const auto at = bytes.find("seac");
  REQUIRE(at != std::string::npos);
  bytes[at + 2] = '\n';
  std::uint64_t h = 0xcbf29ce484222325ULL;  // the file's FNV-1a checksum, fixed
  for (std::size_t i = 0; i + 8 < bytes.size(); ++i) {
    h ^= static_cast<unsigned char>(bytes[i]);
    h *= 0x100000001b3ULL;
  }
  std::memcpy(&bytes[bytes.size() - 8], &h, 8);
  try {
    l->from_bytes(bytes, "x/learner.bin");
    FAIL("loaded");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    CHECK(what.find('\n') == std::string::npos);
    CHECK_THAT(what, Contains("algorithm 'se\\nc'") && Contains("x/learner.bin"));
  }
}

TEST_CASE("learner: reward_scale is learning from scaled rewards", "[agents][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(backend));
  // scale 0.25 on rewards r, scale 1 on rewards 0.25 r, scale 1 on r.
  FakeEnv e1(3, 3, 6, 4, 2), e2(3, 3, 6, 4, 2), e3(3, 3, 6, 4, 2);
  Hyperparams scaled = small_hp(Algo::kSeac, backend);
  scaled.reward_scale = 0.25;
  auto a = Learner::create(scaled, shape_of(e1), 9);
  auto b = Learner::create(small_hp(Algo::kSeac, backend), shape_of(e2), 9);
  auto c = Learner::create(small_hp(Algo::kSeac, backend), shape_of(e3), 9);
  a->start(e1.obs.data());
  b->start(e2.obs.data());
  c->start(e3.obs.data());
  std::vector<int> actions(3 * 3);
  for (int s = 1; s <= 8; ++s) {
    a->act(actions.data());
    e1.step(actions.data());
    a->observe(e1.obs.data(), e1.rewards.data(), e1.ended.data(), e1.truncated.data());
    b->act(actions.data());
    e2.step(actions.data());
    for (float& r : e2.rewards) r *= 0.25f;
    b->observe(e2.obs.data(), e2.rewards.data(), e2.ended.data(), e2.truncated.data());
    c->act(actions.data());
    e3.step(actions.data());
    c->observe(e3.obs.data(), e3.rewards.data(), e3.ended.data(), e3.truncated.data());
    if (s % 4 == 0) {
      a->update();
      b->update();
      c->update();
    }
  }
  CHECK(params_of(*a) == params_of(*b));
  CHECK(params_of(*a) != params_of(*c));
  CHECK(Hyperparams{}.reward_scale == 1.0);
  Hyperparams bad;
  bad.reward_scale = 0;
  CHECK_THROWS_WITH(bad.validate(), Contains("reward_scale"));
}
