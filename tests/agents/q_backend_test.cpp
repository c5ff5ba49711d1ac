// The Q-learners' (IQL / SEQL) network backends: the LibTorch reference
// against a double-precision hand computation of the DQN targets, losses,
// gradient, one clipped Adam step and the soft update; the fast backend
// against the reference (Q-values, losses, gradients, parameters and Adam
// state over several updates); non-finite rewards; init_q_params.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "agents/net.h"
#include "agents/q_net.h"
#include "agents/rng.h"

using namespace seac::agents;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

const Targets kAllTargets[] = {Targets::kSimple, Targets::kDouble, Targets::kOurDouble, Targets::kOurClipped};

// R random transitions: observations standard normal, actions uniform,
// rewards standard normal, about a third of the rows episode ends.
struct QData {
  int R;
  std::vector<float> obs, rewards, next_obs, dones;
  std::vector<int> actions;
  QData(int rows, const QShape& s, unsigned seed) : R(rows) {
    std::mt19937 gen(seed);
    std::normal_distribution<float> normal;
    std::uniform_int_distribution<int> act(0, s.actions - 1);
    std::bernoulli_distribution done(0.35);
    obs.resize(static_cast<std::size_t>(R) * s.obs);
    next_obs.resize(obs.size());
    for (auto& x : obs) x = normal(gen);
    for (auto& x : next_obs) x = normal(gen);
    for (int r = 0; r < R; ++r) {
      actions.push_back(act(gen));
      rewards.push_back(normal(gen));
      dones.push_back(done(gen) ? 1.f : 0.f);
    }
  }
  QBatch batch(Targets t, bool done_mask, int own_begin, int own_end, float lambda) const {
    QBatch b;
    b.rows = R;
    b.obs = obs.data();
    b.actions = actions.data();
    b.rewards = rewards.data();
    b.next_obs = next_obs.data();
    b.dones = dones.data();
    b.own_begin = own_begin;
    b.own_end = own_end;
    b.lambda = lambda;
    b.gamma = 0.99f;
    b.done_mask = done_mask;
    b.targets = t;
    b.max_grad_norm = 0.5f;
    return b;
  }
};

// `nets` networks of init_q_params, each from its own generator.
std::vector<float> random_q_params(const QLayout& L, int nets, std::uint64_t seed) {
  std::vector<float> p(static_cast<std::size_t>(nets) * L.count);
  for (int n = 0; n < nets; ++n) {
    LearnerRng rng(seed * 1000 + static_cast<std::uint64_t>(n));
    init_q_params(L, rng, p.data() + static_cast<long>(n) * L.count);
  }
  return p;
}

// ---------------------------------------------------------------------------
// The double-precision reference: forward of one row with the activations
// kept for the backward pass.
struct Fwd {
  std::vector<double> z1, a1, z2, a2, q;
};

Fwd hand_forward(const QLayout& L, const float* p, const float* x) {
  const int D = L.shape.obs, H = L.shape.hidden, A = L.shape.actions;
  Fwd f;
  f.z1.assign(H, 0);
  f.a1.assign(H, 0);
  f.z2.assign(H, 0);
  f.a2.assign(H, 0);
  f.q.assign(A, 0);
  for (int h = 0; h < H; ++h) {
    double s = p[L.b1 + h];
    for (int d = 0; d < D; ++d) s += static_cast<double>(p[L.w1 + h * D + d]) * x[d];
    f.z1[h] = s;
    f.a1[h] = s > 0 ? s : 0;
  }
  for (int h = 0; h < H; ++h) {
    double s = p[L.b2 + h];
    for (int k = 0; k < H; ++k) s += static_cast<double>(p[L.w2 + h * H + k]) * f.a1[k];
    f.z2[h] = s;
    f.a2[h] = s > 0 ? s : 0;
  }
  for (int a = 0; a < A; ++a) {
    double s = p[L.b3 + a];
    for (int k = 0; k < H; ++k) s += static_cast<double>(p[L.w3 + a * H + k]) * f.a2[k];
    f.q[a] = s;
  }
  return f;
}

int first_argmax(const std::vector<double>& q, bool last_of_equal = false) {
  int best = 0;
  for (int a = 1; a < static_cast<int>(q.size()); ++a)
    if (q[a] > q[best] || (last_of_equal && q[a] == q[best])) best = a;
  return best;
}

// Over the available entries of mask `m` only (nullptr: all).
int first_argmax(const std::vector<double>& q, const std::uint8_t* m, bool last_of_equal = false) {
  if (!m) return first_argmax(q, last_of_equal);
  int best = -1;
  for (int a = 0; a < static_cast<int>(q.size()); ++a)
    if (m[a] && (best < 0 || q[a] > q[best] || (last_of_equal && q[a] == q[best]))) best = a;
  return best;
}
double max_of(const std::vector<double>& q, const std::uint8_t* m) {
  return m ? q[first_argmax(q, m)] : *std::max_element(q.begin(), q.end());
}

// y [R] for agent i's update (agents/q_net.h), networks [net][count]; with
// b.next_masks every max / argmax over the row's available actions only.
std::vector<double> hand_targets(const QLayout& L, int nets, int i, const QBatch& b, const std::vector<float>& online,
                                 const std::vector<float>& target, bool last_of_equal = false) {
  const int D = L.shape.obs, A = L.shape.actions;
  const auto net = [&](const std::vector<float>& p, int n) { return p.data() + static_cast<long>(n) * L.count; };
  std::vector<double> y(b.rows);
  for (int r = 0; r < b.rows; ++r) {
    const float* x = b.next_obs + r * D;
    const std::uint8_t* m = b.next_masks ? b.next_masks + r * A : nullptr;
    double boot = 0;
    switch (b.targets) {
      case Targets::kSimple: boot = max_of(hand_forward(L, net(target, i), x).q, m); break;
      case Targets::kDouble:
        boot = hand_forward(L, net(target, i), x)
                   .q[first_argmax(hand_forward(L, net(online, i), x).q, m, last_of_equal)];
        break;
      case Targets::kOurDouble:
        boot = hand_forward(L, net(online, i == 0 ? 1 : 0), x)
                   .q[first_argmax(hand_forward(L, net(online, i), x).q, m, last_of_equal)];
        break;
      case Targets::kOurClipped:
        boot = std::numeric_limits<double>::infinity();
        for (int j = 0; j < nets; ++j) boot = std::min(boot, max_of(hand_forward(L, net(online, j), x).q, m));
        break;
    }
    if (b.done_mask) boot *= 1.0 - b.dones[r];
    y[r] = b.rewards[r] + static_cast<double>(b.gamma) * boot;
  }
  return y;
}

struct HandLoss {
  double own = 0, other = 0, norm = 0;
  std::vector<double> grad;  // one network's canonical layout
};

// Both MSE terms of online network `p` against `y` and their gradient by
// backpropagation.
HandLoss hand_loss_grad(const QLayout& L, const float* p, const QBatch& b, const std::vector<double>& y) {
  const int D = L.shape.obs, H = L.shape.hidden;
  const int n_own = b.own_end - b.own_begin, n_other = b.rows - n_own;
  HandLoss out;
  out.grad.assign(L.count, 0.0);
  std::vector<double>& g = out.grad;
  for (int r = 0; r < b.rows; ++r) {
    const float* x = b.obs + r * D;
    const Fwd f = hand_forward(L, p, x);
    const int a = b.actions[r];
    const double e = f.q[a] - y[r];
    const bool own = r >= b.own_begin && r < b.own_end;
    double c;  // d loss / d q_r
    if (own) {
      out.own += e * e / n_own;
      c = 2 * e / n_own;
    } else {
      out.other += e * e / n_other;
      c = b.lambda * 2 * e / n_other;
    }
    std::vector<double> d2(H), d1(H, 0.0);
    for (int k = 0; k < H; ++k) {
      g[L.w3 + a * H + k] += c * f.a2[k];
      d2[k] = f.z2[k] > 0 ? c * p[L.w3 + a * H + k] : 0.0;
    }
    g[L.b3 + a] += c;
    for (int h = 0; h < H; ++h) {
      for (int k = 0; k < H; ++k) {
        g[L.w2 + h * H + k] += d2[h] * f.a1[k];
        d1[k] += d2[h] * p[L.w2 + h * H + k];
      }
      g[L.b2 + h] += d2[h];
    }
    for (int k = 0; k < H; ++k) {
      if (f.z1[k] <= 0) continue;
      for (int d = 0; d < D; ++d) g[L.w1 + k * D + d] += d1[k] * x[d];
      g[L.b1 + k] += d1[k];
    }
  }
  for (double v : g) out.norm += v * v;
  out.norm = std::sqrt(out.norm);
  return out;
}

struct State {
  std::vector<float> online, target, m, v;
  std::vector<std::int64_t> steps;
};

// The fast backend when `fast`, else the LibTorch reference, default Adam.
std::unique_ptr<QBackend> make_q(bool fast, int nets, const QShape& shape, int max_rows) {
  const AdamConfig adam;
  return fast ? make_fast_q_backend(nets, shape, adam, max_rows) : make_torch_q_backend(nets, shape, adam);
}

State state_of(const QBackend& q) {
  const std::size_t n = static_cast<std::size_t>(q.num_nets()) * q.layout().count;
  State s{std::vector<float>(n), std::vector<float>(n), std::vector<float>(n), std::vector<float>(n),
          std::vector<std::int64_t>(static_cast<std::size_t>(q.num_nets()))};
  q.get_params(s.online.data(), s.target.data());
  q.get_optim(s.m.data(), s.v.data(), s.steps.data());
  return s;
}

double max_abs(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m = std::max(m, static_cast<double>(std::fabs(x)));
  return m;
}

void check_stats(const QStats& f, const QStats& r) {
  CHECK_THAT(f.own_loss, WithinAbs(r.own_loss, 2e-5 * (1e-2 + r.own_loss)));
  CHECK_THAT(f.other_loss, WithinAbs(r.other_loss, 2e-5 * (1e-2 + r.other_loss)));
  CHECK_THAT(f.grad_norm, WithinAbs(r.grad_norm, 2e-5 * (1e-2 + r.grad_norm)));
}

}  // namespace

// ---------------------------------------------------------------------------

TEST_CASE("Q backends: layout, parameter order and get/set round trips", "[agents][q_backend]") {
  const QShape shape{9, 128, 5};
  const QLayout L(shape);
  CHECK(L.count == 128 * 9 + 128 + 128 * 128 + 128 + 5 * 128 + 5);
  const auto t = L.tensors();
  REQUIRE(t.size() == 6);
  int at = 0;
  for (const ParamTensor& p : t) {
    CHECK(p.offset == at);
    at += p.size();
  }
  CHECK(at == L.count);
  CHECK(t[0].name == "fc1.weight");
  CHECK(t[5].name == "fc3.bias");

  for (int which = 0; which < 2; ++which) {
    INFO((which ? "fast" : "torch"));
    const int nets = 3;
    auto q = make_q(which == 1, nets, shape, 16);
    REQUIRE(q->num_nets() == nets);
    REQUIRE(q->layout().count == L.count);
    const std::vector<float> on = random_q_params(L, nets, 1), tg = random_q_params(L, nets, 2);
    q->set_params(on.data(), tg.data());
    State s = state_of(*q);
    CHECK(s.online == on);
    CHECK(s.target == tg);
    CHECK(s.steps == std::vector<std::int64_t>(nets, 0));
    CHECK(max_abs(s.m) == 0);
    CHECK(max_abs(s.v) == 0);
    // Adam state round trip, net 1 left without state.
    std::vector<float> m(on.size()), v(on.size());
    for (std::size_t i = 0; i < m.size(); ++i) {
      m[i] = 1e-3f * std::sin(0.1f * i);
      v[i] = 1e-6f * (1.5f + std::cos(0.3f * i));
    }
    for (int k = 0; k < L.count; ++k) m[L.count + k] = v[L.count + k] = 0;
    const std::vector<std::int64_t> steps = {7, 0, 3};
    q->set_optim(m.data(), v.data(), steps.data());
    s = state_of(*q);
    CHECK(s.steps == steps);
    CHECK(s.m == m);
    CHECK(s.v == v);
    // Q-values of the online network, not the target.
    const QData d(16, shape, 3);
    std::vector<float> qv(16 * 5);
    q->q_values(2, d.obs.data(), 16, qv.data());
    for (int r = 0; r < 16; ++r) {
      const Fwd f = hand_forward(L, on.data() + 2 * L.count, d.obs.data() + r * 9);
      for (int a = 0; a < 5; ++a) CHECK_THAT(qv[r * 5 + a], WithinAbs(f.q[a], 1e-5 * (1 + std::fabs(f.q[a]))));
    }
  }
}

TEST_CASE("Q backends: torch targets, losses, gradient and one Adam step equal a double-precision hand computation",
          "[agents][q_backend]") {
  const Targets targets = GENERATE(Targets::kSimple, Targets::kDouble, Targets::kOurDouble, Targets::kOurClipped);
  const bool done_mask = GENERATE(false, true);
  const bool seql = GENERATE(false, true);
  const int agent = GENERATE(0, 1, 2);
  INFO("targets " << targets_name(targets) << " done_mask " << done_mask << " seql " << seql << " agent " << agent);
  const QShape shape{3, 4, 2};
  const QLayout L(shape);
  const int nets = 3, R = 6;
  AdamConfig adam;
  adam.lr = 1e-2;
  adam.eps = 1e-3;
  auto q = make_torch_q_backend(nets, shape, adam);
  const std::vector<float> on = random_q_params(L, nets, 11), tg = random_q_params(L, nets, 22);
  q->set_params(on.data(), tg.data());
  const QData d(R, shape, 5 + agent);
  // SEQL: the agent's own rows in the middle of the batch.
  QBatch b = seql ? d.batch(targets, done_mask, 2, 4, 0.7f) : d.batch(targets, done_mask, 0, R, 1.f);
  REQUIRE(std::count(d.dones.begin(), d.dones.end(), 1.f) > 0);
  REQUIRE(std::count(d.dones.begin(), d.dones.end(), 0.f) > 0);

  const std::vector<double> y = hand_targets(L, nets, agent, b, on, tg);
  const HandLoss h = hand_loss_grad(L, on.data() + agent * L.count, b, y);
  if (!seql) CHECK(h.other == 0);
  REQUIRE(h.norm > 1e-2);

  std::vector<float> grad(L.count);
  const QStats st = q->loss_and_grad(agent, b, grad.data());
  CHECK_THAT(st.own_loss, WithinAbs(h.own, 1e-5 * (1 + h.own)));
  CHECK_THAT(st.other_loss, WithinAbs(h.other, 1e-5 * (1 + h.other)));
  CHECK_THAT(st.grad_norm, WithinAbs(h.norm, 1e-5 * (1 + h.norm)));
  for (int k = 0; k < L.count; ++k) {
    INFO("index " << k);
    CHECK_THAT(grad[k], WithinAbs(h.grad[k], 1e-5 * (1 + h.norm)));
  }
  // loss_and_grad changed nothing.
  State s = state_of(*q);
  CHECK(s.online == on);
  CHECK(s.target == tg);

  // One step from fresh Adam: m_hat = g, v_hat = g^2, so every parameter
  // moves by lr * g / (|g| + eps) with g the clipped gradient. Agents 0 and 2
  // clip (max norm half the norm), agent 1 does not.
  b.max_grad_norm = static_cast<float>(agent == 1 ? 10 * h.norm : 0.5 * h.norm);
  const double scale = std::min(1.0, b.max_grad_norm / (h.norm + 1e-6));
  const QStats su = q->update(agent, b);
  CHECK_THAT(su.own_loss, WithinAbs(st.own_loss, 1e-7 * (1 + st.own_loss)));
  CHECK_THAT(su.other_loss, WithinAbs(st.other_loss, 1e-7 * (1 + st.other_loss)));
  CHECK_THAT(su.grad_norm, WithinRel(st.grad_norm, 1e-6f));
  s = state_of(*q);
  CHECK(s.target == tg);
  std::vector<std::int64_t> want_steps(nets, 0);
  want_steps[agent] = 1;
  CHECK(s.steps == want_steps);
  for (int n = 0; n < nets; ++n)
    for (int k = 0; k < L.count; ++k) {
      const long i = n * L.count + k;
      if (n != agent) {
        CHECK(s.online[i] == on[i]);
        CHECK(s.m[i] == 0);
        continue;
      }
      INFO("index " << k);
      const double gc = h.grad[k] * scale;
      CHECK_THAT(s.online[i], WithinAbs(on[i] - adam.lr * gc / (std::fabs(gc) + adam.eps), 2e-5));
      CHECK_THAT(s.m[i], WithinAbs((1 - adam.beta1) * gc, 1e-6 * (1 + h.norm)));
      CHECK_THAT(s.v[i], WithinAbs((1 - adam.beta2) * gc * gc, 1e-8 * (1 + h.norm * h.norm)));
    }
}

TEST_CASE("Q backends: argmax and max take the first of equal Q-values", "[agents][q_backend]") {
  const Targets targets = GENERATE(Targets::kDouble, Targets::kOurDouble);
  const QShape shape{3, 4, 2};
  const QLayout L(shape);
  const int nets = 2;
  std::vector<float> on = random_q_params(L, nets, 31);
  const std::vector<float> tg = random_q_params(L, nets, 32);
  // Agent 0's online Q-values are (0.25, 0.25) everywhere: exact ties.
  for (int k = 0; k < 2 * 4; ++k) on[L.w3 + k] = 0;
  on[L.b3] = on[L.b3 + 1] = 0.25f;
  const QData d(6, shape, 8);
  const QBatch b = d.batch(targets, false, 0, 6, 1.f);
  const std::vector<double> y_first = hand_targets(L, nets, 0, b, on, tg);
  const std::vector<double> y_last = hand_targets(L, nets, 0, b, on, tg, true);
  const double own_first = hand_loss_grad(L, on.data(), b, y_first).own;
  const double own_last = hand_loss_grad(L, on.data(), b, y_last).own;
  REQUIRE(std::fabs(own_first - own_last) > 1e-3);
  for (int which = 0; which < 2; ++which) {
    INFO((which ? "fast" : "torch") << " targets " << targets_name(targets));
    auto q = make_q(which == 1, nets, shape, 6);
    q->set_params(on.data(), tg.data());
    std::vector<float> grad(L.count);
    const QStats st = q->loss_and_grad(0, b, grad.data());
    CHECK_THAT(st.own_loss, WithinAbs(own_first, 1e-5 * (1 + own_first)));
  }
}

TEST_CASE("Q backends: soft update of every target network", "[agents][q_backend]") {
  const QShape shape{5, 16, 3};
  const QLayout L(shape);
  const int nets = 3;
  const std::vector<float> on = random_q_params(L, nets, 41), tg = random_q_params(L, nets, 42);
  for (int which = 0; which < 2; ++which) {
    INFO((which ? "fast" : "torch"));
    auto q = make_q(which == 1, nets, shape, 8);
    q->set_params(on.data(), tg.data());
    q->soft_update(0.3f);
    q->soft_update(0.05f);
    const State s = state_of(*q);
    CHECK(s.online == on);
    for (std::size_t i = 0; i < on.size(); ++i) {
      const double t1 = 0.7 * tg[i] + 0.3 * on[i];
      CHECK_THAT(s.target[i], WithinAbs(0.95 * t1 + 0.05 * on[i], 1e-6));
    }
  }
}

// Tolerances (float32 both ways; measured differences are 20 to 50 times
// smaller): Q-values 1e-5 * (1 + max |Q|); losses and gradient norms
// relative 2e-5; gradients 2e-5 * max |g|; after five updates and five soft
// updates, parameters 1e-5 absolute, Adam moments 1e-5 * max |g| and
// 1e-5 * max |g|^2.
TEST_CASE("Q backends: fast backend equals the LibTorch reference", "[agents][q_backend]") {
  struct Case {
    int obs, hidden, actions, nets, rows;
    bool seql;
    float lambda;
  };
  const Case c = GENERATE(Case{3, 4, 2, 2, 6, true, 0.7f}, Case{9, 128, 5, 2, 128, false, 1.f},
                          Case{30, 128, 5, 3, 128, true, 0.5f}, Case{71, 128, 6, 4, 128, true, 1.f});
  const Targets targets = GENERATE(Targets::kSimple, Targets::kDouble, Targets::kOurDouble, Targets::kOurClipped);
  const bool done_mask = GENERATE(false, true);
  // The learner's default Adam (eps 1e-3) and upstream IQL's (lr 1e-4, torch's eps 1e-8).
  const bool upstream_adam = GENERATE(false, true);
  INFO("obs " << c.obs << " hidden " << c.hidden << " actions " << c.actions << " nets " << c.nets << " seql "
              << c.seql << " targets " << targets_name(targets) << " done_mask " << done_mask << " upstream adam "
              << upstream_adam);
  const QShape shape{c.obs, c.hidden, c.actions};
  const QLayout L(shape);
  AdamConfig adam;
  if (upstream_adam) {
    adam.lr = 1e-4;
    adam.eps = 1e-8;
  }
  auto fast = make_fast_q_backend(c.nets, shape, adam, c.rows);
  auto ref = make_torch_q_backend(c.nets, shape, adam);
  const std::vector<float> on = random_q_params(L, c.nets, 51), tg = random_q_params(L, c.nets, 52);
  fast->set_params(on.data(), tg.data());
  ref->set_params(on.data(), tg.data());

  // Q-values of every online network.
  {
    const QData d(c.rows, shape, 60);
    std::vector<float> qf(static_cast<std::size_t>(c.rows) * c.actions), qr(qf.size());
    for (int n = 0; n < c.nets; ++n) {
      fast->q_values(n, d.obs.data(), c.rows, qf.data());
      ref->q_values(n, d.obs.data(), c.rows, qr.data());
      const double m = max_abs(qr);
      for (std::size_t i = 0; i < qf.size(); ++i) CHECK_THAT(qf[i], WithinAbs(qr[i], 1e-5 * (1 + m)));
    }
  }

  const auto own_rows = [&](int n, int* begin, int* end) {
    *begin = c.seql ? n * c.rows / c.nets : 0;
    *end = c.seql ? (n + 1) * c.rows / c.nets : c.rows;
  };
  std::vector<float> gf(L.count), gr(L.count);
  double max_g_all = 0;
  // Five rounds: every agent's update in turn (each on its own batch), then
  // the soft update; the gradient before each update compared too.
  for (int round = 0; round < 5; ++round) {
    for (int n = 0; n < c.nets; ++n) {
      INFO("round " << round << " agent " << n);
      const QData d(c.rows, shape, 1000 + 37 * round + n);
      int ob, oe;
      own_rows(n, &ob, &oe);
      const QBatch b = d.batch(targets, done_mask, ob, oe, c.lambda);
      const QStats lf = fast->loss_and_grad(n, b, gf.data());
      const QStats lr = ref->loss_and_grad(n, b, gr.data());
      check_stats(lf, lr);
      const double max_g = max_abs(gr);
      max_g_all = std::max(max_g_all, max_g);
      REQUIRE(max_g > 1e-4);
      int bad = 0;
      double worst = 0;
      for (int k = 0; k < L.count; ++k) {
        const double e = std::fabs(gf[k] - gr[k]);
        worst = std::max(worst, e);
        if (e > 2e-5 * max_g) ++bad;
      }
      INFO("largest gradient difference " << worst << " (largest gradient " << max_g << ")");
      CHECK(bad == 0);
      const QStats sf = fast->update(n, b);
      const QStats sr = ref->update(n, b);
      check_stats(sf, sr);
      CHECK_THAT(sr.grad_norm, WithinRel(lr.grad_norm, 1e-6f));
    }
    fast->soft_update(0.05f);
    ref->soft_update(0.05f);
  }

  const State f = state_of(*fast), r = state_of(*ref);
  CHECK(f.steps == std::vector<std::int64_t>(c.nets, 5));
  CHECK(r.steps == f.steps);
  const auto count_off = [](const std::vector<float>& a, const std::vector<float>& b, double tol, double* worst) {
    int bad = 0;
    *worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double e = std::fabs(static_cast<double>(a[i]) - b[i]);
      *worst = std::max(*worst, e);
      if (e > tol) ++bad;
    }
    return bad;
  };
  double w_on, w_tg, w_m, w_v;
  const int bad_on = count_off(f.online, r.online, 1e-5, &w_on);
  const int bad_tg = count_off(f.target, r.target, 1e-5, &w_tg);
  const int bad_m = count_off(f.m, r.m, 1e-5 * max_g_all, &w_m);
  const int bad_v = count_off(f.v, r.v, 1e-5 * max_g_all * max_g_all, &w_v);
  INFO("largest differences: online " << w_on << " target " << w_tg << " exp_avg " << w_m << " exp_avg_sq " << w_v
                                      << " (largest gradient " << max_g_all << ")");
  CHECK(bad_on == 0);
  CHECK(bad_tg == 0);
  CHECK(bad_m == 0);
  CHECK(bad_v == 0);
  // The updates moved the parameters well past the tolerance.
  double moved = 0;
  for (std::size_t i = 0; i < on.size(); ++i)
    moved = std::max(moved, std::fabs(static_cast<double>(r.online[i]) - on[i]));
  CHECK(moved > 2e-4);
}

TEST_CASE("Q backends: restored Adam state continues the same way on both", "[agents][q_backend]") {
  const QShape shape{9, 128, 5};
  const QLayout L(shape);
  const int nets = 2, R = 128;
  AdamConfig adam;
  adam.lr = 1e-3;
  auto fast = make_fast_q_backend(nets, shape, adam, R);
  auto ref = make_torch_q_backend(nets, shape, adam);
  const std::vector<float> on = random_q_params(L, nets, 71), tg = random_q_params(L, nets, 72);
  std::vector<float> m(on.size()), v(on.size());
  std::mt19937 gen(3);
  std::normal_distribution<float> normal;
  for (std::size_t i = 0; i < m.size(); ++i) {
    m[i] = 1e-2f * normal(gen);
    v[i] = 1e-4f * (0.1f + std::fabs(normal(gen)));
  }
  // Net 1 has never stepped: no moments (what get_optim gives for it).
  std::fill(m.begin() + L.count, m.end(), 0.f);
  std::fill(v.begin() + L.count, v.end(), 0.f);
  const std::vector<std::int64_t> steps = {12, 0};
  for (QBackend* q : {fast.get(), ref.get()}) {
    q->set_params(on.data(), tg.data());
    q->set_optim(m.data(), v.data(), steps.data());
  }
  const QData d(R, shape, 9);
  for (int n = 0; n < nets; ++n) {
    const QBatch b = d.batch(Targets::kDouble, false, 0, R, 1.f);
    check_stats(fast->update(n, b), ref->update(n, b));
  }
  const State f = state_of(*fast), r = state_of(*ref);
  CHECK(f.steps == std::vector<std::int64_t>{13, 1});
  CHECK(r.steps == f.steps);
  double w_on = 0, w_m = 0, w_v = 0;
  long at_on = -1;
  for (std::size_t i = 0; i < on.size(); ++i) {
    if (std::fabs(f.online[i] - r.online[i]) > w_on) {
      w_on = std::fabs(f.online[i] - r.online[i]);
      at_on = static_cast<long>(i);
    }
    w_m = std::max(w_m, static_cast<double>(std::fabs(f.m[i] - r.m[i])));
    w_v = std::max(w_v, static_cast<double>(std::fabs(f.v[i] - r.v[i])));
  }
  INFO("largest differences: online " << w_on << " at " << at_on << " (fast " << (at_on >= 0 ? f.online[at_on] : 0)
                                      << ", torch " << (at_on >= 0 ? r.online[at_on] : 0) << ", start "
                                      << (at_on >= 0 ? on[at_on] : 0) << ") exp_avg " << w_m << " exp_avg_sq " << w_v);
  CHECK(w_on < 1e-6);
  CHECK(w_m < 1e-6);
  CHECK(w_v < 1e-8);
  // Net 0's step used the restored moments: it differs from a fresh start's.
  auto fresh = make_torch_q_backend(nets, shape, adam);
  fresh->set_params(on.data(), tg.data());
  fresh->update(0, d.batch(Targets::kDouble, false, 0, R, 1.f));
  const State s = state_of(*fresh);
  double diff = 0;
  for (int k = 0; k < L.count; ++k) diff = std::max(diff, static_cast<double>(std::fabs(s.online[k] - r.online[k])));
  CHECK(diff > 1e-4);
}

TEST_CASE("Q backends: a non-finite reward stops update() before anything changes", "[agents][q_backend]") {
  const Targets targets = GENERATE(Targets::kSimple, Targets::kOurClipped);
  const bool other_row = GENERATE(false, true);
  const float bad = other_row ? std::numeric_limits<float>::infinity() : std::numeric_limits<float>::quiet_NaN();
  const QShape shape{9, 32, 5};
  const QLayout L(shape);
  const int nets = 3, R = 30;
  for (int which = 0; which < 2; ++which) {
    INFO((which ? "fast" : "torch") << " targets " << targets_name(targets) << " in an other row " << other_row);
    auto q = make_q(which == 1, nets, shape, R);
    const std::vector<float> on = random_q_params(L, nets, 81), tg = random_q_params(L, nets, 82);
    q->set_params(on.data(), tg.data());
    QData d(R, shape, 4);
    // One good step first, so that there is Adam state to keep.
    q->update(1, d.batch(targets, false, 10, 20, 1.f));
    const State before = state_of(*q);
    d.rewards[other_row ? 25 : 12] = bad;
    try {
      q->update(1, d.batch(targets, false, 10, 20, 1.f));
      FAIL("update() did not throw");
    } catch (const std::runtime_error& e) {
      CHECK_THAT(std::string(e.what()), Contains("non-finite") && Contains("agent 1"));
    }
    const State after = state_of(*q);
    CHECK(after.online == before.online);
    CHECK(after.target == before.target);
    CHECK(after.m == before.m);
    CHECK(after.v == before.v);
    CHECK(after.steps == before.steps);
    // loss_and_grad reports it without throwing.
    std::vector<float> grad(L.count);
    QStats st;
    CHECK_NOTHROW(st = q->loss_and_grad(1, d.batch(targets, false, 10, 20, 1.f), grad.data()));
    CHECK_FALSE(std::isfinite(other_row ? st.other_loss : st.own_loss));
  }
}

TEST_CASE("init_q_params: PyTorch's nn.Linear bounds, uniform spread, deterministic per seed", "[agents][q_backend]") {
  const QShape shape{71, 128, 6};
  const QLayout L(shape);
  std::vector<float> a(L.count), b(L.count), c(L.count);
  LearnerRng r1(5), r2(5), r3(6);
  init_q_params(L, r1, a.data());
  init_q_params(L, r2, b.data());
  init_q_params(L, r3, c.data());
  CHECK(a == b);
  int same = 0;
  for (int i = 0; i < L.count; ++i) same += a[i] == c[i];
  CHECK(same < L.count / 1000);
  const int fan_in[] = {71, 71, 128, 128, 128, 128};
  const auto tensors = L.tensors();
  for (std::size_t t = 0; t < tensors.size(); ++t) {
    const ParamTensor& p = tensors[t];
    INFO(p.name);
    const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in[t]));
    double lo = 1, hi = -1, sum = 0, sq = 0;
    for (int k = 0; k < p.size(); ++k) {
      const double u = a[p.offset + k] / bound;  // in [-1, 1]
      lo = std::min(lo, u);
      hi = std::max(hi, u);
      sum += u;
      sq += u * u;
    }
    CHECK(lo >= -1.0);
    CHECK(hi <= 1.0);
    const int n = p.size();
    if (n < 100) continue;
    // Uniform on [-1, 1]: mean 0 (sd 1/sqrt(3n)), mean square 1/3, the
    // extremes near the bounds.
    CHECK(std::fabs(sum / n) < 5.0 / std::sqrt(3.0 * n));
    CHECK_THAT(sq / n, WithinAbs(1.0 / 3, 5 * 0.3 / std::sqrt(static_cast<double>(n))));
    CHECK(lo < -0.9);
    CHECK(hi > 0.9);
    // Roughly flat: each quarter of [-1, 1] holds about a quarter.
    int quarters[4] = {0, 0, 0, 0};
    for (int k = 0; k < n; ++k) quarters[std::min(3, static_cast<int>((a[p.offset + k] / bound + 1) * 2))]++;
    for (int qn : quarters) CHECK(std::fabs(qn - n / 4.0) < 5 * std::sqrt(n * 0.25 * 0.75));
  }
}

TEST_CASE("Q backends: with next-state masks every target's max / argmax is over the available actions",
          "[agents][q_backend][mask]") {
  const Targets targets = GENERATE(Targets::kSimple, Targets::kDouble, Targets::kOurDouble, Targets::kOurClipped);
  const QShape shape{4, 8, 5};
  const QLayout L(shape);
  const int nets = 3, R = 12;
  const std::vector<float> on = random_q_params(L, nets, 41);
  const std::vector<float> tg = random_q_params(L, nets, 42);
  const QData d(R, shape, 19);
  // Each row's mask: the unmasked best action of the bootstrap network is
  // unavailable, plus random others (at least one action stays available).
  std::vector<std::uint8_t> masks(static_cast<std::size_t>(R) * shape.actions, 1);
  std::mt19937 gen(5);
  for (int r = 0; r < R; ++r) {
    std::uint8_t* m = masks.data() + r * shape.actions;
    for (int n = 0; n < nets; ++n)
      for (const auto* p : {&tg, &on}) {
        const auto q = hand_forward(L, p->data() + static_cast<long>(n) * L.count, d.next_obs.data() + r * shape.obs).q;
        if (gen() % 2 == 0) m[first_argmax(q)] = 0;
      }
    for (int a = 0; a < shape.actions; ++a)
      if (gen() % 5 == 0) m[a] = 0;
    int left = 0;
    for (int a = 0; a < shape.actions; ++a) left += m[a];
    if (left == 0) m[gen() % shape.actions] = 1;
  }
  QBatch b = d.batch(targets, false, 0, R / 2, 0.7f);
  b.next_masks = masks.data();
  QBatch plain = b;
  plain.next_masks = nullptr;
  for (int i : {1, 2}) {
    const std::vector<double> y = hand_targets(L, nets, i, b, on, tg);
    const std::vector<double> y_plain = hand_targets(L, nets, i, plain, on, tg);
    int changed = 0;
    for (int r = 0; r < R; ++r) changed += std::fabs(y[static_cast<std::size_t>(r)] - y_plain[static_cast<std::size_t>(r)]) > 1e-4;
    REQUIRE(changed > R / 3);  // the masks matter for these targets
    const HandLoss want = hand_loss_grad(L, on.data() + static_cast<long>(i) * L.count, b, y);
    for (int which = 0; which < 2; ++which) {
      INFO((which ? "fast" : "torch") << " targets " << targets_name(targets) << " agent " << i);
      auto q = make_q(which == 1, nets, shape, R);
      q->set_params(on.data(), tg.data());
      std::vector<float> grad(L.count);
      const QStats st = q->loss_and_grad(i, b, grad.data());
      CHECK_THAT(st.own_loss, WithinAbs(want.own, 1e-5 * (1 + want.own)));
      CHECK_THAT(st.other_loss, WithinAbs(want.other, 1e-5 * (1 + want.other)));
      double max_g = 0;
      for (double g : want.grad) max_g = std::max(max_g, std::fabs(g));
      for (int k = 0; k < L.count; ++k) CHECK_THAT(grad[k], WithinAbs(want.grad[k], 1e-5 * (1 + max_g)));
    }
  }
}
