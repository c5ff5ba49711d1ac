// Available-action masks in SEAC / IAC / SNAC (agents/action_mask.h,
// learner.cpp, both backends): the masked Categorical's log-probabilities,
// entropy and gradients against a hand computation, SEAC's importance weight
// under the mask stored with the other agent's sample, the fast backend
// against the LibTorch reference, and the learner: no unavailable action
// is ever sampled or taken greedily, sampling follows the masked softmax,
// all-ones masks change nothing, save/load, errors.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "agents/action_mask.h"
#include "agents/learner.h"
#include "agents/learner_file.h"
#include "agents/learner_internal.h"
#include "agents/net.h"
#include "tests/agents/masked_env.h"
#include "tests/agents/test_util.h"

using namespace seac::agents;
using namespace seac::agents::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// log softmax over the available entries of one row, in double; -inf where unavailable.
std::vector<double> masked_log_softmax(const float* z, const std::uint8_t* m, int A) {
  double mx = -INFINITY;
  for (int j = 0; j < A; ++j)
    if (m[j]) mx = std::max(mx, static_cast<double>(z[j]));
  double sum = 0;
  for (int j = 0; j < A; ++j)
    if (m[j]) sum += std::exp(z[j] - mx);
  std::vector<double> lp(static_cast<std::size_t>(A), -INFINITY);
  for (int j = 0; j < A; ++j)
    if (m[j]) lp[static_cast<std::size_t>(j)] = z[j] - mx - std::log(sum);
  return lp;
}

double entropy_of(const std::vector<double>& lp) {
  double h = 0;
  for (double l : lp)
    if (std::isfinite(l)) h -= std::exp(l) * l;
  return h;
}

// Random parameters for `nets` networks with a policy head large enough
// that the policies are far from uniform.
std::vector<float> random_params(const ParamLayout& L, int nets, std::uint64_t seed) {
  std::vector<float> params(static_cast<std::size_t>(nets) * L.count);
  LearnerRng rng(seed);
  for (int n = 0; n < nets; ++n) init_params(L, rng, params.data() + static_cast<long>(n) * L.count);
  for (int n = 0; n < nets; ++n)
    for (int i = 0; i < L.shape.actions * L.shape.hidden; ++i) params[n * L.count + L.wp + i] *= 80.f;
  return params;
}

// A random batch of N agents x B samples with random masks (at least one
// available action per row, column A - 1 never available when `never_last`)
// and actions among the available ones.
struct MaskedBatch {
  int N, B, D, A;
  std::vector<float> obs, old_logp, returns;
  std::vector<int> actions;
  std::vector<std::uint8_t> masks;
  MaskedBatch(int n, int b, int d, int a, int nets, unsigned seed, bool never_last = false)
      : N(n), B(b), D(d), A(a), obs(static_cast<std::size_t>(n) * b * d), old_logp(static_cast<std::size_t>(n) * b),
        returns(static_cast<std::size_t>(nets) * n * b), actions(static_cast<std::size_t>(n) * b),
        masks(static_cast<std::size_t>(n) * b * a) {
    std::mt19937 gen(seed);
    std::normal_distribution<float> normal;
    for (auto& x : obs) x = normal(gen);
    for (auto& x : returns) x = normal(gen);
    const int usable = never_last ? a - 1 : a;
    for (int r = 0; r < n * b; ++r) {
      std::uint8_t* m = masks.data() + static_cast<long>(r) * a;
      int count = 0;
      for (int j = 0; j < a; ++j) count += m[j] = j < usable && (gen() & 1u) ? 1 : 0;
      if (count == 0) m[gen() % static_cast<unsigned>(usable)] = 1, count = 1;
      actions[static_cast<std::size_t>(r)] = kth_available(m, a, static_cast<int>(gen() % static_cast<unsigned>(count)));
      old_logp[static_cast<std::size_t>(r)] = std::log(0.05f + 0.9f * static_cast<float>(gen() % 100) / 100.f);
    }
  }
  UpdateBatch batch(Algo algo) const {
    UpdateBatch b;
    b.algo = algo;
    b.num_agents = N;
    b.batch = B;
    b.obs = obs.data();
    b.actions = actions.data();
    b.old_logp = old_logp.data();
    b.returns = returns.data();
    b.masks = masks.data();
    b.max_grad_norm = 0.5f;
    return b;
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

LearnerShape masked_shape(const MaskedFakeEnv& env) {
  LearnerShape s{env.N, env.D, env.A, env.E};
  s.action_masks = true;
  return s;
}

// `steps` act/step/observe rounds with the env's masks, updating whenever
// the rollout is full; returns every action taken.
std::vector<int> run(Learner& l, MaskedFakeEnv& env, int steps, int* in_rollout,
                     std::vector<UpdateStats>* stats = nullptr) {
  std::vector<int> all, actions(static_cast<std::size_t>(env.E * env.N));
  const int T = l.hyperparams().num_steps;
  for (int s = 0; s < steps; ++s) {
    l.act(actions.data());
    all.insert(all.end(), actions.begin(), actions.end());
    env.step(actions.data());
    l.observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data(), env.final_obs.data(),
              env.mask.data(), env.final_mask.data());
    if (++*in_rollout == T) {
      UpdateStats st = l.update();
      if (stats) stats->push_back(st);
      *in_rollout = 0;
    }
  }
  return all;
}

}  // namespace

TEST_CASE("masks: mask helpers count, index and argmax over the available entries", "[agents][mask]") {
  const std::uint8_t m[5] = {0, 1, 0, 1, 1};
  CHECK(count_available(m, 5) == 3);
  CHECK(count_available(nullptr, 5) == 5);
  CHECK(kth_available(m, 5, 0) == 1);
  CHECK(kth_available(m, 5, 1) == 3);
  CHECK(kth_available(m, 5, 2) == 4);
  CHECK(kth_available(nullptr, 5, 2) == 2);
  const float v[5] = {9, 1, 7, 5, 5};
  CHECK(masked_argmax(v, m, 5) == 3);  // the first of equal available maxima; 9 and 7 are unavailable
  CHECK(masked_argmax(v, nullptr, 5) == 0);
  const std::uint8_t good[4] = {1, 0, 0, 1}, zero[4] = {1, 0, 0, 0}, bad[4] = {0, 2, 0, 0};
  CHECK_NOTHROW(check_mask_rows(good, 2, 2, 1, "t"));
  CHECK_THROWS_WITH(check_mask_rows(zero, 2, 2, 2, "t"), Contains("env 0, agent 1 has no available action"));
  CHECK_THROWS_WITH(check_mask_rows(bad, 2, 2, 1, "t"), Contains("byte 2") && Contains("not 0 or 1"));
}

TEST_CASE("masks: log-probabilities, entropy and gradients are the masked softmax's (both backends)",
          "[agents][mask][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(which));
  // IAC, one agent, B = 6 samples over 5 actions; action 4 is never available.
  const int N = 1, B = 6, D = 3, A = 5;
  const NetShape shape{D, 8, A};
  auto net = make(which, 1, shape, B);
  const ParamLayout& L = net->layout();
  const auto params = random_params(L, 1, 5);
  net->set_params(params.data());
  MaskedBatch mb(N, B, D, A, 1, 9, /*never_last=*/true);
  UpdateBatch b = mb.batch(Algo::kIac);
  b.entropy_coef = 0.01f;
  b.value_coef = 0.5f;

  std::vector<float> z(static_cast<std::size_t>(B) * A), v(B);
  net->forward(0, mb.obs.data(), B, z.data(), v.data());
  double pol = 0, ent = 0, val = 0;
  bool some_row_differs = false;
  for (int s = 0; s < B; ++s) {
    const auto lp = masked_log_softmax(z.data() + s * A, mb.masks.data() + s * A, A);
    const double adv = mb.returns[s] - v[s];
    pol += -adv * lp[static_cast<std::size_t>(mb.actions[s])];
    ent += entropy_of(lp);
    val += adv * adv;
    // The mask matters: the plain softmax's log-probability is another number.
    const std::vector<std::uint8_t> ones(A, 1);
    const auto plain = masked_log_softmax(z.data() + s * A, ones.data(), A);
    if (std::fabs(plain[static_cast<std::size_t>(mb.actions[s])] - lp[static_cast<std::size_t>(mb.actions[s])]) > 0.05)
      some_row_differs = true;
  }
  REQUIRE(some_row_differs);
  std::vector<float> grad(static_cast<std::size_t>(L.count));
  float loss = 0;
  UpdateStats st = empty_stats(N);
  net->loss_and_grad(b, st, grad.data(), &loss);
  CHECK_THAT(st.policy_loss[0], WithinAbs(pol / B, 1e-5));
  CHECK_THAT(st.entropy[0], WithinAbs(ent / B, 1e-5));
  CHECK_THAT(st.value_loss[0], WithinAbs(val / B, 1e-4));
  CHECK(std::isfinite(loss));
  for (float g : grad) REQUIRE(std::isfinite(g));
  // Action 4 is out of every row's softmax: its logit (head row 4 and bias 4) gets no gradient.
  CHECK(grad[static_cast<std::size_t>(L.bp + 4)] == 0.f);
  for (int h = 0; h < shape.hidden; ++h) CHECK(grad[static_cast<std::size_t>(L.wp + 4 * shape.hidden + h)] == 0.f);
  CHECK(grad[static_cast<std::size_t>(L.bp + 0)] != 0.f);
}

TEST_CASE("masks: SEAC's importance weight is agent i's masked policy on agent k's observation and mask",
          "[agents][mask][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(which));
  // Two agents, one sample each, 4 actions. Agent 1 acted with action 1
  // under mask m1 = {1, 1, 0, 0}; agent 0's own mask of that step is
  // m0 = {0, 1, 1, 1}. Network 0's weight on agent 1's sample must
  // renormalise over m1 (agent 1's state), not over m0.
  const int N = 2, B = 1, D = 3, A = 4;
  const NetShape shape{D, 8, A};
  auto nets = make(which, 2, shape, N * B);
  const ParamLayout& L = nets->layout();
  const auto params = random_params(L, 2, 17);
  nets->set_params(params.data());
  const std::vector<float> obs = {0.3f, -1.2f, 0.8f, /* agent 1 */ -0.5f, 0.9f, 1.4f};
  const std::vector<int> actions = {2, 1};
  const std::vector<std::uint8_t> masks = {0, 1, 1, 1, /* agent 1 */ 1, 1, 0, 0};
  const std::vector<float> old_logp = {std::log(0.3f), std::log(0.6f)};
  const std::vector<float> returns = {0.5f, -0.25f};
  UpdateBatch b;
  b.algo = Algo::kSeac;
  b.num_agents = N;
  b.batch = B;
  b.obs = obs.data();
  b.actions = actions.data();
  b.old_logp = old_logp.data();
  b.returns = returns.data();
  b.masks = masks.data();

  auto logits = [&](int net, int agent) {
    std::vector<float> z(A), v(1);
    nets->forward(net, obs.data() + agent * D, 1, z.data(), v.data());
    return z;
  };
  auto weight = [&](int i, int k, const std::uint8_t* m) {
    const auto z = logits(i, k);
    const auto lp = masked_log_softmax(z.data(), m, A);
    return std::exp(lp[static_cast<std::size_t>(actions[k])]) / (std::exp(static_cast<double>(old_logp[k])) + 1e-7);
  };
  const double w01 = weight(0, 1, masks.data() + A);  // network 0 on agent 1's sample, agent 1's mask
  const double w10 = weight(1, 0, masks.data());      // network 1 on agent 0's sample, agent 0's mask
  const double w01_wrong = weight(0, 1, masks.data());  // ... with agent 0's own mask instead
  const std::vector<std::uint8_t> ones(A, 1);
  const double w01_unmasked = weight(0, 1, ones.data());
  REQUIRE(std::fabs(w01 - w01_wrong) > 0.05 * w01);
  REQUIRE(std::fabs(w01 - w01_unmasked) > 0.05 * w01);

  std::vector<float> grad(static_cast<std::size_t>(2) * L.count), losses(2);
  UpdateStats st = empty_stats(N);
  nets->loss_and_grad(b, st, grad.data(), losses.data());
  CHECK_THAT(st.importance_weight_min, WithinRel(std::min(w01, w10), 1e-5));
  CHECK_THAT(st.importance_weight_max, WithinRel(std::max(w01, w10), 1e-5));
  CHECK_THAT(st.importance_weight_mean, WithinRel((w01 + w10) / 2, 1e-5));
  // The weighted SEAC policy term of network 0: -w01 * log pi_0(a_1|o_1, m1) * adv.
  {
    const auto z = logits(0, 1);
    const auto lp = masked_log_softmax(z.data(), masks.data() + A, A);
    std::vector<float> zz(A), v(1);
    nets->forward(0, obs.data() + D, 1, zz.data(), v.data());
    const double adv = returns[1] - v[0];
    CHECK_THAT(st.seac_policy_loss[0], WithinAbs(-w01 * lp[1] * adv, 1e-5));
    CHECK_THAT(st.seac_value_loss[0], WithinAbs(w01 * adv * adv, 1e-5));
  }
}

TEST_CASE("masks: fast backend equals the LibTorch reference on random masked batches", "[agents][mask][loss]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  const bool per_net = GENERATE(false, true);
  if (per_net && algo != Algo::kSeac) return;
  INFO("algo " << algo_name(algo) << " per-net returns " << per_net);
  const int N = 3, B = 10;
  const NetShape shape{7, 16, 6};
  const int nets = algo == Algo::kSnac ? 1 : N;
  auto fast = make(Backend::kFast, nets, shape, N * B);
  auto ref = make(Backend::kTorch, nets, shape, N * B);
  const auto params = random_params(fast->layout(), nets, 42);
  fast->set_params(params.data());
  ref->set_params(params.data());
  MaskedBatch mb(N, B, shape.obs, shape.actions, nets, 7);
  UpdateBatch b = mb.batch(algo);
  b.per_net_returns = per_net;

  std::vector<float> gf(params.size()), gr(params.size()), lf(nets), lr(nets);
  UpdateStats sf = empty_stats(N), sr = empty_stats(N);
  fast->loss_and_grad(b, sf, gf.data(), lf.data());
  ref->loss_and_grad(b, sr, gr.data(), lr.data());
  for (int n = 0; n < nets; ++n) CHECK_THAT(lf[n], WithinRel(lr[n], 1e-5f));
  double max_g = 0;
  for (float g : gr) max_g = std::max(max_g, static_cast<double>(std::fabs(g)));
  REQUIRE(max_g > 1e-3);
  for (std::size_t i = 0; i < gf.size(); ++i) {
    INFO("index " << i);
    REQUIRE(std::isfinite(gr[i]));
    CHECK_THAT(gf[i], WithinAbs(gr[i], 2e-5 * max_g));
  }
  for (int k = 0; k < N; ++k) {
    CHECK_THAT(sf.policy_loss[k], WithinAbs(sr.policy_loss[k], 1e-5));
    CHECK_THAT(sf.value_loss[k], WithinAbs(sr.value_loss[k], 1e-5));
    CHECK_THAT(sf.entropy[k], WithinAbs(sr.entropy[k], 1e-5));
    CHECK_THAT(sf.seac_policy_loss[k], WithinAbs(sr.seac_policy_loss[k], 1e-5));
    CHECK_THAT(sf.seac_value_loss[k], WithinAbs(sr.seac_value_loss[k], 1e-5));
  }
  CHECK_THAT(sf.importance_weight_mean, WithinAbs(sr.importance_weight_mean, 1e-5));
  CHECK_THAT(sf.importance_weight_max, WithinRel(sr.importance_weight_max, 1e-5f));
  // The masks change the losses (the unmasked batch is another batch).
  {
    UpdateBatch plain = b;
    plain.masks = nullptr;
    std::vector<float> gp(params.size()), lp(nets);
    UpdateStats sp = empty_stats(N);
    fast->loss_and_grad(plain, sp, gp.data(), lp.data());
    CHECK(std::fabs(sp.entropy[0] - sf.entropy[0]) > 1e-3);
  }
  for (int step = 0; step < 3; ++step) {
    fast->update(b, sf);
    ref->update(b, sr);
    for (int k = 0; k < N; ++k) CHECK_THAT(sf.grad_norm[k], WithinRel(sr.grad_norm[k], 1e-4f));
  }
  check_same_params_and_adam(*fast, *ref, max_g, 3);
}

TEST_CASE("masks: an all-ones mask is the plain softmax, bit for bit (fast backend)", "[agents][mask][loss]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  INFO(algo_name(algo));
  const int N = 2, B = 8;
  const NetShape shape{5, 16, 4};
  const int nets = algo == Algo::kSnac ? 1 : N;
  auto fast = make(Backend::kFast, nets, shape, N * B);
  const auto params = random_params(fast->layout(), nets, 3);
  fast->set_params(params.data());
  MaskedBatch mb(N, B, shape.obs, shape.actions, nets, 11);
  std::fill(mb.masks.begin(), mb.masks.end(), 1);
  UpdateBatch masked = mb.batch(algo), plain = masked;
  plain.masks = nullptr;
  std::vector<float> g1(params.size()), g2(params.size()), l1(nets), l2(nets);
  UpdateStats s1 = empty_stats(N), s2 = empty_stats(N);
  fast->loss_and_grad(masked, s1, g1.data(), l1.data());
  fast->loss_and_grad(plain, s2, g2.data(), l2.data());
  CHECK(g1 == g2);
  CHECK(l1 == l2);
  CHECK(s1.entropy == s2.entropy);
  CHECK(s1.importance_weight_mean == s2.importance_weight_mean);
}

TEST_CASE("masks: learners never sample or pick an unavailable action", "[agents][mask][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  MaskedFakeEnv env(3, 2, 6, 5, 13);
  auto l = Learner::create(small_hp(algo, backend), masked_shape(env), 4);
  // Sharpen the policies so that unavailable actions would often be the likeliest.
  {
    NetBackend& nb = learner_backend(*l);
    auto p = random_params(nb.layout(), nb.num_nets(), 8);
    nb.set_params(p.data());
  }
  l->start(env.obs.data(), env.mask.data());
  int s = 0;
  std::vector<UpdateStats> stats;
  run(*l, env, 400, &s, &stats);  // 2400 draws, 100 updates
  CHECK(env.actions_seen == 2400);
  CHECK(env.violations == 0);
  for (const auto& st : stats)
    for (float e : st.entropy) REQUIRE(std::isfinite(e));

  // Evaluation: sampled and greedy, many rows.
  MaskedFakeEnv many(500, 2, 6, 5, 99);
  std::vector<int> actions(static_cast<std::size_t>(500 * 2));
  l->seed_eval(1);
  for (const bool greedy : {false, true}) {
    l->act_eval(many.obs.data(), 500, actions.data(), greedy, many.mask.data());
    many.step(actions.data());  // counts the violations, then draws the next states
  }
  CHECK(many.violations == 0);
  // Greedy is the best available logit.
  std::vector<float> head(static_cast<std::size_t>(500 * 2 * 5)), values(500 * 2);
  l->forward_eval(many.obs.data(), 500, head.data(), values.data());
  l->act_eval(many.obs.data(), 500, actions.data(), true, many.mask.data());
  int differs_from_unmasked = 0;
  for (int r = 0; r < 500 * 2; ++r) {
    const float* z = head.data() + r * 5;
    CHECK(actions[static_cast<std::size_t>(r)] == masked_argmax(z, many.mask.data() + r * 5, 5));
    differs_from_unmasked += actions[static_cast<std::size_t>(r)] != masked_argmax(z, nullptr, 5);
  }
  CHECK(differs_from_unmasked > 100);
}

TEST_CASE("masks: sampled actions follow the softmax over the available actions", "[agents][mask][learner]") {
  // One observation and mask repeated on many rows: the frequencies of the
  // sampled actions are the masked softmax of the policy's logits.
  const int rows = 40000, A = 5;
  LearnerShape shape{1, 3, A, 3};
  shape.action_masks = true;
  auto l = Learner::create(small_hp(Algo::kIac), shape, 2);
  {
    NetBackend& nb = learner_backend(*l);
    auto p = random_params(nb.layout(), 1, 21);
    for (int j = 0; j < 16 * A; ++j) p[static_cast<std::size_t>(nb.layout().wp + j)] *= 0.02f;  // moderate logits
    nb.set_params(p.data());
  }
  const std::vector<float> one = {0.4f, -0.7f, 1.1f};
  const std::vector<std::uint8_t> m = {1, 0, 1, 1, 0};
  std::vector<float> obs(static_cast<std::size_t>(rows) * 3);
  std::vector<std::uint8_t> masks(static_cast<std::size_t>(rows) * A);
  for (int r = 0; r < rows; ++r) {
    std::copy(one.begin(), one.end(), obs.begin() + r * 3);
    std::copy(m.begin(), m.end(), masks.begin() + r * A);
  }
  std::vector<float> z(A), v(1);
  l->forward_eval(one.data(), 1, z.data(), v.data());
  const auto lp = masked_log_softmax(z.data(), m.data(), A);
  std::vector<int> actions(rows);
  l->seed_eval(5);
  l->act_eval(obs.data(), rows, actions.data(), false, masks.data());
  std::vector<int> count(A, 0);
  for (int a : actions) ++count[static_cast<std::size_t>(a)];
  CHECK(count[1] == 0);
  CHECK(count[4] == 0);
  for (int j : {0, 2, 3}) {
    const double p = std::exp(lp[static_cast<std::size_t>(j)]);
    REQUIRE(p > 0.05);
    const double sigma = std::sqrt(p * (1 - p) / rows);
    INFO("action " << j << " p " << p << " freq " << static_cast<double>(count[j]) / rows);
    CHECK(std::fabs(static_cast<double>(count[static_cast<std::size_t>(j)]) / rows - p) < 4.5 * sigma);
  }
}

TEST_CASE("masks: the recorded log-probabilities are the update's masked ones (identical networks give weights 1)",
          "[agents][mask][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(backend));
  MaskedFakeEnv env(3, 2, 6, 5, 31);
  auto l = Learner::create(small_hp(Algo::kSeac, backend), masked_shape(env), 6);
  NetBackend& nb = learner_backend(*l);
  auto p = random_params(nb.layout(), 1, 9);
  std::vector<float> both(p.size() * 2);
  std::copy(p.begin(), p.end(), both.begin());
  std::copy(p.begin(), p.end(), both.begin() + static_cast<long>(p.size()));
  nb.set_params(both.data());
  l->start(env.obs.data(), env.mask.data());
  int s = 0;
  std::vector<UpdateStats> stats;
  run(*l, env, 4, &s, &stats);  // one rollout, one update with identical networks
  REQUIRE(stats.size() == 1);
  // pi_i(a_k | o_k, m_k) / (pi_k(a_k | o_k, m_k) + 1e-7) with pi_i = pi_k.
  CHECK_THAT(stats[0].importance_weight_min, WithinAbs(1.0, 2e-5));
  CHECK_THAT(stats[0].importance_weight_max, WithinAbs(1.0, 2e-5));
}

TEST_CASE("masks: all-ones masks give the unmasked learner's run, bit for bit", "[agents][mask][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  INFO(algo_name(algo));
  MaskedFakeEnv e1(3, 2, 6, 4, 3), e2(3, 2, 6, 4, 3);
  auto masked = Learner::create(small_hp(algo), masked_shape(e1), 12);
  auto plain = Learner::create(small_hp(algo), LearnerShape{2, 6, 4, 3}, 12);
  const std::vector<std::uint8_t> ones(e1.mask.size(), 1);
  masked->start(e1.obs.data(), ones.data());
  plain->start(e2.obs.data());
  std::vector<int> a1(6), a2(6);
  for (int t = 0; t < 24; ++t) {
    masked->act(a1.data());
    plain->act(a2.data());
    REQUIRE(a1 == a2);
    e1.step(a1.data());
    e2.step(a2.data());
    masked->observe(e1.obs.data(), e1.rewards.data(), e1.ended.data(), e1.truncated.data(), nullptr, ones.data(),
                    ones.data());
    plain->observe(e2.obs.data(), e2.rewards.data(), e2.ended.data(), e2.truncated.data());
    if (t % 4 == 3) {
      const UpdateStats s1 = masked->update(), s2 = plain->update();
      CHECK(s1.entropy == s2.entropy);
      CHECK(s1.policy_loss == s2.policy_loss);
    }
  }
  CHECK(params_of(*masked) == params_of(*plain));
  std::vector<int> g1(6), g2(6);
  masked->act_eval(e1.obs.data(), 3, g1.data(), true, ones.data());
  plain->act_eval(e2.obs.data(), 3, g2.data(), true);
  CHECK(g1 == g2);
}

TEST_CASE("masks: save/load mid-rollout keeps the masks and continues identically", "[agents][mask][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kSnac);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  MaskedFakeEnv env(3, 2, 6, 5, 8);
  const Hyperparams hp = small_hp(algo, backend);
  auto a = Learner::create(hp, masked_shape(env), 3);
  a->start(env.obs.data(), env.mask.data());
  int s = 0;
  run(*a, env, 10, &s);  // mid-rollout
  const std::string path = temp_path("mask_roundtrip");
  a->save(path);
  MaskedFakeEnv env_b = env;
  int s_b = s;
  const auto ra = run(*a, env, 14, &s);
  auto b = Learner::create(hp, masked_shape(env_b), 77);  // another seed: everything comes from the file
  b->load(path);
  const auto rb = run(*b, env_b, 14, &s_b);
  CHECK(ra == rb);
  CHECK(params_of(*a) == params_of(*b));
  CHECK(env.violations == 0);
  CHECK(env_b.violations == 0);

  // A masked learner's file does not load into one without masks, nor the reverse.
  auto plain = Learner::create(hp, LearnerShape{2, 6, 5, 3}, 3);
  CHECK_THROWS_WITH(plain->load(path), Contains("with action masks does not fit this learner without"));
  const std::string plain_path = temp_path("mask_plain");
  plain->save(plain_path);
  CHECK_THROWS_WITH(b->load(plain_path), Contains("without action masks does not fit this learner with"));
  std::remove(plain_path.c_str());
  std::remove(path.c_str());
}

TEST_CASE("masks: misuse gives one-line errors", "[agents][mask][learner]") {
  MaskedFakeEnv env(3, 2, 6, 5, 1);
  auto masked = Learner::create(small_hp(Algo::kSeac), masked_shape(env), 1);
  auto plain = Learner::create(small_hp(Algo::kSeac), LearnerShape{2, 6, 5, 3}, 1);
  CHECK_THROWS_WITH(masked->start(env.obs.data()), Contains("has action masks; mask must be given"));
  CHECK_THROWS_WITH(plain->start(env.obs.data(), env.mask.data()), Contains("made without action masks"));
  std::vector<std::uint8_t> zero = env.mask;
  std::fill(zero.begin() + 5, zero.begin() + 10, 0);  // env 0, agent 1
  CHECK_THROWS_WITH(masked->start(env.obs.data(), zero.data()), Contains("env 0, agent 1 has no available action"));
  masked->start(env.obs.data(), env.mask.data());
  std::vector<int> actions(6);
  masked->act(actions.data());
  env.step(actions.data());
  CHECK_THROWS_WITH(masked->observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data()),
                    Contains("next_mask must be given"));
  std::vector<int> out(3 * 2);
  CHECK_THROWS_WITH(masked->act_eval(env.obs.data(), 3, out.data(), true, zero.data()),
                    Contains("no available action"));
  // Continuous learners have no masks.
  LearnerShape box{2, 6, 0, 3, 2};
  box.action_masks = true;
  CHECK_THROWS_WITH(Learner::create(small_hp(Algo::kSeac), box, 1), Contains("action masks need Discrete actions"));
  // A stored mask byte that is not 0 / 1 is refused on load.
  const std::string path = temp_path("mask_bad_byte");
  masked->save(path);
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  std::remove(path.c_str());
  // The last vector before the 8-byte checksum is next_avail_ ([agent][env][A] bytes).
  std::string bad = bytes;
  bad[bad.size() - 9] = 7;
  const std::uint64_t sum = fnv1a(bad.data(), bad.size() - 8);
  std::memcpy(&bad[bad.size() - 8], &sum, 8);
  CHECK_THROWS_WITH(masked->from_bytes(bad, "bad"), Contains("stored action mask byte 7 is not 0 or 1"));
  CHECK_NOTHROW(masked->from_bytes(bytes, "good"));
}
