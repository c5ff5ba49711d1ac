// agents/actor_layers: one agent's actor as dense layers computes the
// learner's own head (logits or Gaussian means), for every agent, and
// refuses an agent out of range.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "agents/actor_layers.h"
#include "agents/learner.h"

using namespace seac::agents;

TEST_CASE("actor_layers: the dense layers give the learner's head for each agent", "[agents][actor_layers]") {
  const bool continuous = GENERATE(false, true);
  const Algo algo = GENERATE(Algo::kIac, Algo::kSnac);
  INFO((continuous ? "continuous " : "discrete ") << algo_name(algo));
  const int N = 3, D = 6, H = 4;
  Hyperparams hp;
  hp.algo = algo;
  hp.num_processes = 1;
  hp.hidden = 8;
  LearnerShape shape{N, D, continuous ? 0 : H, 1};
  if (continuous) shape.action_dim = H;
  auto l = Learner::create(hp, shape, 7);
  std::vector<float> obs(N * D), head(N * H), values(N);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.7f * static_cast<float>(i) + 0.3f);
  l->forward_eval(obs.data(), 1, head.data(), values.data());
  for (int a = 0; a < N; ++a) {
    const std::vector<DenseLayer> layers = actor_layers(*l, a);
    REQUIRE(layers.size() == 3);
    CHECK(layers[0].in == D);
    CHECK(layers[2].out == H);
    std::vector<float> x(obs.begin() + a * D, obs.begin() + (a + 1) * D);
    for (std::size_t k = 0; k < layers.size(); ++k) {
      const DenseLayer& L = layers[k];
      std::vector<float> y(L.bias);
      for (int o = 0; o < L.out; ++o)
        for (int i = 0; i < L.in; ++i) y[o] += L.weight[static_cast<std::size_t>(o) * L.in + i] * x[i];
      if (k + 1 < layers.size())
        for (float& v : y) v = v > 0 ? v : 0;
      x = y;
    }
    for (int j = 0; j < H; ++j) CHECK(x[j] == Approx(head[a * H + j]).margin(1e-5));
  }
  CHECK_THROWS_WITH(actor_layers(*l, N), Catch::Contains("agent 3 is out of range"));
}
