// The SEAC / IAC / SNAC losses and gradients on tiny hand-built batches, for
// both backends (the LibTorch reference and the fast hand-written one).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "agents/net.h"
#include "tests/agents/test_util.h"

using namespace seac::agents;
using namespace seac::agents::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// Two agents, obs 1, hidden 1, 2 actions, one sample each (B = 1).
// Canonical layout per net: w1a b1a w2a b2a w1c b1c w2c b2c wv bv wp0 wp1 bp0 bp1.
// net 0: actor a2 = x, logits (x, -x); critic V = 0.5 x + 0.1
// net 1: actor a2 = 2x + 0.1, logits (x + 0.25, 2x + 0.1); critic V = 2x
const std::vector<float> kParams = {1, 0,   1, 0, 1, 0, 1, 0, 0.5f, 0.1f, 1,    -1, 0,    0,
                                    2, 0.1f, 1, 0, 1, 0, 2, 0, 1,    0,    0.5f, 1,  0.2f, 0};
// agent 0: o = 1.0, a = 0, R = 1.0, recorded pi_0(a|o) = 0.5
// agent 1: o = 0.5, a = 1, R = 2.0, recorded pi_1(a|o) = 0.4
const std::vector<float> kObs = {1.0f, 0.5f};
const std::vector<int> kActions = {0, 1};
const std::vector<float> kReturns = {1.0f, 2.0f};
const std::vector<float> kOldLogp = {std::log(0.5f), std::log(0.4f)};

UpdateBatch tiny_batch(Algo algo, float lambda) {
  UpdateBatch b;
  b.algo = algo;
  b.num_agents = 2;
  b.batch = 1;
  b.obs = kObs.data();
  b.actions = kActions.data();
  b.old_logp = kOldLogp.data();
  b.returns = kReturns.data();
  b.value_coef = 0.5f;
  b.entropy_coef = 0.01f;
  b.seac_coef = lambda;
  return b;
}

}  // namespace

TEST_CASE("SEAC loss and gradient on a hand-built batch", "[agents][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  INFO("backend " << backend_name(which));
  const NetShape shape{1, 1, 2};
  auto net = make(which, 2, shape, 2);
  REQUIRE(net->layout().count == 14);
  net->set_params(kParams.data());
  const UpdateBatch b = tiny_batch(Algo::kSeac, 1.0f);
  UpdateStats st = empty_stats(2);
  std::vector<float> grads(28), losses(2);
  net->loss_and_grad(b, st, grads.data(), losses.data());

  // Agent 0 on its own sample: logits (1, -1), pi(0) = 1/(1+e^-2) = 0.880797,
  // log pi = -0.126928; V = 0.6, adv = 0.4.
  //   policy = 0.4 * 0.126928 = 0.0507712, value = 0.16,
  //   entropy = 0.880797*0.126928 + 0.119203*2.126928 = 0.365334.
  // On agent 1's sample: logits (0.5, -0.5), pi(1) = 1/(1+e) = 0.268941,
  //   w = 0.268941 / (0.4 + 1e-7) = 0.672353; V_0 = 0.35, adv = 1.65;
  //   seac_policy = 0.672353 * 1.313262 * 1.65 = 1.456910,
  //   seac_value = 0.672353 * 1.65^2 = 1.830482.
  // total = 0.0507712 + 0.5*0.16 - 0.01*0.365334 + 1.456910 + 0.5*1.830482 = 2.499269
  CHECK_THAT(st.policy_loss[0], WithinAbs(0.0507712, 1e-6));
  CHECK_THAT(st.value_loss[0], WithinAbs(0.16, 1e-6));
  CHECK_THAT(st.entropy[0], WithinAbs(0.365334, 1e-6));
  CHECK_THAT(st.seac_policy_loss[0], WithinAbs(1.456910, 1e-5));
  CHECK_THAT(st.seac_value_loss[0], WithinAbs(1.830482, 1e-5));
  CHECK_THAT(losses[0], WithinAbs(2.499269, 1e-5));
  // Agent 1: own adv = 2 - 1 = 1, policy 0.533382, value 1, entropy 0.678066;
  // agent 0's sample: w = 0.598866, adv = 1 - 2 = -1; seac_policy -0.722151,
  // seac_value 0.598866; total 0.603883.
  CHECK_THAT(st.policy_loss[1], WithinAbs(0.533382, 1e-5));
  CHECK_THAT(st.value_loss[1], WithinAbs(1.0, 1e-5));
  CHECK_THAT(st.entropy[1], WithinAbs(0.678066, 1e-5));
  CHECK_THAT(st.seac_policy_loss[1], WithinAbs(-0.722151, 1e-5));
  CHECK_THAT(st.seac_value_loss[1], WithinAbs(0.598866, 1e-5));
  CHECK_THAT(losses[1], WithinAbs(0.603883, 1e-5));
  // w over both pairs: 0.672353 and 0.598866.
  CHECK_THAT(st.importance_weight_mean, WithinAbs((0.672353 + 0.598866) / 2, 1e-5));
  CHECK_THAT(st.importance_weight_min, WithinAbs(0.598866, 1e-5));
  CHECK_THAT(st.importance_weight_max, WithinAbs(0.672353, 1e-5));

  // Gradients by central differences of the loss (importance weights and
  // advantages in the policy terms held fixed), computed outside the project.
  const std::vector<double> want = {
      0.7198614,  1.530885,   0.7198614,  1.530885,   -0.4773458, -0.7546915, -0.4773458,
      -0.7546915, -0.9546915, -1.509383,  0.3599307,  -0.3599307, 0.7654427,  -0.7654427,
      -0.3129062, -0.4160396, -0.6674164, -0.4160396, 0.1977312,  -0.8022688, 0.0988656,
      -0.4011344, 0.1977312,  -0.4011344, 1.334833,   -1.334833,  0.8320792,  -0.8320792};
  const std::vector<ParamTensor> tensors = net->layout().tensors();
  std::vector<std::string> names(14);
  for (const ParamTensor& t : tensors)
    for (int j = 0; j < t.size(); ++j) names[t.offset + j] = t.name;
  for (std::size_t i = 0; i < want.size(); ++i) {
    INFO("net " << i / 14 << " parameter " << names[i % 14]);
    CHECK_THAT(grads[i], WithinAbs(want[i], 2e-5));
  }
}

TEST_CASE("SEAC lambda scales only the other agents' terms", "[agents][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  const NetShape shape{1, 1, 2};
  auto net = make(which, 2, shape, 2);
  net->set_params(kParams.data());
  std::vector<float> g1(28), g0(28), gh(28), l1(2), l0(2), lh(2);
  UpdateStats st = empty_stats(2);
  net->loss_and_grad(tiny_batch(Algo::kSeac, 1.0f), st, g1.data(), l1.data());
  net->loss_and_grad(tiny_batch(Algo::kSeac, 0.0f), st, g0.data(), l0.data());
  net->loss_and_grad(tiny_batch(Algo::kSeac, 0.5f), st, gh.data(), lh.data());
  // The loss is linear in lambda.
  for (int i = 0; i < 28; ++i) CHECK_THAT(gh[i], WithinAbs(0.5 * (g0[i] + g1[i]), 1e-5));
  // lambda 0: agent 0's loss is its own A2C loss 0.0507712 + 0.08 - 0.00365334.
  CHECK_THAT(l0[0], WithinAbs(0.0507712 + 0.08 - 0.00365334, 1e-6));
  // IAC equals SEAC with lambda 0 and reports no SEAC terms.
  std::vector<float> gi(28), li(2);
  net->loss_and_grad(tiny_batch(Algo::kIac, 1.0f), st, gi.data(), li.data());
  for (int i = 0; i < 28; ++i) CHECK_THAT(gi[i], WithinAbs(g0[i], 1e-6));
  CHECK(st.seac_policy_loss[0] == 0.f);
  CHECK(st.seac_value_loss[1] == 0.f);
  CHECK(st.importance_weight_mean == 0.f);
}

TEST_CASE("IAC never evaluates a network on another agent's data", "[agents][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  const NetShape shape{1, 1, 2};
  auto net = make(which, 2, shape, 2);
  net->set_params(kParams.data());
  // Agent 1's observation is NaN: under IAC only agent 1's own loss sees it.
  const std::vector<float> obs = {1.0f, std::numeric_limits<float>::quiet_NaN()};
  UpdateBatch b = tiny_batch(Algo::kIac, 1.0f);
  b.obs = obs.data();
  std::vector<float> g(28), l(2);
  UpdateStats st = empty_stats(2);
  net->loss_and_grad(b, st, g.data(), l.data());
  CHECK(std::isfinite(l[0]));
  CHECK_FALSE(std::isfinite(l[1]));
  b.algo = Algo::kSeac;
  net->loss_and_grad(b, st, g.data(), l.data());
  CHECK_FALSE(std::isfinite(l[0]));
  // update() refuses, naming the agent, and leaves the parameters alone.
  std::vector<float> before(28), after(28);
  net->get_params(before.data());
  b.algo = Algo::kIac;
  CHECK_THROWS_WITH(net->update(b, st), Catch::Matchers::Contains("agent 1"));
  net->get_params(after.data());
  CHECK(before == after);
}

TEST_CASE("SNAC: one network, gradient is the sum of every agent's own loss", "[agents][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  const NetShape shape{1, 1, 2};
  auto shared = make(which, 1, shape, 2);
  REQUIRE(shared->num_nets() == 1);
  shared->set_params(kParams.data());  // net 0's parameters
  std::vector<float> g(14), l(1);
  UpdateStats st = empty_stats(2);
  shared->loss_and_grad(tiny_batch(Algo::kSnac, 1.0f), st, g.data(), l.data());
  // Agent 1's sample under net 0: logits (0.5, -0.5), a = 1, log pi = -1.313262,
  // V = 0.35, adv = 1.65: policy 2.166882, value 2.7225, entropy 0.582203.
  CHECK_THAT(st.policy_loss[1], WithinAbs(2.166882, 1e-5));
  CHECK_THAT(st.value_loss[1], WithinAbs(2.7225, 1e-5));
  CHECK_THAT(st.entropy[1], WithinAbs(0.582203, 1e-5));
  CHECK_THAT(l[0], WithinAbs(0.0507712 + 0.08 - 0.00365334 + 2.166882 + 1.36125 - 0.00582203, 1e-5));
  // The same as IAC with both agents holding a copy of the shared network.
  auto copies = make(which, 2, shape, 2);
  std::vector<float> twice(28);
  for (int i = 0; i < 14; ++i) twice[i] = twice[14 + i] = kParams[i];
  copies->set_params(twice.data());
  std::vector<float> gi(28), li(2);
  copies->loss_and_grad(tiny_batch(Algo::kIac, 1.0f), st, gi.data(), li.data());
  for (int i = 0; i < 14; ++i) CHECK_THAT(g[i], WithinAbs(gi[i] + gi[14 + i], 1e-5));
}

// SNAC's loss scale is the sum over agents of each agent's mean loss (not one
// mean over all agents' samples): it is SEAC's loss at lambda = 1 when every
// agent holds the shared network, where every importance weight is 1. So
// SNAC and SEAC differ in sharing only, and max_grad_norm clips gradients of
// the same scale. (SEAC's entropy term is of the agent's own samples only,
// hence entropy_coef 0 here.)
TEST_CASE("SNAC: its loss is SEAC's at lambda 1 when every agent holds the shared network", "[agents][loss]") {
  const Backend which = GENERATE(Backend::kFast, Backend::kTorch);
  INFO("backend " << backend_name(which));
  const NetShape shape{1, 1, 2};
  // Behaviour log-probabilities of the shared network (net 0 of kParams):
  // agent 0 (o = 1, a = 0): logits (1, -1); agent 1 (o = 0.5, a = 1): logits (0.5, -0.5).
  const std::vector<float> shared_logp = {-std::log1p(std::exp(-2.0f)), -1.0f - std::log1p(std::exp(-1.0f))};
  auto batch = [&](Algo algo) {
    UpdateBatch b = tiny_batch(algo, 1.0f);
    b.entropy_coef = 0;
    b.old_logp = shared_logp.data();
    return b;
  };
  auto shared = make(which, 1, shape, 2);
  shared->set_params(kParams.data());
  std::vector<float> g(14), l(1);
  UpdateStats st = empty_stats(2);
  shared->loss_and_grad(batch(Algo::kSnac), st, g.data(), l.data());

  auto copies = make(which, 2, shape, 2);
  std::vector<float> twice(28);
  for (int i = 0; i < 14; ++i) twice[i] = twice[14 + i] = kParams[i];
  copies->set_params(twice.data());
  std::vector<float> gs(28), ls(2);
  UpdateStats sst = empty_stats(2);
  copies->loss_and_grad(batch(Algo::kSeac), sst, gs.data(), ls.data());
  // Weights pi/(pi_old + 1e-7) are 1 up to the epsilon.
  CHECK_THAT(l[0], WithinAbs(ls[0], 1e-5));
  CHECK_THAT(l[0], WithinAbs(ls[1], 1e-5));
  for (int i = 0; i < 14; ++i) {
    CHECK_THAT(g[i], WithinAbs(gs[i], 1e-5));
    CHECK_THAT(g[i], WithinAbs(gs[14 + i], 1e-5));
  }
}

TEST_CASE("fast backend equals the LibTorch reference on random networks", "[agents][loss]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac);
  const bool per_net = GENERATE(false, true);
  if (per_net && algo != Algo::kSeac) return;
  INFO("algo " << algo_name(algo) << " per-net returns " << per_net);
  const int N = 3, B = 10;
  const NetShape shape{7, 16, 5};
  const int nets = algo == Algo::kSnac ? 1 : N;
  auto fast = make(Backend::kFast, nets, shape, N * B);
  auto ref = make(Backend::kTorch, nets, shape, N * B);
  const ParamLayout& L = fast->layout();
  std::vector<float> params(static_cast<std::size_t>(nets) * L.count);
  LearnerRng rng(42);
  for (int n = 0; n < nets; ++n) init_params(L, rng, params.data() + n * L.count);
  // Bigger policy-head weights than the 0.01-gain init so that the policy
  // gradients are not tiny.
  for (int n = 0; n < nets; ++n)
    for (int i = 0; i < shape.actions * shape.hidden; ++i) params[n * L.count + L.wp + i] *= 50.f;
  fast->set_params(params.data());
  ref->set_params(params.data());

  std::mt19937 gen(7);
  std::normal_distribution<float> normal;
  std::vector<float> obs(static_cast<std::size_t>(N) * B * shape.obs), old_logp(N * B),
      returns(static_cast<std::size_t>(nets) * N * B);
  std::vector<int> actions(N * B);
  for (auto& x : obs) x = normal(gen);
  for (auto& x : returns) x = normal(gen);
  for (int i = 0; i < N * B; ++i) {
    actions[i] = static_cast<int>(gen() % shape.actions);
    old_logp[i] = std::log(0.05f + 0.3f * static_cast<float>(gen() % 100) / 100.f);
  }
  UpdateBatch b;
  b.algo = algo;
  b.num_agents = N;
  b.batch = B;
  b.obs = obs.data();
  b.actions = actions.data();
  b.old_logp = old_logp.data();
  b.returns = returns.data();
  b.per_net_returns = per_net;
  b.max_grad_norm = 0.5f;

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
  for (int k = 0; k < N; ++k) {
    CHECK_THAT(sf.policy_loss[k], WithinAbs(sr.policy_loss[k], 1e-5));
    CHECK_THAT(sf.value_loss[k], WithinAbs(sr.value_loss[k], 1e-5));
    CHECK_THAT(sf.entropy[k], WithinAbs(sr.entropy[k], 1e-5));
    CHECK_THAT(sf.seac_policy_loss[k], WithinAbs(sr.seac_policy_loss[k], 1e-5));
    CHECK_THAT(sf.seac_value_loss[k], WithinAbs(sr.seac_value_loss[k], 1e-5));
  }
  CHECK_THAT(sf.importance_weight_mean, WithinAbs(sr.importance_weight_mean, 1e-5));

  // Three optimiser steps (clipping, Adam) agree too.
  for (int step = 0; step < 3; ++step) {
    fast->update(b, sf);
    ref->update(b, sr);
    for (int k = 0; k < N; ++k) CHECK_THAT(sf.grad_norm[k], WithinRel(sr.grad_norm[k], 1e-4f));
  }
  check_same_params_and_adam(*fast, *ref, max_g, 3);
}

TEST_CASE("acting forward: fast equals LibTorch", "[agents][loss]") {
  const NetShape shape{5, 8, 3};
  auto fast = make(Backend::kFast, 2, shape, 4);
  auto ref = make(Backend::kTorch, 2, shape, 4);
  std::vector<float> params(2 * fast->layout().count);
  LearnerRng rng(1);
  init_params(fast->layout(), rng, params.data());
  init_params(fast->layout(), rng, params.data() + fast->layout().count);
  fast->set_params(params.data());
  ref->set_params(params.data());
  std::vector<float> obs(9 * 5);  // more rows than the fast buffers hold
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.7f * static_cast<float>(i));
  std::vector<float> zf(27), zr(27), vf(9), vr(9), v2(9);
  fast->forward(1, obs.data(), 9, zf.data(), vf.data());
  ref->forward(1, obs.data(), 9, zr.data(), vr.data());
  fast->values(1, obs.data(), 9, v2.data());
  for (int i = 0; i < 27; ++i) CHECK_THAT(zf[i], WithinAbs(zr[i], 1e-6));
  for (int i = 0; i < 9; ++i) {
    CHECK_THAT(vf[i], WithinAbs(vr[i], 1e-5));
    CHECK(v2[i] == vf[i]);
  }
}

TEST_CASE("orthogonal init: rows orthonormal times gain, biases zero", "[agents][init]") {
  const NetShape shape{71, 64, 5};
  const ParamLayout L(shape);
  std::vector<float> p(L.count, 7.f);
  LearnerRng rng(3);
  init_params(L, rng, p.data());
  for (const ParamTensor& t : L.tensors()) {
    INFO(t.name);
    if (t.cols == 0) {
      for (int i = 0; i < t.rows; ++i) CHECK(p[t.offset + i] == 0.f);
      continue;
    }
    const double gain = t.name == "dist.linear.weight" ? 0.01 : std::sqrt(2.0);
    // W W^T = gain^2 I when rows <= cols, W^T W = gain^2 I otherwise.
    const bool wide = t.rows <= t.cols;
    const int n = wide ? t.rows : t.cols, len = wide ? t.cols : t.rows;
    for (int a = 0; a < n; ++a)
      for (int c = 0; c < n; ++c) {
        double dot = 0;
        for (int k = 0; k < len; ++k) {
          const float x = wide ? p[t.offset + a * t.cols + k] : p[t.offset + k * t.cols + a];
          const float y = wide ? p[t.offset + c * t.cols + k] : p[t.offset + k * t.cols + c];
          dot += static_cast<double>(x) * y;
        }
        CHECK_THAT(dot, WithinAbs(a == c ? gain * gain : 0.0, 1e-5 * (1 + gain * gain)));
      }
  }
  // Another seed gives other weights.
  std::vector<float> q(L.count);
  LearnerRng rng2(4);
  init_params(L, rng2, q.data());
  CHECK(p != q);
}

TEST_CASE("fast backend equals the LibTorch reference at RWARE size", "[agents][loss]") {
  // rware-tiny-4ag: 4 agents, obs 71, hidden 64, 5 actions, 5 steps x 4 envs.
  const int N = 4, B = 20;
  const NetShape shape{71, 64, 5};
  auto fast = make(Backend::kFast, N, shape, N * B);
  auto ref = make(Backend::kTorch, N, shape, N * B);
  const ParamLayout& L = fast->layout();
  std::vector<float> params(static_cast<std::size_t>(N) * L.count);
  LearnerRng rng(5);
  for (int n = 0; n < N; ++n) init_params(L, rng, params.data() + n * L.count);
  fast->set_params(params.data());
  ref->set_params(params.data());
  std::mt19937 gen(9);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<float> obs(static_cast<std::size_t>(N) * B * shape.obs), old_logp(N * B), returns(N * B);
  std::vector<int> actions(N * B);
  for (auto& x : obs) x = u(gen) < 0.3f ? 1.f : 0.f;
  for (int i = 0; i < N * B; ++i) {
    returns[i] = 2.f * u(gen);
    actions[i] = static_cast<int>(gen() % shape.actions);
    old_logp[i] = std::log(0.2f);
  }
  UpdateBatch b;
  b.algo = Algo::kSeac;
  b.num_agents = N;
  b.batch = B;
  b.obs = obs.data();
  b.actions = actions.data();
  b.old_logp = old_logp.data();
  b.returns = returns.data();
  UpdateStats sf = empty_stats(N), sr = empty_stats(N);
  for (int step = 0; step < 5; ++step) {
    fast->update(b, sf);
    ref->update(b, sr);
    for (int k = 0; k < N; ++k) {
      CHECK_THAT(sf.grad_norm[k], WithinRel(sr.grad_norm[k], 1e-4f));
      CHECK_THAT(sf.value_loss[k], WithinRel(sr.value_loss[k], 1e-4f));
      CHECK_THAT(sf.seac_value_loss[k], WithinRel(sr.seac_value_loss[k], 1e-4f));
    }
  }
  std::vector<float> pf(params.size()), pr(params.size());
  fast->get_params(pf.data());
  ref->get_params(pr.data());
  double max_diff = 0, max_moved = 0;
  for (std::size_t i = 0; i < pf.size(); ++i) {
    max_diff = std::max(max_diff, static_cast<double>(std::fabs(pf[i] - pr[i])));
    max_moved = std::max(max_moved, static_cast<double>(std::fabs(pr[i] - params[i])));
  }
  CHECK(max_moved > 1e-3);  // 5 Adam steps of lr 3e-4 moved the parameters
  CHECK(max_diff < 1e-5);
}
