// TorchScript export (agents/torchscript.*): the exported module computes
// what the learner computes, for Categorical and diagonal-Gaussian policies,
// and takes an action mask as an input.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <unistd.h>

#include <torch/script.h>

#include "agents/learner.h"
#include "agents/torchscript.h"

using namespace seac::agents;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

TEST_CASE("torchscript: export matches the learner (discrete and continuous)", "[agents][torchscript]") {
  const bool continuous = GENERATE(false, true);
  const Algo algo = GENERATE(Algo::kSeac, Algo::kSnac);
  INFO((continuous ? "continuous " : "discrete ") << algo_name(algo));
  const int N = 2, D = 5, E = 3, H = continuous ? 2 : 4;
  Hyperparams hp;
  hp.algo = algo;
  hp.num_processes = E;
  hp.num_steps = 2;
  hp.hidden = 8;
  LearnerShape shape{N, D, continuous ? 0 : H, E};
  if (continuous) shape.action_dim = H;
  auto l = Learner::create(hp, shape, 4);
  // Two updates so that log_std and the head are away from their init.
  std::vector<float> obs(E * N * D), rew(E * N, 0.5f);
  std::vector<std::uint8_t> ended(E, 0), trunc(E, 0);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.3f * static_cast<float>(i));
  l->start(obs.data());
  std::vector<int> ia(E * N);
  std::vector<float> fa(E * N * H);
  for (int t = 0; t < 4; ++t) {
    if (continuous)
      l->act(fa.data());
    else
      l->act(ia.data());
    for (int i = 0; i < E * N; ++i) rew[i] = continuous ? -fa[i * H] * fa[i * H] : (ia[i] == 1 ? 1.f : 0.f);
    l->observe(obs.data(), rew.data(), ended.data(), trunc.data());
    if (t % 2 == 1) l->update();
  }
  const std::string path = "/tmp/seac_torchscript_test_" + std::to_string(::getpid()) + ".pt";
  export_torchscript(*l, path);
  torch::jit::Module m = torch::jit::load(path);
  std::remove(path.c_str());
  CHECK(m.attr("num_agents").toInt() == N);
  CHECK(m.attr("obs_size").toInt() == D);
  CHECK(m.attr("num_actions").toInt() == (continuous ? 0 : H));
  CHECK(m.attr("action_dim").toInt() == (continuous ? H : 0));
  CHECK(m.hasattr("log_std") == continuous);

  const int n = 3;
  std::vector<float> x(n * N * D);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::cos(0.7f * static_cast<float>(i));
  std::vector<float> head(n * N * H), values(n * N);
  l->forward_eval(x.data(), n, head.data(), values.data());
  torch::NoGradGuard guard;
  const torch::Tensor in = torch::from_blob(x.data(), {n, N, D}, torch::kFloat32).clone();
  const auto out = m.forward({in}).toTuple();
  const torch::Tensor h = out->elements()[0].toTensor().contiguous();
  const torch::Tensor v = out->elements()[1].toTensor().contiguous();
  REQUIRE(h.sizes() == torch::IntArrayRef({n, N, H}));
  REQUIRE(v.sizes() == torch::IntArrayRef({n, N}));
  for (int i = 0; i < n * N * H; ++i) CHECK_THAT(h.data_ptr<float>()[i], WithinAbs(head[i], 1e-5));
  for (int i = 0; i < n * N; ++i) CHECK_THAT(v.data_ptr<float>()[i], WithinAbs(values[i], 1e-5));
  // agent_forward for agent 1 gives the same rows.
  const auto one = m.get_method("agent_forward")({1, in.select(1, 1).contiguous()}).toTuple();
  const torch::Tensor h1 = one->elements()[0].toTensor().contiguous();
  for (int r = 0; r < n; ++r)
    for (int j = 0; j < H; ++j) CHECK_THAT(h1[r][j].item<float>(), WithinAbs(head[(r * N + 1) * H + j], 1e-5));
  if (continuous) {
    std::vector<float> ls(N * H);
    l->log_std(ls.data());
    const torch::Tensor t = m.attr("log_std").toTensor().contiguous();
    REQUIRE(t.sizes() == torch::IntArrayRef({N, H}));
    for (int i = 0; i < N * H; ++i) CHECK(t.data_ptr<float>()[i] == ls[i]);
    CHECK(ls[0] != 0.f);
  }
}

TEST_CASE("torchscript: the action mask is an input that sets unavailable logits to -inf", "[agents][torchscript][mask]") {
  const int N = 2, D = 4, E = 2, A = 5;
  Hyperparams hp;
  hp.num_processes = E;
  hp.num_steps = 2;
  hp.hidden = 8;
  LearnerShape shape{N, D, A, E};
  shape.action_masks = true;
  auto l = Learner::create(hp, shape, 9);
  const std::string path = "/tmp/seac_torchscript_mask_test_" + std::to_string(::getpid()) + ".pt";
  export_torchscript(*l, path);
  torch::jit::Module m = torch::jit::load(path);
  std::remove(path.c_str());
  CHECK(m.attr("action_masks").toBool());

  const int n = 3;
  std::vector<float> x(n * N * D);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::cos(0.9f * static_cast<float>(i));
  std::vector<std::uint8_t> mask(n * N * A);
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = (i % 3 != 1) ? 1 : 0;
  std::vector<float> head(n * N * A), values(n * N);
  l->forward_eval(x.data(), n, head.data(), values.data());
  std::vector<int> greedy(n * N);
  l->act_eval(x.data(), n, greedy.data(), true, mask.data());
  torch::NoGradGuard guard;
  const torch::Tensor in = torch::from_blob(x.data(), {n, N, D}, torch::kFloat32).clone();
  const torch::Tensor mk = torch::from_blob(mask.data(), {n, N, A}, torch::kUInt8).clone();
  const torch::Tensor h = m.forward({in, mk}).toTuple()->elements()[0].toTensor().contiguous();
  for (int i = 0; i < n * N * A; ++i) {
    if (mask[i])
      CHECK_THAT(h.data_ptr<float>()[i], WithinAbs(head[i], 1e-5));
    else
      CHECK(std::isinf(h.data_ptr<float>()[i]));
  }
  // Its argmax is the learner's greedy masked action; a bool mask works too.
  const torch::Tensor best = h.argmax(2).contiguous();
  for (int i = 0; i < n * N; ++i) CHECK(best.data_ptr<std::int64_t>()[i] == greedy[i]);
  const torch::Tensor hb = m.get_method("actor")({in, mk.to(torch::kBool)}).toTensor();
  CHECK(torch::equal(hb, h));
  // Without a mask the head is the raw logits.
  const torch::Tensor raw = m.forward({in}).toTuple()->elements()[0].toTensor().contiguous();
  for (int i = 0; i < n * N * A; ++i) CHECK_THAT(raw.data_ptr<float>()[i], WithinAbs(head[i], 1e-5));
  // A mask of another shape is refused.
  CHECK_THROWS_WITH(m.forward({in, mk.narrow(2, 0, 2)}), Contains("shape"));
}
