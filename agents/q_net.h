// What the IQL / SEQL learners share between their two network backends
// (internal to seac::agents, no LibTorch here): the Q-network of upstream
// seac/seql/model.py (QNetwork: fc1, ReLU, fc2, ReLU, fc3), its canonical
// flat parameter layout, PyTorch's default nn.Linear initialisation, and the
// QBackend interface: Q-values, one DQN update of one agent's network, the
// soft target update, parameter and Adam state access.
//
// One update of agent i (upstream seql/iql.py, IQL.update_agent), over R
// sampled transitions (o, a, r, o', d), with Q_i the online network, Q'_i its
// target network:
//   simple      y = r + gamma * max_b Q'_i(o', b)
//   double      y = r + gamma * Q'_i(o', argmax_b Q_i(o', b))
//   our-double  y = r + gamma * Q_j(o', argmax_b Q_i(o', b)), j = (i == 0 ? 1 : 0)
//               (upstream's `int(not agent_i)`: another agent's online network)
//   our-clipped y = r + gamma * min_j max_b Q_j(o', b) over every agent's online network
// times (1 - d) on the bootstrap term only when done_mask is set: upstream
// comments that factor out, so by default a true episode end bootstraps too.
// Targets are computed with the networks as they are when agent i's update
// starts (agents are updated one after another, as upstream, so agent i's
// our-double / our-clipped targets see the already-updated agents < i).
//   loss = mean_{own rows} (Q_i(o, a) - y)^2 + lambda * mean_{other rows} (Q_i(o, a) - y)^2
// (upstream's two MSELoss terms; IQL has only own rows). The gradient is
// clipped to max_grad_norm (upstream: 0.5) and Adam takes one step.
// Argmax and max take the first of equal values. With action masks
// (QBatch::next_masks) every max and argmax over b above runs over the next
// state's available actions only (the transition's own next-state mask,
// whichever agent's network evaluates it).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/net.h"
#include "agents/rng.h"

namespace seac::agents {

struct QShape {
  int obs = 0;
  int hidden = 0;
  int actions = 0;
};

// fc1.weight [hidden][obs], fc1.bias, fc2.weight [hidden][hidden], fc2.bias,
// fc3.weight [actions][hidden], fc3.bias: upstream's parameter order,
// weights row-major [out][in].
struct QLayout {
  explicit QLayout(const QShape& s);
  QShape shape;
  int w1, b1, w2, b2, w3, b3;
  int count;  // floats per network
  std::vector<ParamTensor> tensors() const;
};

// PyTorch's nn.Linear default (kaiming_uniform_ with a = sqrt(5)): every
// weight and bias of a layer with `in` inputs uniform in
// [-1/sqrt(in), 1/sqrt(in)], drawn from `rng` in the layout's order. Writes
// one network into `params`.
void init_q_params(const QLayout& layout, LearnerRng& rng, float* params);

enum class Targets { kSimple, kDouble, kOurDouble, kOurClipped };
std::string targets_name(Targets t);
Targets parse_targets(const std::string& s);  // throws std::runtime_error naming the value

// One agent's update batch: R rows, pointers into the learner's scratch.
struct QBatch {
  int rows = 0;                      // R
  const float* obs = nullptr;        // [R][obs]
  const int* actions = nullptr;      // [R]
  const float* rewards = nullptr;    // [R]
  const float* next_obs = nullptr;   // [R][obs]
  const float* dones = nullptr;      // [R]: 1 for a true episode end (used only with done_mask)
  const std::uint8_t* next_masks = nullptr;  // [R][actions]: o''s available actions; nullptr: all
  int own_begin = 0, own_end = 0;    // the agent's own rows; the others are weighted by lambda
  float lambda = 1.f;
  float gamma = 0.99f;
  bool done_mask = false;
  Targets targets = Targets::kSimple;
  float max_grad_norm = 0.5f;
};

struct QStats {
  float own_loss = 0;    // mean squared TD error over the own rows
  float other_loss = 0;  // the same over the other rows (0 when there are none)
  float grad_norm = 0;   // before clipping
};

class QBackend {
 public:
  virtual ~QBackend() = default;
  virtual int num_nets() const = 0;
  virtual const QLayout& layout() const = 0;

  // Online network `net`'s Q-values [n][actions] (no autograd).
  virtual void q_values(int net, const float* obs, int n, float* q) = 0;
  // One optimiser step of network `net` with the loss above. Throws
  // std::runtime_error naming the agent on a non-finite loss or gradient,
  // before any parameter changes.
  virtual QStats update(int net, const QBatch& batch) = 0;
  // The same loss without a step: its unclipped gradient [layout().count]
  // into `grad`. Never throws for non-finite values.
  virtual QStats loss_and_grad(int net, const QBatch& batch, float* grad) = 0;
  // Every target network: target <- (1 - tau) * target + tau * online.
  virtual void soft_update(float tau) = 0;

  // Canonical layout, [net][layout().count] each.
  virtual void get_params(float* online, float* target) const = 0;
  virtual void set_params(const float* online, const float* target) = 0;
  // Adam state of the online networks plus the step count per net.
  virtual void get_optim(float* exp_avg, float* exp_avg_sq, std::int64_t* steps) const = 0;
  virtual void set_optim(const float* exp_avg, const float* exp_avg_sq, const std::int64_t* steps) = 0;
};

// `max_rows`: the largest batch (and acting batch) the backend will see.
std::unique_ptr<QBackend> make_fast_q_backend(int num_nets, const QShape& shape, const AdamConfig& adam,
                                              int max_rows);
std::unique_ptr<QBackend> make_torch_q_backend(int num_nets, const QShape& shape, const AdamConfig& adam);

}  // namespace seac::agents
