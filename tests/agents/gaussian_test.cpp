// Diagonal-Gaussian (continuous-action) SEAC / IAC / SNAC: the Gaussian
// log-density, entropy and importance weight on a hand-computed batch, the
// fast backend against the LibTorch reference, is_clip and the weight
// statistics, and the Learner end to end (determinism, sampling, save/load,
// checkpoint kinds, errors, learning).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "agents/learner.h"
#include "agents/learner_internal.h"
#include "agents/net.h"
#include "tests/agents/test_util.h"
#include "agents/rng.h"

using namespace seac::agents;
using namespace seac::agents::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// ---------------------------------------------------------------------------
// Two agents, obs 1, hidden 1, action_dim 2, one sample each (B = 1).
// Canonical layout per net (16 floats):
//   w1a b1a w2a b2a w1c b1c w2c b2c wv bv wp0 wp1 bp0 bp1 logstd0 logstd1
// net 0: actor h = x, means (x, -x), log_std (0, -0.5); critic V = 0.5 x + 0.1
// net 1: actor h = 2x + 0.1, means (0.5 h + 0.2, h), log_std (0.3, 0.1); critic V = 2x
const std::vector<float> kGParams = {1, 0,    1, 0, 1, 0, 1, 0, 0.5f, 0.1f, 1,    -1, 0,    0, 0.0f, -0.5f,
                                     2, 0.1f, 1, 0, 1, 0, 2, 0, 1,    0,    0.5f, 1,  0.2f, 0, 0.3f, 0.1f};
// agent 0: o = 1.0, a = (0.5, -1.5), R = 1; agent 1: o = 0.5, a = (1.0, 0.2), R = 2;
// recorded log pi_k(a_k|o_k): -2.2 and -1.9.
const std::vector<float> kGObs = {1.0f, 0.5f};
const std::vector<float> kGActions = {0.5f, -1.5f, 1.0f, 0.2f};
const std::vector<float> kGReturns = {1.0f, 2.0f};
const std::vector<float> kGOldLogp = {-2.2f, -1.9f};

UpdateBatch tiny_gaussian_batch(Algo algo, float is_clip) {
  UpdateBatch b;
  b.algo = algo;
  b.num_agents = 2;
  b.batch = 1;
  b.obs = kGObs.data();
  b.cont_actions = kGActions.data();
  b.old_logp = kGOldLogp.data();
  b.returns = kGReturns.data();
  b.value_coef = 0.5f;
  b.entropy_coef = 0.01f;
  b.seac_coef = 1.0f;
  b.is_clip = is_clip;
  return b;
}

// Random [agent][B][obs] observations, [agent][B][A] actions, returns and
// behaviour log-densities spread so that weights land on both sides of 1.5
// and of 10.
struct RandomGaussianBatch {
  std::vector<float> obs, actions, old_logp, returns;
  RandomGaussianBatch(int N, int B, int nets, const NetShape& s, unsigned seed) {
    std::mt19937 gen(seed);
    std::normal_distribution<float> normal;
    std::uniform_real_distribution<float> u(-12.f, -1.f);
    obs.resize(static_cast<std::size_t>(N) * B * s.obs);
    actions.resize(static_cast<std::size_t>(N) * B * s.actions);
    old_logp.resize(static_cast<std::size_t>(N) * B);
    returns.resize(static_cast<std::size_t>(nets) * N * B);
    for (auto& x : obs) x = normal(gen);
    for (auto& x : actions) x = 1.5f * normal(gen);
    for (auto& x : old_logp) x = u(gen);
    for (auto& x : returns) x = normal(gen);
  }
  UpdateBatch batch(Algo algo, int N, int B, bool per_net, float is_clip) const {
    UpdateBatch b;
    b.algo = algo;
    b.num_agents = N;
    b.batch = B;
    b.obs = obs.data();
    b.cont_actions = actions.data();
    b.old_logp = old_logp.data();
    b.returns = returns.data();
    b.per_net_returns = per_net;
    b.is_clip = is_clip;
    b.max_grad_norm = 0.5f;
    return b;
  }
};

// ---------------------------------------------------------------------------
// E copies of an N-agent continuous task: observations uniform in [-1, 1];
// agent a is rewarded -|action - target|^2 with target_j = (-1)^j * o_j
// (its own first action_dim features); episodes end as in learner_test's
// FakeEnv (copy e every 3 + e steps, the even ends being time limits).
struct BoxEnv {
  int E, N, D, A;
  std::mt19937 gen;
  std::vector<float> obs, rewards;
  std::vector<std::uint8_t> ended, truncated;
  std::vector<int> steps;
  BoxEnv(int e, int n, int d, int a, unsigned seed)
      : E(e), N(n), D(d), A(a), gen(seed), obs(e * n * d), rewards(e * n), ended(e), truncated(e), steps(e) {
    fill_obs();
  }
  void fill_obs() {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (auto& x : obs) x = u(gen);
  }
  float target(int e, int a, int j) const {
    const float o = obs[(e * N + a) * D + j];
    return j % 2 == 0 ? o : -o;
  }
  float loss(int e, int a, const float* act) const {
    float s = 0;
    for (int j = 0; j < A; ++j) {
      const float d = act[j] - target(e, a, j);
      s += d * d;
    }
    return s;
  }
  void step(const float* actions) {
    for (int e = 0; e < E; ++e) {
      for (int a = 0; a < N; ++a) rewards[e * N + a] = -loss(e, a, actions + (e * N + a) * A);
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

LearnerShape box_shape(const BoxEnv& env) {
  LearnerShape s;
  s.num_agents = env.N;
  s.obs_size = env.D;
  s.num_envs = env.E;
  s.action_dim = env.A;
  return s;
}

// `steps` act/step/observe rounds, updating whenever the rollout is full;
// returns every action taken.
std::vector<float> run(Learner& l, BoxEnv& env, int steps, int* step_in_rollout,
                       std::vector<UpdateStats>* stats = nullptr) {
  std::vector<float> all, actions(static_cast<std::size_t>(env.E) * env.N * env.A);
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

// Mean squared distance of the greedy (mean) actions to the targets on
// fresh contexts.
double greedy_loss(Learner& l, int N, int D, int A) {
  BoxEnv test(200, N, D, A, 99);
  std::vector<float> act(static_cast<std::size_t>(200) * N * A);
  l.act_eval(test.obs.data(), 200, act.data(), true);
  double s = 0;
  for (int e = 0; e < 200; ++e)
    for (int a = 0; a < N; ++a) s += test.loss(e, a, act.data() + (e * N + a) * A);
  return s / (200.0 * N);
}

}  // namespace

// ---------------------------------------------------------------------------

TEST_CASE("gaussian: layout (fc_mean, logstd last), init and backend parameter order", "[agents][gaussian]") {
  const NetShape disc{9, 16, 3};
  const NetShape gauss{9, 16, 3, true};
  const ParamLayout Ld(disc), Lg(gauss);
  CHECK(Ld.ls == -1);
  CHECK(Lg.count == Ld.count + 3);
  CHECK(Lg.ls == Ld.count);
  const auto tg = Lg.tensors();
  const auto td = Ld.tensors();
  REQUIRE(tg.size() == td.size() + 1);
  CHECK(td[10].name == "dist.linear.weight");
  CHECK(tg[10].name == "dist.fc_mean.weight");
  CHECK(tg[11].name == "dist.fc_mean.bias");
  CHECK(tg.back().name == "dist.logstd");
  CHECK(tg.back().rows == 3);
  CHECK(tg.back().cols == 0);
  CHECK(tg.back().offset == Lg.ls);

  // Same generator stream as the Categorical init (the same weights), head
  // orthogonal with gain 0.01, log_std 0.
  std::vector<float> pd(Ld.count), pg(Lg.count, 7.f);
  LearnerRng r1(3), r2(3);
  init_params(Ld, r1, pd.data());
  init_params(Lg, r2, pg.data());
  for (int i = 0; i < Ld.count; ++i) CHECK(pd[i] == pg[i]);
  for (int j = 0; j < 3; ++j) CHECK(pg[Lg.ls + j] == 0.f);
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) {
      double dot = 0;
      for (int k = 0; k < 16; ++k) dot += static_cast<double>(pg[Lg.wp + a * 16 + k]) * pg[Lg.wp + c * 16 + k];
      CHECK_THAT(dot, WithinAbs(a == c ? 1e-4 : 0.0, 1e-9));
    }

  // Both backends take and give parameters in that order, and act alike.
  auto fast = make(Backend::kFast, 2, gauss, 4);
  auto ref = make(Backend::kTorch, 2, gauss, 4);
  std::vector<float> p(2 * Lg.count);
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = std::sin(0.37f * static_cast<float>(i));
  fast->set_params(p.data());
  ref->set_params(p.data());
  std::vector<float> back(p.size());
  ref->get_params(back.data());
  CHECK(back == p);
  std::vector<float> lf(3), lr(3);
  fast->log_std(1, lf.data());
  ref->log_std(1, lr.data());
  for (int j = 0; j < 3; ++j) {
    CHECK(lf[j] == p[Lg.count + Lg.ls + j]);
    CHECK(lr[j] == lf[j]);
  }
  std::vector<float> obs(7 * 9);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::cos(0.3f * static_cast<float>(i));
  std::vector<float> mf(21), mr(21), vf(7), vr(7);
  fast->forward(1, obs.data(), 7, mf.data(), vf.data());  // more rows than the fast buffers hold
  ref->forward(1, obs.data(), 7, mr.data(), vr.data());
  for (int i = 0; i < 21; ++i) CHECK_THAT(mf[i], WithinAbs(mr[i], 1e-5));
  for (int i = 0; i < 7; ++i) CHECK_THAT(vf[i], WithinAbs(vr[i], 1e-5));
  auto disc_backend = make(Backend::kFast, 1, disc, 4);
  CHECK_THROWS(disc_backend->log_std(0, lf.data()));
}

TEST_CASE("gaussian: hand-computed log-density, entropy, weights, losses and gradients", "[agents][gaussian][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  const float clip = GENERATE(0.f, 0.3f);
  INFO("backend " << backend_name(which) << " is_clip " << clip);
  const NetShape shape{1, 1, 2, true};
  auto net = make(which, 2, shape, 2);
  REQUIRE(net->layout().count == 16);
  net->set_params(kGParams.data());
  UpdateStats st = empty_stats(2);
  std::vector<float> grads(32), losses(2);
  net->loss_and_grad(tiny_gaussian_batch(Algo::kSeac, clip), st, grads.data(), losses.data());

  // Net 0 on its own sample: mu = (1, -1), sigma = (1, e^-0.5), a = (0.5, -1.5):
  //   u = (-0.5, -0.824361), log pi = -0.125 - 0.918939 - 0.339785 + 0.5 - 0.918939 = -1.802662;
  //   V = 0.6, adv = 0.4: policy 0.4 * 1.802662 = 0.721065, value 0.16;
  //   entropy = 2 * (0.5 + 0.918939) + 0 - 0.5 = 2.337877.
  // Net 0 on agent 1's sample: mu = (0.5, -0.5), a = (1.0, 0.2): log pi = -2.128856,
  //   w = exp(-2.128856 + 1.9) = 0.795443; V_0 = 0.35, adv = 1.65.
  // Net 1 own: log pi = -2.586613, adv = 1, entropy 3.237877; on agent 0's
  //   sample log pi = -7.697606, w = exp(-7.697606 + 2.2) = 0.004097, adv = -1.
  // (Reference numbers from a float64 script, gradients by central
  // differences with weights and policy-term advantages held fixed.)
  CHECK_THAT(st.policy_loss[0], WithinAbs(0.7210649, 2e-6));
  CHECK_THAT(st.value_loss[0], WithinAbs(0.16, 1e-6));
  CHECK_THAT(st.entropy[0], WithinAbs(2.3378771, 2e-6));
  CHECK_THAT(st.policy_loss[1], WithinAbs(2.5866134, 2e-6));
  CHECK_THAT(st.value_loss[1], WithinAbs(1.0, 1e-6));
  CHECK_THAT(st.entropy[1], WithinAbs(3.2378771, 2e-6));
  CHECK_THAT(st.seac_policy_loss[1], WithinAbs(-0.0315338, 1e-6));
  CHECK_THAT(st.seac_value_loss[1], WithinAbs(0.0040966, 1e-6));
  CHECK_THAT(losses[1], WithinAbs(3.0247491, 1e-5));
  // Statistics of the unclipped weights, whatever is_clip.
  CHECK_THAT(st.importance_weight_mean, WithinAbs((0.7954430 + 0.0040966) / 2, 1e-6));
  CHECK_THAT(st.importance_weight_min, WithinAbs(0.0040966, 1e-7));
  CHECK_THAT(st.importance_weight_max, WithinAbs(0.7954430, 1e-6));
  CHECK(st.importance_weight_frac_above_10 == 0.f);

  std::vector<double> want;
  if (clip == 0.f) {
    // w = 0.795443 as is.
    CHECK_THAT(st.seac_policy_loss[0], WithinAbs(2.7940830, 1e-5));
    CHECK_THAT(st.seac_value_loss[0], WithinAbs(2.1655935, 1e-5));
    CHECK_THAT(losses[0], WithinAbs(4.6545659, 1e-5));
    want = {0.576916,   1.497488,   0.576916,   1.497488,   -0.5281202, -0.8562405, -0.5281202, -0.8562405,
            -1.05624,   -1.712481,  -0.1281202, -0.7050362, -0.4562405, -1.953729,  1.274361,   -0.3175168};
  } else {
    // Net 0's weight 0.795443 is clipped to 0.3 in both SEAC terms; net 1's 0.004 is not.
    CHECK_THAT(st.seac_policy_loss[0], WithinAbs(1.0537838, 1e-5));
    CHECK_THAT(st.seac_value_loss[0], WithinAbs(0.8167500, 1e-5));
    CHECK_THAT(losses[0], WithinAbs(2.2398449, 1e-5));
    want = {0.003535961, 0.3507283, 0.003535961, 0.3507283, -0.32375, -0.4475,     -0.32375,   -0.4475,
            -0.6475,     -0.895,    0.07625,     0.07271404, -0.0475,  -0.3982283, 0.66125,    -0.04614744};
  }
  const std::vector<double> want1 = {0.3212107,  0.6553388,  0.7079552,  0.6553388,  -0.9918069, -1.991807,
                                     -0.4959034, -0.9959034, -0.9918069, -0.9959034, -0.1544642, 0.7851873,
                                     -0.1388891, 0.7247833,  0.9528673,  0.3661992};
  want.insert(want.end(), want1.begin(), want1.end());
  const auto tensors = net->layout().tensors();
  std::vector<std::string> names(16);
  for (const ParamTensor& t : tensors)
    for (int j = 0; j < t.size(); ++j) names[t.offset + j] = t.name;
  for (std::size_t i = 0; i < want.size(); ++i) {
    INFO("net " << i / 16 << " parameter " << names[i % 16]);
    CHECK_THAT(grads[i], WithinAbs(want[i], 2e-5));
  }

  // IAC: the own terms only; SNAC (net 0 shared): both agents' own terms,
  // the entropy bonus once per agent.
  UpdateStats si = empty_stats(2);
  net->loss_and_grad(tiny_gaussian_batch(Algo::kIac, clip), si, grads.data(), losses.data());
  CHECK_THAT(losses[0], WithinAbs(0.7210649 + 0.08 - 0.023378771, 1e-5));
  CHECK(si.seac_policy_loss[0] == 0.f);
  CHECK(si.importance_weight_max == 0.f);
  CHECK(si.importance_weight_frac_above_10 == 0.f);
  auto shared = make(which, 1, shape, 2);
  shared->set_params(kGParams.data());
  UpdateStats ss = empty_stats(2);
  std::vector<float> gs(16), ls(1);
  shared->loss_and_grad(tiny_gaussian_batch(Algo::kSnac, clip), ss, gs.data(), ls.data());
  // dL/dlogstd = sum over both agents' own terms; entropy contributes -0.01 each.
  // Net 0 on agent 1's sample: u = (0.5, 0.7 e^0.5 = 1.154104), adv 1.65.
  CHECK_THAT(ss.entropy[1], WithinAbs(2.3378771, 2e-6));
  CHECK_THAT(ss.policy_loss[1], WithinAbs(1.65 * 2.1288561, 1e-5));
  const double u1 = 0.7 * std::exp(0.5);
  CHECK_THAT(gs[15], WithinAbs(0.4 * (1 - 0.824360635 * 0.824360635) + 1.65 * (1 - u1 * u1) - 0.02, 1e-5));
}

TEST_CASE("gaussian: fast backend equals the LibTorch reference on random networks", "[agents][gaussian][loss]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  const bool per_net = GENERATE(false, true);
  const float clip = GENERATE(0.f, 1.5f);
  if (per_net && algo != Algo::kSeac) return;
  INFO("algo " << algo_name(algo) << " per-net returns " << per_net << " is_clip " << clip);
  const int N = 3, B = 10;
  const NetShape shape{7, 16, 3, true};
  const int nets = algo == Algo::kSnac ? 1 : N;
  auto fast = make(Backend::kFast, nets, shape, N * B);
  auto ref = make(Backend::kTorch, nets, shape, N * B);
  const ParamLayout& L = fast->layout();
  std::vector<float> params(static_cast<std::size_t>(nets) * L.count);
  LearnerRng rng(42);
  for (int n = 0; n < nets; ++n) init_params(L, rng, params.data() + n * L.count);
  // A head far from the 0.01-gain init and log_std away from 0, so that every
  // gradient term matters.
  for (int n = 0; n < nets; ++n) {
    for (int i = 0; i < shape.actions * shape.hidden; ++i) params[n * L.count + L.wp + i] *= 50.f;
    for (int j = 0; j < shape.actions; ++j) params[n * L.count + L.ls + j] = 0.3f * std::sin(1.0f + n + 2.f * j);
  }
  fast->set_params(params.data());
  ref->set_params(params.data());
  const RandomGaussianBatch data(N, B, nets, shape, 7);
  const UpdateBatch b = data.batch(algo, N, B, per_net, clip);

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
    CHECK_THAT(gf[i], WithinAbs(gr[i], 2e-5 * max_g));
  }
  // The log_std gradients are not zero.
  for (int n = 0; n < nets; ++n)
    for (int j = 0; j < shape.actions; ++j) CHECK(std::fabs(gr[n * L.count + L.ls + j]) > 1e-4);
  for (int k = 0; k < N; ++k) {
    CHECK_THAT(sf.policy_loss[k], WithinAbs(sr.policy_loss[k], 1e-5 * (1 + std::fabs(sr.policy_loss[k]))));
    CHECK_THAT(sf.value_loss[k], WithinAbs(sr.value_loss[k], 1e-5 * (1 + sr.value_loss[k])));
    CHECK_THAT(sf.entropy[k], WithinAbs(sr.entropy[k], 1e-5));
    CHECK_THAT(sf.seac_policy_loss[k], WithinAbs(sr.seac_policy_loss[k], 1e-5 * (1 + std::fabs(sr.seac_policy_loss[k]))));
    CHECK_THAT(sf.seac_value_loss[k], WithinAbs(sr.seac_value_loss[k], 1e-5 * (1 + sr.seac_value_loss[k])));
  }
  CHECK_THAT(sf.importance_weight_mean, WithinRel(sr.importance_weight_mean, 1e-4f));
  CHECK_THAT(sf.importance_weight_min, WithinRel(sr.importance_weight_min, 1e-4f));
  CHECK_THAT(sf.importance_weight_max, WithinRel(sr.importance_weight_max, 1e-4f));
  CHECK(sf.importance_weight_frac_above_10 == sr.importance_weight_frac_above_10);
  if (algo == Algo::kSeac) {
    // The data spread the weights past the clip and past 10.
    CHECK(sr.importance_weight_max > 10.f);
    CHECK(sr.importance_weight_min < 1.f);
    CHECK(sr.importance_weight_frac_above_10 > 0.f);
  }

  // Three optimiser steps (clipping of the gradient norm, Adam on every
  // tensor including log_std) agree too.
  for (int step = 0; step < 3; ++step) {
    fast->update(b, sf);
    ref->update(b, sr);
    for (int k = 0; k < N; ++k) CHECK_THAT(sf.grad_norm[k], WithinRel(sr.grad_norm[k], 1e-4f));
  }
  const std::vector<float> pr = check_same_params_and_adam(*fast, *ref, max_g, 3);
  for (int n = 0; n < nets; ++n)
    for (int j = 0; j < shape.actions; ++j) {
      const long at = n * L.count + L.ls + j;
      CHECK(std::fabs(pr[at] - params[at]) > 1e-4);  // Adam moved log_std
    }
}

// Weights of a constructed batch: 2 agents, B = 4, so 8 weights (each
// network on the other agent's 4 samples), set through the recorded
// log-probabilities to 0.01, 0.5, 2, 9, 10.5, 11, 20 and 100.
TEST_CASE("importance weights: frac_above_10 exact, is_clip bounds them in both SEAC terms", "[agents][gaussian][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  const bool gaussian = GENERATE(false, true);
  INFO("backend " << backend_name(which) << (gaussian ? " Gaussian" : " Categorical"));
  const int N = 2, B = 4;
  const NetShape shape{3, 8, 3, gaussian};
  auto net = make(which, N, shape, N * B);
  const ParamLayout& L = net->layout();
  std::vector<float> params(static_cast<std::size_t>(N) * L.count);
  LearnerRng rng(11);
  for (int n = 0; n < N; ++n) init_params(L, rng, params.data() + n * L.count);
  for (int n = 0; n < N; ++n)
    for (int i = 0; i < shape.actions * shape.hidden; ++i) params[n * L.count + L.wp + i] *= 30.f;
  net->set_params(params.data());
  std::vector<float> obs(N * B * 3), returns(N * B), cont(N * B * 3);
  std::vector<int> disc(N * B);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(1.3f * static_cast<float>(i));
  for (std::size_t i = 0; i < returns.size(); ++i) returns[i] = std::cos(0.9f * static_cast<float>(i));
  for (std::size_t i = 0; i < cont.size(); ++i) cont[i] = 0.7f * std::sin(2.1f * static_cast<float>(i));
  for (int i = 0; i < N * B; ++i) disc[i] = i % 3;
  const double targets[N * B] = {0.01, 0.5, 2, 9, 10.5, 11, 20, 100};
  // log pi_i(a_k|o_k) of the other network i = 1 - k, from the forward pass.
  std::vector<float> old_logp(N * B);
  for (int k = 0; k < N; ++k) {
    const int i = 1 - k;
    std::vector<float> head(B * 3), values(B);
    net->forward(i, obs.data() + k * B * 3, B, head.data(), values.data());
    std::vector<float> ls(3, 0.f), inv(3);
    if (gaussian) net->log_std(i, ls.data());
    for (int j = 0; j < 3; ++j) inv[j] = std::exp(-ls[j]);
    for (int s = 0; s < B; ++s) {
      const float* z = head.data() + s * 3;
      double lp;
      if (gaussian) {
        lp = gaussian_log_prob(3, cont.data() + (k * B + s) * 3, z, ls.data(), inv.data());
        old_logp[k * B + s] = static_cast<float>(lp - std::log(targets[k * B + s]));
      } else {
        const double mx = std::max({z[0], z[1], z[2]});
        const double lse = mx + std::log(std::exp(z[0] - mx) + std::exp(z[1] - mx) + std::exp(z[2] - mx));
        lp = z[disc[k * B + s]] - lse;
        old_logp[k * B + s] = static_cast<float>(std::log(std::exp(lp) / targets[k * B + s] - 1e-7));
      }
    }
  }
  UpdateBatch b;
  b.algo = Algo::kSeac;
  b.num_agents = N;
  b.batch = B;
  b.obs = obs.data();
  b.actions = disc.data();
  b.cont_actions = cont.data();
  b.old_logp = old_logp.data();
  b.returns = returns.data();
  std::vector<float> g(params.size()), l(N);
  UpdateStats st = empty_stats(N);
  net->loss_and_grad(b, st, g.data(), l.data());
  CHECK(st.importance_weight_frac_above_10 == 0.5f);  // 10.5, 11, 20, 100 of 8
  CHECK_THAT(st.importance_weight_min, WithinRel(0.01, 1e-3));
  CHECK_THAT(st.importance_weight_max, WithinRel(100.0, 1e-3));
  CHECK_THAT(st.importance_weight_mean, WithinRel((0.01 + 0.5 + 2 + 9 + 10.5 + 11 + 20 + 100) / 8, 1e-3));

  // is_clip 5: the loss and gradient are those of the same batch with every
  // weight above 5 set to exactly 5; the statistics still see the raw weights.
  b.is_clip = 5.f;
  std::vector<float> gc(params.size()), lc(N);
  UpdateStats sc = empty_stats(N);
  net->loss_and_grad(b, sc, gc.data(), lc.data());
  CHECK(sc.importance_weight_frac_above_10 == 0.5f);
  CHECK_THAT(sc.importance_weight_max, WithinRel(100.0, 1e-3));
  std::vector<float> old5 = old_logp;
  for (int k = 0; k < N; ++k)
    for (int s = 0; s < B; ++s) {
      const double t = targets[k * B + s];
      if (t <= 5) continue;
      // Recover log pi_i from the stored value, then aim at weight 5.
      if (gaussian) {
        old5[k * B + s] = static_cast<float>(old_logp[k * B + s] + std::log(t) - std::log(5.0));
      } else {
        const double p = t * (std::exp(static_cast<double>(old_logp[k * B + s])) + 1e-7);
        old5[k * B + s] = static_cast<float>(std::log(p / 5.0 - 1e-7));
      }
    }
  UpdateBatch b5 = b;
  b5.is_clip = 0.f;
  b5.old_logp = old5.data();
  std::vector<float> g5(params.size()), l5(N);
  UpdateStats s5 = empty_stats(N);
  net->loss_and_grad(b5, s5, g5.data(), l5.data());
  CHECK_THAT(s5.importance_weight_max, WithinRel(5.0, 1e-3));
  double max_g = 0;
  for (float x : g5) max_g = std::max(max_g, static_cast<double>(std::fabs(x)));
  for (int n = 0; n < N; ++n) {
    CHECK_THAT(lc[n], WithinRel(l5[n], 1e-3f));
    CHECK_THAT(sc.seac_policy_loss[n], WithinAbs(s5.seac_policy_loss[n], 1e-3 * (1 + std::fabs(s5.seac_policy_loss[n]))));
    CHECK_THAT(sc.seac_value_loss[n], WithinRel(s5.seac_value_loss[n], 1e-3f));
    CHECK(sc.seac_value_loss[n] < st.seac_value_loss[n]);
  }
  for (std::size_t i = 0; i < g5.size(); ++i) CHECK_THAT(gc[i], WithinAbs(g5[i], 1e-3 * max_g));
}

// ---------------------------------------------------------------------------

TEST_CASE("LearnerRng::normals: deterministic, standard-normal moments, odd counts", "[agents][gaussian]") {
  LearnerRng a(5), b(5);
  std::vector<double> x(100001), y(100001);
  a.normals(x.data(), 100001);
  b.normals(y.data(), 100001);
  CHECK(x == y);
  double m = 0, v = 0;
  for (double z : x) m += z;
  m /= x.size();
  for (double z : x) v += (z - m) * (z - m);
  v /= x.size();
  CHECK_THAT(m, WithinAbs(0.0, 0.01));
  CHECK_THAT(v, WithinAbs(1.0, 0.02));
  // An odd count takes as many uniforms as the next even one.
  LearnerRng c(9), d(9);
  double one[3], two[4];
  c.normals(one, 3);
  d.normals(two, 4);
  CHECK(one[0] == two[0]);
  CHECK(one[2] == two[2]);
  CHECK(c.words() == d.words());
}

TEST_CASE("gaussian learner: same seed gives identical actions and parameters, another seed differs", "[agents][gaussian][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  BoxEnv e1(3, 2, 5, 2, 11), e2(3, 2, 5, 2, 11), e3(3, 2, 5, 2, 11);
  auto a = Learner::create(small_hp(algo, backend), box_shape(e1), 5);
  auto b = Learner::create(small_hp(algo, backend), box_shape(e2), 5);
  auto c = Learner::create(small_hp(algo, backend), box_shape(e3), 6);
  REQUIRE(a->shape().continuous());
  a->start(e1.obs.data());
  b->start(e2.obs.data());
  c->start(e3.obs.data());
  int sa = 0, sb = 0, sc = 0;
  const auto ra = run(*a, e1, 24, &sa);
  const auto rb = run(*b, e2, 24, &sb);
  const auto rc = run(*c, e3, 24, &sc);
  CHECK(ra == rb);
  CHECK(params_of(*a) == params_of(*b));
  CHECK(ra != rc);
  // The actions are unbounded Gaussian samples, not clipped.
  float biggest = 0;
  for (float x : ra) biggest = std::max(biggest, std::fabs(x));
  CHECK(biggest > 1.5f);
  // Evaluation sampling depends on seed_eval only.
  std::vector<float> x1(3 * 2 * 2), x2(3 * 2 * 2), x3(3 * 2 * 2);
  a->seed_eval(17);
  a->act_eval(e1.obs.data(), 3, x1.data(), false);
  a->act_eval(e1.obs.data(), 3, x3.data(), false);
  a->seed_eval(17);
  a->act_eval(e1.obs.data(), 3, x2.data(), false);
  CHECK(x1 == x2);
  CHECK(x1 != x3);
}

TEST_CASE("gaussian learner: sampling has the policy's mean and std, greedy is the mean, log_std()", "[agents][gaussian][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kSnac);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  BoxEnv env(3, 2, 5, 2, 1);
  auto l = Learner::create(small_hp(algo, backend), box_shape(env), 2);
  std::vector<float> ls(2 * 2, -1.f);
  l->log_std(ls.data());
  for (float x : ls) CHECK(x == 0.f);  // std 1 at the start
  // Set log_std to (-1, 0.5) (agent 0) and (0.25, -0.5) (agent 1, unless shared).
  NetBackend& nb = learner_backend(*l);
  auto p = params_of(*l);
  const int count = nb.layout().count, at = nb.layout().ls;
  p[at] = -1.f;
  p[at + 1] = 0.5f;
  if (nb.num_nets() == 2) {
    p[count + at] = 0.25f;
    p[count + at + 1] = -0.5f;
  }
  nb.set_params(p.data());
  l->log_std(ls.data());
  const std::vector<float> want = nb.num_nets() == 2 ? std::vector<float>{-1.f, 0.5f, 0.25f, -0.5f}
                                                     : std::vector<float>{-1.f, 0.5f, -1.f, 0.5f};
  CHECK(ls == want);

  const int n = 20000;
  std::vector<float> obs(static_cast<std::size_t>(n) * 2 * 5);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.01f * static_cast<float>(i));
  std::vector<float> mean(static_cast<std::size_t>(n) * 2 * 2), values(n * 2), greedy(mean.size()), sample(mean.size());
  l->forward_eval(obs.data(), n, mean.data(), values.data());
  l->act_eval(obs.data(), n, greedy.data(), true);
  CHECK(greedy == mean);
  l->seed_eval(3);
  l->act_eval(obs.data(), n, sample.data(), false);
  for (int a = 0; a < 2; ++a)
    for (int j = 0; j < 2; ++j) {
      double m = 0, v = 0;
      for (int r = 0; r < n; ++r) {
        const long i = (static_cast<long>(r) * 2 + a) * 2 + j;
        const double d = sample[i] - mean[i];
        m += d;
        v += d * d;
      }
      m /= n;
      v /= n;
      const double sigma = std::exp(want[a * 2 + j]);
      INFO("agent " << a << " dim " << j);
      CHECK_THAT(m, WithinAbs(0.0, 0.05 * sigma));
      CHECK_THAT(std::sqrt(v), WithinRel(sigma, 0.03));
    }
}

// With every agent holding the same network, pi_i = pi_k, so the weight
// exp(log pi_i(a_k|o_k) - log pi_k(a_k|o_k)) of the first update is 1: the
// log-density act() recorded is the one the update computes.
TEST_CASE("gaussian learner: recorded log-densities are the update's (identical networks give weights 1)", "[agents][gaussian][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(backend));
  BoxEnv env(3, 3, 5, 2, 4);
  auto l = Learner::create(small_hp(Algo::kSeac, backend), box_shape(env), 8);
  auto p = params_of(*l);
  NetBackend& nb = learner_backend(*l);
  const int count = nb.layout().count;
  for (int j = 0; j < 2; ++j) p[nb.layout().ls + j] = 0.4f * (j + 1) - 0.7f;
  for (int n = 1; n < 3; ++n) std::copy(p.begin(), p.begin() + count, p.begin() + n * count);
  nb.set_params(p.data());
  l->start(env.obs.data());
  int s = 0;
  std::vector<UpdateStats> stats;
  run(*l, env, 4, &s, &stats);
  REQUIRE(stats.size() == 1);
  CHECK_THAT(stats[0].importance_weight_min, WithinAbs(1.0, 1e-5));
  CHECK_THAT(stats[0].importance_weight_max, WithinAbs(1.0, 1e-5));
  CHECK_THAT(stats[0].importance_weight_mean, WithinAbs(1.0, 1e-6));
  CHECK(stats[0].importance_weight_frac_above_10 == 0.f);
  // The entropy is that of log_std (-0.3, 0.1): 2 (1/2 + log(2 pi)/2) - 0.2.
  CHECK_THAT(stats[0].entropy[1], WithinAbs(1.0 + std::log(2 * M_PI) - 0.2, 1e-5));
}

TEST_CASE("gaussian learner: save/load mid-rollout continues identically", "[agents][gaussian][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(algo_name(algo) << " " << backend_name(backend));
  BoxEnv env(3, 2, 5, 2, 8);
  Hyperparams hp = small_hp(algo, backend);
  hp.use_gae = true;
  hp.is_clip = 3;
  auto a = Learner::create(hp, box_shape(env), 3);
  a->start(env.obs.data());
  int s = 0;
  run(*a, env, 14, &s);  // 3 updates and 2 steps into the fourth rollout
  const std::string path = temp_path("roundtrip");
  a->save(path);
  BoxEnv env_b = env;
  int s_b = s;
  const auto ra = run(*a, env, 13, &s);
  std::vector<float> eval_a(3 * 2 * 2), eval_b(3 * 2 * 2);
  a->act_eval(env.obs.data(), 3, eval_a.data(), false);

  auto b = Learner::create(hp, box_shape(env_b), 77);  // other seed: everything comes from the file
  b->load(path);
  const auto rb = run(*b, env_b, 13, &s_b);
  b->act_eval(env_b.obs.data(), 3, eval_b.data(), false);
  CHECK(ra == rb);
  CHECK(params_of(*a) == params_of(*b));
  CHECK(eval_a == eval_b);
  std::remove(path.c_str());
}

TEST_CASE("gaussian learner: a fast checkpoint loads into the LibTorch reference", "[agents][gaussian][learner]") {
  BoxEnv env(3, 2, 5, 2, 8);
  auto a = Learner::create(small_hp(Algo::kSeac, Backend::kFast), box_shape(env), 3);
  a->start(env.obs.data());
  int s = 0;
  run(*a, env, 10, &s);  // mid-rollout, log_std moved by two updates
  const std::string path = temp_path("cross");
  a->save(path);
  auto b = Learner::create(small_hp(Algo::kSeac, Backend::kTorch), box_shape(env), 4);
  b->load(path);
  CHECK(params_of(*a) == params_of(*b));
  std::vector<float> la(4), lb(4);
  a->log_std(la.data());
  b->log_std(lb.data());
  CHECK(la == lb);
  CHECK(la[0] != 0.f);
  BoxEnv env_b = env;
  int s_b = s;
  const auto ra = run(*a, env, 6, &s);  // finishes the rollout, one update, two more steps
  const auto rb = run(*b, env_b, 6, &s_b);
  REQUIRE(ra.size() == rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) CHECK_THAT(ra[i], WithinAbs(rb[i], 1e-4));
  const auto pa = params_of(*a), pb = params_of(*b);
  for (std::size_t i = 0; i < pa.size(); ++i) CHECK_THAT(pa[i], WithinAbs(pb[i], 1e-5));
  std::remove(path.c_str());
}

namespace {

// The version-1 fixture (tests/agents/data/learner_v1.bin) was written by the
// learner before continuous actions existed: SEAC, fast, 2 agents, obs 6,
// 4 actions, 3 envs, num_steps 4, hidden 8, use_gae, seed 3, after 14 steps
// of this deterministic task.
const int kV1N = 2, kV1D = 6, kV1A = 4, kV1E = 3;

std::string fixture(const std::string& name) {
  const std::string here = __FILE__;
  return here.substr(0, here.rfind('/')) + "/data/" + name;
}

Hyperparams v1_hp() {
  Hyperparams hp;
  hp.num_processes = kV1E;
  hp.num_steps = 4;
  hp.hidden = 8;
  hp.use_gae = true;
  return hp;
}

void v1_obs(int t, std::vector<float>& o) {
  for (int e = 0; e < kV1E; ++e)
    for (int a = 0; a < kV1N; ++a)
      for (int d = 0; d < kV1D; ++d)
        o[(e * kV1N + a) * kV1D + d] = std::sin(0.37f * t + 1.1f * e + 0.7f * a + 0.3f * d);
}

void v1_step(Learner& l, int t, std::vector<int>& act) {
  std::vector<float> o(kV1E * kV1N * kV1D), r(kV1E * kV1N);
  std::vector<std::uint8_t> en(kV1E), tr(kV1E);
  l.act(act.data());
  for (int e = 0; e < kV1E; ++e) {
    for (int a = 0; a < kV1N; ++a) r[e * kV1N + a] = act[e * kV1N + a] == (t + e + a) % kV1A ? 1.f : 0.f;
    en[e] = (t + e) % 4 == 3;
    tr[e] = en[e] && t % 2 == 0;
  }
  v1_obs(t + 1, o);
  l.observe(o.data(), r.data(), en.data(), tr.data());
  if ((t + 1) % 4 == 0) l.update();
}

}  // namespace

TEST_CASE("learner checkpoints: version-1 files load as discrete and continue as the old code did", "[agents][gaussian][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(backend));
  Hyperparams hp = v1_hp();
  hp.backend = backend;
  auto l = Learner::create(hp, LearnerShape{kV1N, kV1D, kV1A, kV1E}, 99);
  l->load(fixture("learner_v1.bin"));
  // What the old code did next (steps 14..23, two updates).
  const std::vector<int> want = {0, 3, 0, 2, 1, 1, 0, 3, 2, 3, 1, 0, 2, 3, 0, 2, 0, 2, 1, 2,
                                 1, 2, 3, 2, 1, 3, 0, 1, 2, 1, 2, 3, 2, 2, 1, 0, 2, 0, 2, 3,
                                 1, 0, 0, 3, 2, 1, 0, 0, 0, 2, 0, 3, 0, 2, 3, 2, 1, 1, 1, 1};
  std::vector<int> got, act(kV1E * kV1N);
  for (int t = 14; t < 24; ++t) {
    v1_step(*l, t, act);
    got.insert(got.end(), act.begin(), act.end());
  }
  CHECK(got == want);
  const auto p = params_of(*l);
  REQUIRE(p.size() == 602);
  double sum = 0, abs_sum = 0;
  for (float x : p) {
    sum += x;
    abs_sum += std::fabs(x);
  }
  CHECK_THAT(sum, WithinAbs(1.52722904, 1e-4));
  CHECK_THAT(abs_sum, WithinRel(192.670913, 1e-6));

  // A continuous learner refuses it, naming both kinds.
  LearnerShape box{kV1N, kV1D, 0, kV1E};
  box.action_dim = 2;
  auto c = Learner::create(hp, box, 1);
  const auto before = params_of(*c);
  try {
    c->load(fixture("learner_v1.bin"));
    FAIL("loaded");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    CHECK(what.find('\n') == std::string::npos);
    CHECK_THAT(what, Contains("learner_v1.bin") &&
                         Contains("a discrete policy (4 actions) does not fit this continuous learner (2-dimensional Box)"));
  }
  CHECK(params_of(*c) == before);
}

TEST_CASE("learner checkpoints: a discrete checkpoint does not load into a continuous learner, nor the reverse", "[agents][gaussian][learner]") {
  Hyperparams hp = small_hp(Algo::kSeac);
  const LearnerShape disc{2, 5, 5, 3};
  LearnerShape box{2, 5, 0, 3};
  box.action_dim = 2;
  auto d = Learner::create(hp, disc, 1);
  auto c = Learner::create(hp, box, 1);
  const std::string dbytes = d->to_bytes(), cbytes = c->to_bytes();
  CHECK_THROWS_WITH(c->from_bytes(dbytes, "run/learner.bin"),
                    Contains("checkpoint 'run/learner.bin': a discrete policy (5 actions) does not fit this "
                             "continuous learner (2-dimensional Box)"));
  CHECK_THROWS_WITH(d->from_bytes(cbytes, "run/learner.bin"),
                    Contains("checkpoint 'run/learner.bin': a continuous policy (2-dimensional Box) does not fit "
                             "this discrete learner (5 actions)"));
  // Same kind, another dimension.
  LearnerShape box3 = box;
  box3.action_dim = 3;
  auto c3 = Learner::create(hp, box3, 1);
  CHECK_THROWS_WITH(c3->from_bytes(cbytes, "x"), Contains("action dimension 2 does not match the learner's 3"));
  // Its own bytes load.
  CHECK_NOTHROW(c->from_bytes(cbytes, "x"));
}

TEST_CASE("gaussian learner: misuse and bad shapes give one-line errors", "[agents][gaussian][learner]") {
  BoxEnv env(3, 2, 5, 2, 1);
  auto c = Learner::create(small_hp(Algo::kSeac), box_shape(env), 1);
  auto d = Learner::create(small_hp(Algo::kSeac), LearnerShape{2, 5, 4, 3}, 1);
  std::vector<int> ia(6);
  std::vector<float> fa(12), obs(env.obs);
  c->start(obs.data());
  d->start(obs.data());
  auto one_line_error = [](auto&& call, const std::string& want) {
    try {
      call();
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      CHECK(what.find('\n') == std::string::npos);
      CHECK_THAT(what, Contains(want));
    }
  };
  one_line_error([&] { c->act(ia.data()); }, "continuous policy (2-dimensional Box), call the float overload");
  one_line_error([&] { d->act(fa.data()); }, "discrete policy (4 actions), call the int overload");
  one_line_error([&] { c->act_eval(obs.data(), 1, ia.data(), true); }, "act_eval");
  one_line_error([&] { d->act_eval(obs.data(), 1, fa.data(), true); }, "act_eval");
  one_line_error([&] { d->log_std(fa.data()); }, "log_std(): this learner has a discrete policy");
  // A refused act leaves the rollout where it was.
  c->act(fa.data());
  c->observe(env.obs.data(), env.rewards.data(), env.ended.data(), env.truncated.data());

  LearnerShape sh = box_shape(env);
  sh.num_actions = 3;  // both positive
  one_line_error([&] { Learner::create(small_hp(Algo::kSeac), sh, 1); }, "exactly one of num_actions");
  sh.num_actions = 0;
  sh.action_dim = 0;  // neither
  one_line_error([&] { Learner::create(small_hp(Algo::kSeac), sh, 1); }, "got num_actions 0 and action_dim 0");
  sh.num_actions = -1;
  sh.action_dim = 2;
  one_line_error([&] { Learner::create(small_hp(Algo::kSeac), sh, 1); }, "num_actions -1");
  // The memory guard counts the Gaussian layout.
  sh = box_shape(env);
  sh.action_dim = 40000000;
  one_line_error([&] { Learner::create(small_hp(Algo::kSeac), sh, 1); }, "too large");
  sh.action_dim = 2500000;  // rollout actions (6e7 floats) fit; 2 heads of 16 x 2.5e6 + log_std do not
  one_line_error([&] { Learner::create(small_hp(Algo::kSeac), sh, 1); }, "too many parameters");
  Hyperparams hp = small_hp(Algo::kSeac);
  hp.is_clip = -1;
  one_line_error([&] { Learner::create(hp, box_shape(env), 1); }, "is_clip");
}

// is_clip tiny makes every weight ~0: SEAC's extra terms vanish and it moves
// like IAC (both action kinds).
TEST_CASE("learner: is_clip bounds the weights the update uses (tiny clip: SEAC moves like IAC)", "[agents][gaussian][learner]") {
  const Backend backend = GENERATE(Backend::kFast, Backend::kTorch);
  INFO(backend_name(backend));
  BoxEnv e1(3, 3, 5, 2, 2), e2(3, 3, 5, 2, 2), e3(3, 3, 5, 2, 2);
  Hyperparams hs = small_hp(Algo::kSeac, backend);
  hs.is_clip = 1e-30;
  auto seac = Learner::create(hs, box_shape(e1), 9);
  auto iac = Learner::create(small_hp(Algo::kIac, backend), box_shape(e2), 9);
  auto plain = Learner::create(small_hp(Algo::kSeac, backend), box_shape(e3), 9);
  seac->start(e1.obs.data());
  iac->start(e2.obs.data());
  plain->start(e3.obs.data());
  int s1 = 0, s2 = 0, s3 = 0;
  std::vector<UpdateStats> st1;
  run(*seac, e1, 8, &s1, &st1);
  run(*iac, e2, 8, &s2);
  run(*plain, e3, 8, &s3);
  const auto p1 = params_of(*seac), p2 = params_of(*iac), p3 = params_of(*plain);
  double d12 = 0, d13 = 0;
  for (std::size_t i = 0; i < p1.size(); ++i) {
    d12 = std::max(d12, static_cast<double>(std::fabs(p1[i] - p2[i])));
    d13 = std::max(d13, static_cast<double>(std::fabs(p1[i] - p3[i])));
  }
  CHECK(d12 < 1e-5);
  CHECK(d13 > 1e-4);
  // The statistics report the unclipped weights.
  CHECK(st1.back().importance_weight_max > 1e-3f);
  CHECK(st1.back().seac_value_loss[0] < 1e-20f);
}

TEST_CASE("gaussian learner: every algorithm improves a continuous contextual bandit", "[agents][gaussian][learner]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  INFO(algo_name(algo));
  const int N = 2, D = 4, A = 2;
  BoxEnv env(4, N, D, A, 21);
  Hyperparams hp = small_hp(algo);
  hp.num_processes = 4;
  hp.num_steps = 5;
  hp.lr = 3e-3;
  hp.gamma = 0;  // a bandit: each reward is its own return
  auto l = Learner::create(hp, box_shape(env), 2);
  const double before = greedy_loss(*l, N, D, A);
  std::vector<float> ls0(N * A);
  l->log_std(ls0.data());
  l->start(env.obs.data());
  int s = 0;
  std::vector<UpdateStats> stats;
  const auto actions = run(*l, env, 3000, &s, &stats);
  const double after = greedy_loss(*l, N, D, A);
  INFO("greedy squared error before " << before << " after " << after);
  // Targets are uniform in [-1, 1]^2, so predicting 0 scores 2/3.
  CHECK(before > 0.5);
  CHECK(after < 0.1 * before);
  // Sampled rewards improve too: the policy narrows around the targets.
  std::vector<float> ls(N * A);
  l->log_std(ls.data());
  for (int i = 0; i < N * A; ++i) CHECK(ls[i] < ls0[i] - 0.2f);
  if (algo == Algo::kSeac) CHECK(stats.back().importance_weight_mean > 0.f);
}
