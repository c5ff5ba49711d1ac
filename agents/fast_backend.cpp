// The fast backend: the same networks, losses and optimiser as the LibTorch
// reference (torch_backend.cpp), with the forward and backward pass of the
// small MLPs written out by hand on BLAS (OpenBLAS's sgemm on this system)
// and Adam as one loop over each network's contiguous parameters. No autograd
// graph, no per-tensor dispatch: one SEAC update of 4 RWARE agents is ~60
// sgemm calls on matrices of at most (agents * batch) x 71.
//
// Per network the rows are the blocks of samples it learns from: SEAC and
// SNAC every agent's block (B rows each), IAC only its own. The importance
// weight w of another agent's sample is detached and, when is_clip > 0,
// replaced by min(w, is_clip) in every term below (stats see it unclipped).
// Gradients of the loss with respect to the outputs (per row):
//
// Categorical head (logits z, p = softmax(z), H = -sum p log p; with
// action masks (UpdateBatch::masks) the softmax and the sum run over the
// sample's available actions only, an unavailable action has p = 0 and its
// logit gets no gradient):
//   own block (policy loss -adv*logp/B, value loss adv^2/B, entropy H/B):
//     dlogits_j = adv/B * (p_j - [j == a]) + ec/B * p_j * (log p_j + H)
//     dvalue    = -2 * vc * adv / B
//   other agent k's block, weight w = pi_i(a|o) / (pi_k(a|o) + 1e-7):
//     dlogits_j = lambda * w * adv/B * (p_j - [j == a])
//     dvalue    = -2 * lambda * vc * w * adv / B
//
// Diagonal-Gaussian head (means mu, state-independent log_std, sigma =
// exp(log_std), u_j = (a_j - mu_j) / sigma_j,
// log pi = sum_j (-u_j^2/2 - log_std_j - log(2 pi)/2),
// H = sum_j (1/2 + log(2 pi)/2 + log_std_j), the same for every row),
// with c = adv/B on the own block and c = lambda * w * adv/B on agent k's,
// w = exp(log pi_i(a|o) - log pi_k(a|o)):
//     dmu_j        = c * (mu_j - a_j) / sigma_j^2
//     dlog_std_j  += c * (1 - u_j^2)            (summed over the rows)
//     dvalue       = -2 * vc * adv / B  (own),  -2 * lambda * vc * w * adv / B (other)
//   plus the entropy bonus, -ec * mean(H) per own block: dlog_std_j -= ec
//   (SNAC: once per agent).
// then back through the linear layers and ReLUs (log_std has no layers).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "agents/kernels.h"
#include "agents/net.h"

namespace seac::agents {
namespace {

// The softmax of logits `z` over the available actions of mask `m`: log p
// into logp (-inf where unavailable), p into p (0 there); returns the
// entropy -sum p log p over the available actions. The same float
// arithmetic as the unmasked rows, restricted to the available entries.
float masked_log_softmax(const float* z, const std::uint8_t* m, int A, float* logp, float* p) {
  float mx = -std::numeric_limits<float>::infinity();
  for (int j = 0; j < A; ++j)
    if (m[j]) mx = std::max(mx, z[j]);
  float sum = 0.f;
  for (int j = 0; j < A; ++j)
    if (m[j]) sum += std::exp(z[j] - mx);
  const float lse = mx + std::log(sum);
  float h = 0.f;
  for (int j = 0; j < A; ++j) {
    if (!m[j]) {
      logp[j] = -std::numeric_limits<float>::infinity();
      p[j] = 0.f;
      continue;
    }
    logp[j] = z[j] - lse;
    p[j] = std::exp(logp[j]);
    h -= p[j] * logp[j];
  }
  return h;
}

class FastBackend final : public NetBackend {
 public:
  FastBackend(int num_nets, const NetShape& shape, const AdamConfig& adam, int max_rows)
      : layout_(shape), adam_(adam), nets_(num_nets), rows_(std::max(max_rows, 1)) {
    const long P = static_cast<long>(num_nets) * layout_.count;
    params_.assign(P, 0.f);
    grads_.assign(P, 0.f);
    exp_avg_.assign(P, 0.f);
    exp_avg_sq_.assign(P, 0.f);
    steps_.assign(num_nets, 0);
    const long H = shape.hidden, A = shape.actions;
    a1_.resize(rows_ * H);
    a2_.resize(rows_ * H);
    c1_.resize(rows_ * H);
    c2_.resize(rows_ * H);
    z_.resize(rows_ * A);
    v_.resize(rows_);
    dz_.resize(rows_ * A);
    dv_.resize(rows_);
    d2_.resize(rows_ * H);
    d1_.resize(rows_ * H);
    totals_.resize(num_nets);
    norms_.resize(num_nets);
    logp_row_.resize(A);
    p_row_.resize(A);
    inv_std_.resize(A);
    dls_.resize(A);
  }

  int num_nets() const override { return nets_; }
  const ParamLayout& layout() const override { return layout_; }

  void forward(int net, const float* obs, int n, float* head, float* values) override {
    for (int r0 = 0; r0 < n; r0 += rows_) {
      const int m = std::min(rows_, n - r0);
      run_forward(net, obs + static_cast<long>(r0) * layout_.shape.obs, m, true);
      std::memcpy(head + static_cast<long>(r0) * layout_.shape.actions, z_.data(),
                  sizeof(float) * m * layout_.shape.actions);
      std::memcpy(values + r0, v_.data(), sizeof(float) * m);
    }
  }

  void log_std(int net, float* out) const override {
    if (layout_.ls < 0) throw std::logic_error("fast backend: log_std of a Categorical policy");
    std::memcpy(out, net_params(net) + layout_.ls, sizeof(float) * layout_.shape.actions);
  }

  void values(int net, const float* obs, int n, float* values) override {
    for (int r0 = 0; r0 < n; r0 += rows_) {
      const int m = std::min(rows_, n - r0);
      run_forward(net, obs + static_cast<long>(r0) * layout_.shape.obs, m, false);
      std::memcpy(values + r0, v_.data(), sizeof(float) * m);
    }
  }

  void update(const UpdateBatch& b, UpdateStats& st) override {
    double* totals = totals_.data();
    float* norms = norms_.data();
    compute(b, st, totals);
    for (int n = 0; n < nets_; ++n) {
      if (!std::isfinite(totals[n]))
        throw std::runtime_error("learner update: non-finite loss (" + std::to_string(totals[n]) +
                                 ") for agent " + std::to_string(n));
      const double norm =
          std::sqrt(squared_norm(layout_.count, grads_.data() + static_cast<long>(n) * layout_.count));
      if (!std::isfinite(norm))
        throw std::runtime_error("learner update: non-finite gradient norm for agent " +
                                 std::to_string(n));
      norms[n] = static_cast<float>(norm);
    }
    // torch.nn.utils.clip_grad_norm_: scale by max_norm / (norm + 1e-6) when below 1.
    for (int n = 0; n < nets_; ++n) {
      const double clip = b.max_grad_norm / (static_cast<double>(norms[n]) + 1e-6);
      if (clip < 1.0)
        scale(layout_.count, static_cast<float>(clip),
              grads_.data() + static_cast<long>(n) * layout_.count);
    }
    for (int n = 0; n < nets_; ++n) adam_step(n);
    for (int k = 0; k < b.num_agents; ++k) st.grad_norm[k] = norms[b.algo == Algo::kSnac ? 0 : k];
  }

  void loss_and_grad(const UpdateBatch& b, UpdateStats& st, float* grads, float* losses) override {
    double* totals = totals_.data();
    compute(b, st, totals);
    std::memcpy(grads, grads_.data(), sizeof(float) * grads_.size());
    for (int n = 0; n < nets_; ++n) losses[n] = static_cast<float>(totals[n]);
  }

 private:
  // Forward, losses and backward of every network into grads_ (unclipped);
  // totals[n] is network n's loss.
  void compute(const UpdateBatch& b, UpdateStats& st, double* totals) {
    const int N = b.num_agents, B = b.batch, D = layout_.shape.obs, A = layout_.shape.actions;
    const bool iac = b.algo == Algo::kIac, snac = b.algo == Algo::kSnac;
    const bool gaussian = layout_.shape.gaussian;
    const int M = iac ? B : N * B;
    if (M > rows_) throw std::logic_error("fast backend: batch larger than its buffers");
    const float vc = b.value_coef, ec = b.entropy_coef, lam = b.seac_coef;
    const float inv_b = 1.f / static_cast<float>(B);
    const bool clip_w = b.is_clip > 0.f;
    double w_sum = 0, w_min = 0, w_max = 0;
    long w_count = 0, w_above_10 = 0;
    // Importance weight statistics (before clipping) and the weight the
    // terms use.
    auto weight = [&](float w) {
      if (w_count == 0 || w < w_min) w_min = w;
      if (w_count == 0 || w > w_max) w_max = w;
      w_sum += w;
      ++w_count;
      if (w > 10.f) ++w_above_10;
      return clip_w && w > b.is_clip ? b.is_clip : w;
    };
    float* logp_row = logp_row_.data();
    float* p_row = p_row_.data();

    for (int n = 0; n < nets_; ++n) {
      const int first_block = iac ? n : 0;
      const float* x = b.obs + static_cast<long>(first_block) * B * D;
      run_forward(n, x, M, true);

      // Gaussian: the network's log_std, 1/sigma and the (row-independent) entropy.
      const float* ls = gaussian ? net_params(n) + layout_.ls : nullptr;
      float h_gauss = 0.f;
      if (gaussian)
        for (int j = 0; j < A; ++j) {
          inv_std_[j] = std::exp(-ls[j]);
          h_gauss += 0.5f + kHalfLog2Pi + ls[j];
          dls_[j] = 0.0;
        }

      // Losses and their gradients with respect to logits and values.
      double total = 0;
      const int blocks = iac ? 1 : N;
      if (!snac) {
        st.seac_policy_loss[n] = 0.f;
        st.seac_value_loss[n] = 0.f;
      }
      for (int bi = 0; bi < blocks; ++bi) {
        const int k = first_block + bi;
        const bool own = snac || k == n;
        const float* ret = b.returns_for(n, k);
        const float* old_lp = b.old_logp + static_cast<long>(k) * B;
        double pol = 0, val = 0, ent = 0;
        if (gaussian) {
          const float* act = b.cont_actions + static_cast<long>(k) * B * A;
          for (int s = 0; s < B; ++s) {
            const long r = static_cast<long>(bi) * B + s;
            const float* mu = z_.data() + r * A;
            const float* a = act + static_cast<long>(s) * A;
            float* dz = dz_.data() + r * A;
            const float lp = gaussian_log_prob(A, a, mu, ls, inv_std_.data());
            const float adv = ret[s] - v_[r];
            float coef;  // c of the comment block above
            if (own) {
              pol += -adv * lp;
              val += adv * adv;
              ent += h_gauss;
              coef = adv * inv_b;
              dv_[r] = -2.f * vc * adv * inv_b;
            } else {
              const float w = weight(std::exp(lp - old_lp[s]));
              pol += -w * lp * adv;
              val += w * adv * adv;
              coef = lam * w * adv * inv_b;
              dv_[r] = -2.f * lam * vc * w * adv * inv_b;
            }
            for (int j = 0; j < A; ++j) {
              const float u = (a[j] - mu[j]) * inv_std_[j];
              dz[j] = -coef * u * inv_std_[j];
              dls_[j] += coef * (1.f - u * u);
            }
          }
          if (own)
            for (int j = 0; j < A; ++j) dls_[j] -= ec;
        } else {
          const int* act = b.actions + static_cast<long>(k) * B;
          const std::uint8_t* masks = b.masks ? b.masks + static_cast<long>(k) * B * A : nullptr;
          for (int s = 0; s < B; ++s) {
            const long r = static_cast<long>(bi) * B + s;
            const float* z = z_.data() + r * A;
            float* dz = dz_.data() + r * A;
            const std::uint8_t* m = masks ? masks + static_cast<long>(s) * A : nullptr;
            float h = 0.f;
            if (!m) {
              float mx = z[0];
              for (int j = 1; j < A; ++j) mx = std::max(mx, z[j]);
              float sum = 0.f;
              for (int j = 0; j < A; ++j) sum += std::exp(z[j] - mx);
              const float lse = mx + std::log(sum);
              for (int j = 0; j < A; ++j) {
                logp_row[j] = z[j] - lse;
                p_row[j] = std::exp(logp_row[j]);
                h -= p_row[j] * logp_row[j];
              }
            } else {
              h = masked_log_softmax(z, m, A, logp_row, p_row);
            }
            const int a = act[s];
            const float lp = logp_row[a];
            const float adv = ret[s] - v_[r];
            float coef;  // multiplies (p - onehot)
            if (own) {
              pol += -adv * lp;
              val += adv * adv;
              ent += h;
              coef = adv * inv_b;
              dv_[r] = -2.f * vc * adv * inv_b;
              for (int j = 0; j < A; ++j) {
                const float p = p_row[j];
                dz[j] = coef * (p - (j == a ? 1.f : 0.f)) + ec * inv_b * p * (logp_row[j] + h);
              }
              if (m)  // an unavailable logit is out of the softmax: no gradient (p = 0, log p = -inf)
                for (int j = 0; j < A; ++j)
                  if (!m[j]) dz[j] = 0.f;
            } else {
              const float w = weight(p_row[a] / (std::exp(old_lp[s]) + 1e-7f));
              pol += -w * lp * adv;
              val += w * adv * adv;
              coef = lam * w * adv * inv_b;
              dv_[r] = -2.f * lam * vc * w * adv * inv_b;
              for (int j = 0; j < A; ++j) dz[j] = coef * (p_row[j] - (j == a ? 1.f : 0.f));
            }
          }
        }
        pol /= B;
        val /= B;
        ent /= B;
        if (own) {
          total += pol + vc * val - ec * ent;
          st.policy_loss[k] = static_cast<float>(pol);
          st.value_loss[k] = static_cast<float>(val);
          st.entropy[k] = static_cast<float>(ent);
          if (snac) {
            st.seac_policy_loss[k] = 0.f;
            st.seac_value_loss[k] = 0.f;
          }
        } else {
          total += lam * pol + lam * vc * val;
          st.seac_policy_loss[n] += static_cast<float>(pol);
          st.seac_value_loss[n] += static_cast<float>(val);
        }
      }
      totals[n] = total;
      backward(n, x, M);
      if (gaussian) {
        float* g = grads_.data() + static_cast<long>(n) * layout_.count + layout_.ls;
        for (int j = 0; j < A; ++j) g[j] = static_cast<float>(dls_[j]);
      }
    }
    st.importance_weight_mean = w_count ? static_cast<float>(w_sum / w_count) : 0.f;
    st.importance_weight_min = static_cast<float>(w_min);
    st.importance_weight_max = static_cast<float>(w_max);
    st.importance_weight_frac_above_10 =
        w_count ? static_cast<float>(static_cast<double>(w_above_10) / static_cast<double>(w_count)) : 0.f;
  }


 public:
  void get_params(float* out) const override {
    std::memcpy(out, params_.data(), sizeof(float) * params_.size());
  }
  void set_params(const float* in) override {
    std::memcpy(params_.data(), in, sizeof(float) * params_.size());
  }
  void get_optim(float* exp_avg, float* exp_avg_sq, std::int64_t* steps) const override {
    std::memcpy(exp_avg, exp_avg_.data(), sizeof(float) * exp_avg_.size());
    std::memcpy(exp_avg_sq, exp_avg_sq_.data(), sizeof(float) * exp_avg_sq_.size());
    std::copy(steps_.begin(), steps_.end(), steps);
  }
  void set_optim(const float* exp_avg, const float* exp_avg_sq,
                 const std::int64_t* steps) override {
    std::memcpy(exp_avg_.data(), exp_avg, sizeof(float) * exp_avg_.size());
    std::memcpy(exp_avg_sq_.data(), exp_avg_sq, sizeof(float) * exp_avg_sq_.size());
    std::copy(steps, steps + nets_, steps_.begin());
  }

 private:
  const float* net_params(int n) const { return params_.data() + static_cast<long>(n) * layout_.count; }

  // Forward of network `n` on m <= rows_ rows into the scratch buffers.
  void run_forward(int n, const float* x, int m, bool with_actor) {
    const ParamLayout& L = layout_;
    const int D = L.shape.obs, H = L.shape.hidden, A = L.shape.actions;
    const float* p = net_params(n);
    gemm_nt(m, H, D, x, D, p + L.w1c, D, c1_.data(), H);
    add_bias_relu(m, H, p + L.b1c, c1_.data());
    gemm_nt(m, H, H, c1_.data(), H, p + L.w2c, H, c2_.data(), H);
    add_bias_relu(m, H, p + L.b2c, c2_.data());
    const float* wv = p + L.wv;
    const float bv = p[L.bv];
    for (int r = 0; r < m; ++r) {
      const float* row = c2_.data() + static_cast<long>(r) * H;
      float acc = 0.f;
      for (int j = 0; j < H; ++j) acc += row[j] * wv[j];
      v_[r] = acc + bv;
    }
    if (!with_actor) return;
    gemm_nt(m, H, D, x, D, p + L.w1a, D, a1_.data(), H);
    add_bias_relu(m, H, p + L.b1a, a1_.data());
    gemm_nt(m, H, H, a1_.data(), H, p + L.w2a, H, a2_.data(), H);
    add_bias_relu(m, H, p + L.b2a, a2_.data());
    gemm_nt(m, A, H, a2_.data(), H, p + L.wp, H, z_.data(), A);
    add_bias(m, A, p + L.bp, z_.data());
  }

  // Gradients of network `n` from dz_/dv_ and the activations of the last
  // run_forward on the same m rows; writes grads_ (overwrites).
  void backward(int n, const float* x, int m) {
    const ParamLayout& L = layout_;
    const int D = L.shape.obs, H = L.shape.hidden, A = L.shape.actions;
    const float* p = net_params(n);
    float* g = grads_.data() + static_cast<long>(n) * L.count;
    const long mh = static_cast<long>(m) * H;
    // Actor: head, layer 2, layer 1.
    gemm_tn(A, H, m, dz_.data(), A, a2_.data(), H, g + L.wp, H);
    col_sums(m, A, dz_.data(), g + L.bp);
    gemm_nn(m, H, A, dz_.data(), A, p + L.wp, H, d2_.data(), H);
    relu_mask(mh, a2_.data(), d2_.data());
    gemm_tn(H, H, m, d2_.data(), H, a1_.data(), H, g + L.w2a, H);
    col_sums(m, H, d2_.data(), g + L.b2a);
    gemm_nn(m, H, H, d2_.data(), H, p + L.w2a, H, d1_.data(), H);
    relu_mask(mh, a1_.data(), d1_.data());
    gemm_tn(H, D, m, d1_.data(), H, x, D, g + L.w1a, D);
    col_sums(m, H, d1_.data(), g + L.b1a);
    // Critic: head (a vector), layer 2, layer 1.
    const float* wv = p + L.wv;
    float* gwv = g + L.wv;
    std::fill(gwv, gwv + H, 0.f);
    float gbv = 0.f;
    for (int r = 0; r < m; ++r) {
      const float dv = dv_[r];
      const float* c2 = c2_.data() + static_cast<long>(r) * H;
      float* d2 = d2_.data() + static_cast<long>(r) * H;
      for (int j = 0; j < H; ++j) {
        gwv[j] += dv * c2[j];
        d2[j] = c2[j] > 0.f ? dv * wv[j] : 0.f;
      }
      gbv += dv;
    }
    g[L.bv] = gbv;
    gemm_tn(H, H, m, d2_.data(), H, c1_.data(), H, g + L.w2c, H);
    col_sums(m, H, d2_.data(), g + L.b2c);
    gemm_nn(m, H, H, d2_.data(), H, p + L.w2c, H, d1_.data(), H);
    relu_mask(mh, c1_.data(), d1_.data());
    gemm_tn(H, D, m, d1_.data(), H, x, D, g + L.w1c, D);
    col_sums(m, H, d1_.data(), g + L.b1c);
  }

  // torch.optim.Adam (no weight decay, no amsgrad) on network n.
  void adam_step(int n) {
    const long off = static_cast<long>(n) * layout_.count;
    const std::int64_t t = ++steps_[n];
    const double bc1 = 1.0 - std::pow(adam_.beta1, static_cast<double>(t));
    const double bc2 = 1.0 - std::pow(adam_.beta2, static_cast<double>(t));
    const float step_size = static_cast<float>(adam_.lr / bc1);
    const float sqrt_bc2 = static_cast<float>(std::sqrt(bc2));
    const float b1 = static_cast<float>(adam_.beta1), b2 = static_cast<float>(adam_.beta2);
    const float one_b1 = static_cast<float>(1.0 - adam_.beta1);
    const float one_b2 = static_cast<float>(1.0 - adam_.beta2);
    const float eps = static_cast<float>(adam_.eps);
    adam_kernel(layout_.count, params_.data() + off, grads_.data() + off, exp_avg_.data() + off,
                exp_avg_sq_.data() + off, b1, one_b1, b2, one_b2, step_size, sqrt_bc2, eps);
  }

  ParamLayout layout_;
  AdamConfig adam_;
  int nets_;
  int rows_;
  std::vector<float> params_, grads_, exp_avg_, exp_avg_sq_;
  std::vector<std::int64_t> steps_;
  std::vector<float> a1_, a2_, c1_, c2_, z_, v_, dz_, dv_, d2_, d1_;
  // Per-call scratch, sized once: losses and norms per net, one row's
  // Categorical log-probabilities / probabilities, the Gaussian's 1/sigma and
  // log_std gradient.
  std::vector<double> totals_;
  std::vector<float> norms_;
  std::vector<float> logp_row_, p_row_, inv_std_;
  std::vector<double> dls_;
};

}  // namespace

std::unique_ptr<NetBackend> make_fast_backend(int num_nets, const NetShape& shape,
                                           const AdamConfig& adam, int max_rows) {
  return std::make_unique<FastBackend>(num_nets, shape, adam, max_rows);
}

}  // namespace seac::agents
