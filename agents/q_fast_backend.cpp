// The fast Q backend: the DQN update of agents/q_net.h with the forward and
// backward pass of upstream's three-layer QNetwork written out on BLAS and
// Adam as one loop over each network's contiguous parameters, as the
// actor-critics' fast backend does. The LibTorch reference
// (q_torch_backend.cpp) is what it is tested against.
//
// Only the chosen action's Q-value enters the loss, so the output gradient
// has one non-zero entry per row:
//   dQ(o_r, a_r) = 2 * (Q(o_r, a_r) - y_r) / n_own             (own rows)
//                = 2 * lambda * (Q(o_r, a_r) - y_r) / n_other   (other rows)
// then back through fc3, ReLU, fc2, ReLU, fc1. No allocation after
// construction. Action masks only restrict the targets' max / argmax.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "agents/action_mask.h"
#include "agents/kernels.h"
#include "agents/q_net.h"

namespace seac::agents {
namespace {

class FastQBackend final : public QBackend {
 public:
  FastQBackend(int num_nets, const QShape& shape, const AdamConfig& adam, int max_rows)
      : layout_(shape), adam_(adam), nets_(num_nets), rows_(std::max(max_rows, 1)) {
    const long P = static_cast<long>(num_nets) * layout_.count;
    online_.assign(P, 0.f);
    target_.assign(P, 0.f);
    exp_avg_.assign(P, 0.f);
    exp_avg_sq_.assign(P, 0.f);
    grads_.assign(layout_.count, 0.f);
    steps_.assign(num_nets, 0);
    const long H = shape.hidden, A = shape.actions;
    h1_.resize(rows_ * H);
    h2_.resize(rows_ * H);
    q_.resize(rows_ * A);
    qn_.resize(rows_ * A);
    dq_.resize(rows_ * A);
    d1_.resize(rows_ * H);
    d2_.resize(rows_ * H);
    next_.resize(rows_);
    y_.resize(rows_);
    best_.resize(rows_);
  }

  int num_nets() const override { return nets_; }
  const QLayout& layout() const override { return layout_; }

  void q_values(int net, const float* obs, int n, float* q) override {
    const int D = layout_.shape.obs, A = layout_.shape.actions;
    for (int r0 = 0; r0 < n; r0 += rows_) {
      const int m = std::min(rows_, n - r0);
      forward(online(net), obs + static_cast<long>(r0) * D, m, q_.data());
      std::memcpy(q + static_cast<long>(r0) * A, q_.data(), sizeof(float) * m * A);
    }
  }

  QStats update(int net, const QBatch& b) override {
    QStats st = compute(net, b);
    const double total = static_cast<double>(st.own_loss) + b.lambda * static_cast<double>(st.other_loss);
    if (!std::isfinite(total))
      throw std::runtime_error("learner update: non-finite loss (" + std::to_string(total) + ") for agent " +
                               std::to_string(net));
    const double norm = std::sqrt(squared_norm(layout_.count, grads_.data()));
    if (!std::isfinite(norm))
      throw std::runtime_error("learner update: non-finite gradient norm for agent " + std::to_string(net));
    st.grad_norm = static_cast<float>(norm);
    // torch.nn.utils.clip_grad_norm_: scale by max_norm / (norm + 1e-6) when below 1.
    const double clip = b.max_grad_norm / (static_cast<double>(st.grad_norm) + 1e-6);
    if (clip < 1.0) scale(layout_.count, static_cast<float>(clip), grads_.data());
    adam_step(net);
    return st;
  }

  QStats loss_and_grad(int net, const QBatch& b, float* grad) override {
    QStats st = compute(net, b);
    st.grad_norm = static_cast<float>(std::sqrt(squared_norm(layout_.count, grads_.data())));
    std::memcpy(grad, grads_.data(), sizeof(float) * layout_.count);
    return st;
  }

  void soft_update(float tau) override {
    // target.data * (1 - tau) + param.data * tau, in float as torch computes it
    const float keep = 1.f - tau;
    const long P = static_cast<long>(nets_) * layout_.count;
    for (long k = 0; k < P; ++k) target_[k] = target_[k] * keep + online_[k] * tau;
  }

  void get_params(float* online, float* target) const override {
    std::memcpy(online, online_.data(), sizeof(float) * online_.size());
    std::memcpy(target, target_.data(), sizeof(float) * target_.size());
  }
  void set_params(const float* online, const float* target) override {
    std::memcpy(online_.data(), online, sizeof(float) * online_.size());
    std::memcpy(target_.data(), target, sizeof(float) * target_.size());
  }
  void get_optim(float* exp_avg, float* exp_avg_sq, std::int64_t* steps) const override {
    std::memcpy(exp_avg, exp_avg_.data(), sizeof(float) * exp_avg_.size());
    std::memcpy(exp_avg_sq, exp_avg_sq_.data(), sizeof(float) * exp_avg_sq_.size());
    std::copy(steps_.begin(), steps_.end(), steps);
  }
  void set_optim(const float* exp_avg, const float* exp_avg_sq, const std::int64_t* steps) override {
    std::memcpy(exp_avg_.data(), exp_avg, sizeof(float) * exp_avg_.size());
    std::memcpy(exp_avg_sq_.data(), exp_avg_sq, sizeof(float) * exp_avg_sq_.size());
    std::copy(steps, steps + nets_, steps_.begin());
    // A net that never stepped has no Adam state (as torch, which drops it).
    for (int n = 0; n < nets_; ++n)
      if (steps_[n] == 0) {
        const long off = static_cast<long>(n) * layout_.count;
        std::fill(exp_avg_.begin() + off, exp_avg_.begin() + off + layout_.count, 0.f);
        std::fill(exp_avg_sq_.begin() + off, exp_avg_sq_.begin() + off + layout_.count, 0.f);
      }
  }

 private:
  const float* online(int net) const { return online_.data() + static_cast<long>(net) * layout_.count; }
  float* online(int net) { return online_.data() + static_cast<long>(net) * layout_.count; }
  const float* target(int net) const { return target_.data() + static_cast<long>(net) * layout_.count; }

  // q [m][A] of the network with parameters p; keeps the activations in h1_, h2_.
  void forward(const float* p, const float* x, int m, float* q) {
    const QLayout& L = layout_;
    const int D = L.shape.obs, H = L.shape.hidden, A = L.shape.actions;
    gemm_nt(m, H, D, x, D, p + L.w1, D, h1_.data(), H);
    add_bias_relu(m, H, p + L.b1, h1_.data());
    gemm_nt(m, H, H, h1_.data(), H, p + L.w2, H, h2_.data(), H);
    add_bias_relu(m, H, p + L.b2, h2_.data());
    gemm_nt(m, A, H, h2_.data(), H, p + L.w3, H, q, A);
    add_bias(m, A, p + L.b3, q);
  }

  // Row maxima (first index of the maximum into best_ when `arg`); with
  // `masks` [m][A] over each row's available entries only.
  void row_max(int m, const float* q, float* out, bool arg, const std::uint8_t* masks) {
    const int A = layout_.shape.actions;
    for (int r = 0; r < m; ++r) {
      const float* row = q + static_cast<long>(r) * A;
      int k = 0;
      if (!masks) {
        for (int j = 1; j < A; ++j)
          if (row[j] > row[k]) k = j;
      } else {
        k = masked_argmax(row, masks + static_cast<long>(r) * A, A);
      }
      out[r] = row[k];
      if (arg) best_[r] = k;
    }
  }

  // next_[r]: the bootstrap value of row r, from the networks as they are now.
  void bootstrap(int net, const QBatch& b) {
    const int R = b.rows, A = layout_.shape.actions;
    switch (b.targets) {
      case Targets::kSimple:
        forward(target(net), b.next_obs, R, qn_.data());
        row_max(R, qn_.data(), next_.data(), false, b.next_masks);
        break;
      case Targets::kDouble:
      case Targets::kOurDouble: {
        forward(online(net), b.next_obs, R, qn_.data());
        row_max(R, qn_.data(), next_.data(), true, b.next_masks);
        const float* other = b.targets == Targets::kDouble ? target(net) : online(net == 0 ? 1 : 0);
        forward(other, b.next_obs, R, qn_.data());
        for (int r = 0; r < R; ++r) next_[r] = qn_[static_cast<long>(r) * A + best_[r]];
        break;
      }
      case Targets::kOurClipped:
        for (int j = 0; j < nets_; ++j) {
          forward(online(j), b.next_obs, R, qn_.data());
          row_max(R, qn_.data(), j == 0 ? next_.data() : y_.data(), false, b.next_masks);
          if (j > 0)
            for (int r = 0; r < R; ++r) next_[r] = std::min(next_[r], y_[r]);
        }
        break;
    }
  }

  // Targets, the online forward pass, the losses and grads_ (unclipped).
  QStats compute(int net, const QBatch& b) {
    const QLayout& L = layout_;
    const int R = b.rows, D = L.shape.obs, H = L.shape.hidden, A = L.shape.actions;
    if (R < 1 || R > rows_) throw std::logic_error("fast Q backend: batch of " + std::to_string(R) + " rows");
    if (b.targets == Targets::kOurDouble && nets_ < 2)
      throw std::logic_error("fast Q backend: our-double targets need two networks");
    bootstrap(net, b);
    const float gamma = b.gamma;
    for (int r = 0; r < R; ++r) {
      float boot = gamma * next_[r];
      if (b.done_mask) boot = boot * (1.f - b.dones[r]);
      y_[r] = b.rewards[r] + boot;
    }
    const float* p = online(net);
    forward(p, b.obs, R, q_.data());
    const int n_own = b.own_end - b.own_begin, n_other = R - n_own;
    double own = 0, other = 0;
    std::fill(dq_.begin(), dq_.begin() + static_cast<long>(R) * A, 0.f);
    for (int r = 0; r < R; ++r) {
      const long at = static_cast<long>(r) * A + b.actions[r];
      const float err = q_[at] - y_[r];
      const bool mine = r >= b.own_begin && r < b.own_end;
      (mine ? own : other) += static_cast<double>(err) * err;
      dq_[at] = mine ? 2.f * err / static_cast<float>(n_own) : b.lambda * 2.f * err / static_cast<float>(n_other);
    }
    QStats st;
    st.own_loss = n_own > 0 ? static_cast<float>(own / n_own) : 0.f;
    st.other_loss = n_other > 0 ? static_cast<float>(other / n_other) : 0.f;
    float* g = grads_.data();
    const long mh = static_cast<long>(R) * H;
    gemm_tn(A, H, R, dq_.data(), A, h2_.data(), H, g + L.w3, H);
    col_sums(R, A, dq_.data(), g + L.b3);
    gemm_nn(R, H, A, dq_.data(), A, p + L.w3, H, d2_.data(), H);
    relu_mask(mh, h2_.data(), d2_.data());
    gemm_tn(H, H, R, d2_.data(), H, h1_.data(), H, g + L.w2, H);
    col_sums(R, H, d2_.data(), g + L.b2);
    gemm_nn(R, H, H, d2_.data(), H, p + L.w2, H, d1_.data(), H);
    relu_mask(mh, h1_.data(), d1_.data());
    gemm_tn(H, D, R, d1_.data(), H, b.obs, D, g + L.w1, D);
    col_sums(R, H, d1_.data(), g + L.b1);
    return st;
  }

  void adam_step(int net) {
    const long off = static_cast<long>(net) * layout_.count;
    const std::int64_t t = ++steps_[net];
    const double bc1 = 1.0 - std::pow(adam_.beta1, static_cast<double>(t));
    const double bc2 = 1.0 - std::pow(adam_.beta2, static_cast<double>(t));
    adam_kernel(layout_.count, online_.data() + off, grads_.data(), exp_avg_.data() + off, exp_avg_sq_.data() + off,
                static_cast<float>(adam_.beta1), static_cast<float>(1.0 - adam_.beta1),
                static_cast<float>(adam_.beta2), static_cast<float>(1.0 - adam_.beta2),
                static_cast<float>(adam_.lr / bc1), static_cast<float>(std::sqrt(bc2)),
                static_cast<float>(adam_.eps));
  }

  QLayout layout_;
  AdamConfig adam_;
  int nets_;
  int rows_;
  std::vector<float> online_, target_, exp_avg_, exp_avg_sq_, grads_;
  std::vector<std::int64_t> steps_;
  std::vector<float> h1_, h2_, q_, qn_, dq_, d1_, d2_, next_, y_;
  std::vector<int> best_;
};

}  // namespace

std::unique_ptr<QBackend> make_fast_q_backend(int num_nets, const QShape& shape, const AdamConfig& adam,
                                              int max_rows) {
  return std::make_unique<FastQBackend>(num_nets, shape, adam, max_rows);
}

}  // namespace seac::agents
