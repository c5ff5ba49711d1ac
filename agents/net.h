// What the learners share between their two network backends (internal to
// seac::agents, no LibTorch here):
//  - NetShape and the canonical flat parameter layout of one actor-critic,
//    in the order and with the names of upstream seac/model.py
//    (Policy.parameters()): base.actor.{0,2}, base.critic.{0,2},
//    base.critic_linear, dist.linear; weights row-major [out][in]. A
//    diagonal-Gaussian policy (continuous actions) has the same tensors with
//    the head named dist.fc_mean (its outputs are the means) and one more
//    tensor at the end, dist.logstd [actions]: the state-independent log
//    standard deviations (a2c-ppo-acktr's DiagGaussian names);
//  - the orthogonal initialisation (upstream utils.init);
//  - the NetBackend interface: acting forward, critic forward, one update of
//    every network with the SEAC/IAC/SNAC losses, parameter and Adam state
//    access in the canonical layout.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/hyperparams.h"
#include "agents/learner.h"
#include "agents/rng.h"

namespace seac::agents {

struct NetShape {
  int obs = 0;
  int hidden = 0;
  int actions = 0;        // policy head outputs: logits (Categorical) or means (Gaussian)
  bool gaussian = false;  // diagonal Gaussian over `actions` floats, learned log_std
};

// One parameter tensor of the canonical layout.
struct ParamTensor {
  std::string name;  // upstream name, e.g. "base.actor.0.weight"
  int rows = 0;      // out features
  int cols = 0;      // in features; 0 for a bias
  int offset = 0;    // into one network's flat parameters
  int size() const { return cols == 0 ? rows : rows * cols; }
};

// Offsets of the tensors of one network in the canonical flat layout.
struct ParamLayout {
  explicit ParamLayout(const NetShape& s);
  NetShape shape;
  // base.actor.0, base.actor.2, base.critic.0, base.critic.2,
  // base.critic_linear, dist.linear (dist.fc_mean): weight then bias each;
  // ls: dist.logstd (Gaussian only, -1 otherwise).
  int w1a, b1a, w2a, b2a, w1c, b1c, w2c, b2c, wv, bv, wp, bp;
  int ls = -1;
  int count;  // floats per network
  std::vector<ParamTensor> tensors() const;
};

// Upstream init: every weight orthogonal (torch.nn.init.orthogonal_'s
// QR-with-sign-correction construction on a standard-normal matrix, drawn
// from `rng`), gain sqrt(2) for the four hidden layers and the critic head
// (critic_linear uses the same init_ lambda as the MLP layers upstream),
// 0.01 for the policy head; every bias 0 and a Gaussian's log_std 0 (std 1).
// Writes one network into `params`.
void init_params(const ParamLayout& layout, LearnerRng& rng, float* params);

struct AdamConfig {
  double lr = 3e-4;
  double eps = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
};

// log N(a; mu, exp(log_std)^2) summed over `n` dimensions, in float, the
// way both the learner (acting) and the fast backend (update) compute it;
// inv_std = exp(-log_std).
constexpr float kHalfLog2Pi = 0.91893853320467274f;  // 0.5 * log(2 pi)
inline float gaussian_log_prob(int n, const float* a, const float* mu, const float* log_std,
                               const float* inv_std) {
  float s = 0.f;
  for (int j = 0; j < n; ++j) {
    const float u = (a[j] - mu[j]) * inv_std[j];
    s += -0.5f * u * u - log_std[j] - kHalfLog2Pi;
  }
  return s;
}

// Everything one update needs, pointers into the learner's storage.
// B = num_steps * num_envs samples per agent, rows in [step][env] order.
struct UpdateBatch {
  Algo algo = Algo::kSeac;
  int num_agents = 0;
  int batch = 0;              // B
  const float* obs = nullptr;       // [agent][B][obs]
  const int* actions = nullptr;     // [agent][B] (Categorical)
  const float* cont_actions = nullptr;  // [agent][B][actions] (Gaussian)
  const float* old_logp = nullptr;  // [agent][B] log pi_k(a_k|o_k) when acting
  // Categorical with action masks: [agent][B][actions] bytes, 1 = available.
  // Every row of block k (agent k's samples) is evaluated under agent k's
  // mask of that sample, whichever network evaluates it: the softmax, log pi,
  // entropy and SEAC's importance weights are over the available actions
  // only. nullptr: every action is available (the plain softmax).
  const std::uint8_t* masks = nullptr;
  // Targets for net n on agent k's samples: returns + (n * num_agents + k) * B
  // when per_net_returns (seac_own_critic_targets), else returns + k * B.
  const float* returns = nullptr;
  bool per_net_returns = false;
  float value_coef = 0.5f;
  float entropy_coef = 0.01f;
  float seac_coef = 1.0f;
  float is_clip = 0.f;  // > 0: SEAC importance weights clipped to at most this
  float max_grad_norm = 0.5f;

  const float* returns_for(int net, int agent) const {
    const long idx = per_net_returns ? static_cast<long>(net) * num_agents + agent : agent;
    return returns + idx * batch;
  }
};

class NetBackend {
 public:
  virtual ~NetBackend() = default;
  virtual int num_nets() const = 0;
  virtual const ParamLayout& layout() const = 0;

  // No autograd: the policy head [n][actions] (logits, or Gaussian means)
  // and values [n] of network `net`.
  virtual void forward(int net, const float* obs, int n, float* head, float* values) = 0;
  // Gaussian only: network `net`'s log standard deviations [actions].
  virtual void log_std(int net, float* out) const = 0;
  // Critic only: values [n].
  virtual void values(int net, const float* obs, int n, float* values) = 0;
  // One optimiser step of every network (see learner.cpp for the losses).
  // Fills the per-agent stats. Throws std::runtime_error naming the agent on a
  // non-finite loss or gradient, before any parameter changes.
  virtual void update(const UpdateBatch& batch, UpdateStats& stats) = 0;
  // The same losses without a step: each network's total loss into
  // `losses[net]` and its unclipped gradient into `grads` (canonical layout,
  // [net][layout().count]). Never throws for non-finite values.
  virtual void loss_and_grad(const UpdateBatch& batch, UpdateStats& stats, float* grads,
                             float* losses) = 0;

  // Canonical layout, [net][layout().count].
  virtual void get_params(float* out) const = 0;
  virtual void set_params(const float* in) = 0;
  // Adam state in the canonical layout plus the step count per net.
  virtual void get_optim(float* exp_avg, float* exp_avg_sq, std::int64_t* steps) const = 0;
  virtual void set_optim(const float* exp_avg, const float* exp_avg_sq,
                         const std::int64_t* steps) = 0;
};

std::unique_ptr<NetBackend> make_fast_backend(int num_nets, const NetShape& shape,
                                           const AdamConfig& adam, int max_rows);
std::unique_ptr<NetBackend> make_torch_backend(int num_nets, const NetShape& shape,
                                            const AdamConfig& adam);

}  // namespace seac::agents
