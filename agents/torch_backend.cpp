// The LibTorch reference backend: one upstream-shaped Policy module per
// network (parameter names as in seac/model.py; a Gaussian policy's head as
// a2c-ppo-acktr's DiagGaussian: dist.fc_mean and dist.logstd), autograd
// losses written as seac/a2c.py writes them, torch::nn::utils::clip_grad_norm_
// and torch::optim::Adam per network. The fast backend is tested against it.
// With action masks (UpdateBatch::masks) the Categorical's unavailable
// logits are set to -inf before log_softmax, as a masked Categorical is.
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "agents/torch_adam.h"

#include "agents/net.h"

namespace seac::agents {
namespace {

struct MlpBaseImpl : torch::nn::Module {
  MlpBaseImpl(int obs, int hidden) {
    namespace nn = torch::nn;
    actor = register_module("actor", nn::Sequential(nn::Linear(obs, hidden), nn::ReLU(),
                                                     nn::Linear(hidden, hidden), nn::ReLU()));
    critic = register_module("critic", nn::Sequential(nn::Linear(obs, hidden), nn::ReLU(),
                                                       nn::Linear(hidden, hidden), nn::ReLU()));
    critic_linear = register_module("critic_linear", nn::Linear(hidden, 1));
  }
  torch::nn::Sequential actor{nullptr}, critic{nullptr};
  torch::nn::Linear critic_linear{nullptr};
};
TORCH_MODULE(MlpBase);

struct CategoricalHeadImpl : torch::nn::Module {
  CategoricalHeadImpl(int hidden, int actions) {
    linear = register_module("linear", torch::nn::Linear(hidden, actions));
  }
  torch::nn::Linear linear{nullptr};
};
TORCH_MODULE(CategoricalHead);

// Means from a linear layer, state-independent log standard deviations.
struct DiagGaussianHeadImpl : torch::nn::Module {
  DiagGaussianHeadImpl(int hidden, int actions) {
    fc_mean = register_module("fc_mean", torch::nn::Linear(hidden, actions));
    logstd = register_parameter("logstd", torch::zeros({actions}));
  }
  torch::nn::Linear fc_mean{nullptr};
  torch::Tensor logstd;
};
TORCH_MODULE(DiagGaussianHead);

struct PolicyImpl : torch::nn::Module {
  explicit PolicyImpl(const NetShape& s) {
    base = register_module("base", MlpBase(s.obs, s.hidden));
    if (s.gaussian)
      gauss = register_module("dist", DiagGaussianHead(s.hidden, s.actions));
    else
      dist = register_module("dist", CategoricalHead(s.hidden, s.actions));
  }
  // Returns {values [n], head [n][actions]} (logits, or Gaussian means).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x) {
    torch::Tensor v = base->critic_linear(base->critic->forward(x)).squeeze(1);
    const torch::Tensor h = base->actor->forward(x);
    return {v, dist ? dist->linear(h) : gauss->fc_mean(h)};
  }
  torch::Tensor value(const torch::Tensor& x) {
    return base->critic_linear(base->critic->forward(x)).squeeze(1);
  }
  MlpBase base{nullptr};
  CategoricalHead dist{nullptr};
  DiagGaussianHead gauss{nullptr};
};
TORCH_MODULE(Policy);

class TorchBackend final : public NetBackend {
 public:
  TorchBackend(int num_nets, const NetShape& shape, const AdamConfig& adam)
      : layout_(shape) {
    const auto tensors = layout_.tensors();
    for (int n = 0; n < num_nets; ++n) {
      nets_.emplace_back(shape);
      // The parameters in the canonical order, found by name (a module's own
      // parameters come before its submodules', so dist.logstd would
      // otherwise precede dist.fc_mean).
      const auto named = nets_.back()->named_parameters();
      if (named.size() != tensors.size())
        throw std::logic_error("torch backend: unexpected parameter count");
      std::vector<torch::Tensor> ordered;
      for (const ParamTensor& t : tensors) {
        const torch::Tensor* p = named.find(t.name);
        if (!p || p->numel() != t.size())
          throw std::logic_error("torch backend: parameter " + t.name +
                                 " does not match the canonical layout");
        ordered.push_back(*p);
      }
      params_.push_back(ordered);
      optims_.push_back(std::make_unique<torch::optim::Adam>(
          ordered,
          torch::optim::AdamOptions(adam.lr).eps(adam.eps).betas({adam.beta1, adam.beta2})));
    }
  }

  int num_nets() const override { return static_cast<int>(nets_.size()); }
  const ParamLayout& layout() const override { return layout_; }

  void forward(int net, const float* obs, int n, float* logits, float* values) override {
    torch::NoGradGuard guard;
    auto [v, z] = nets_[net]->forward(blob(obs, {n, layout_.shape.obs}));
    z = z.contiguous();
    std::memcpy(logits, z.data_ptr<float>(), sizeof(float) * n * layout_.shape.actions);
    std::memcpy(values, v.contiguous().data_ptr<float>(), sizeof(float) * n);
  }

  void log_std(int net, float* out) const override {
    if (!layout_.shape.gaussian) throw std::logic_error("torch backend: log_std of a Categorical policy");
    const torch::Tensor ls = nets_[net]->gauss->logstd.detach().contiguous();
    std::memcpy(out, ls.data_ptr<float>(), sizeof(float) * layout_.shape.actions);
  }

  void values(int net, const float* obs, int n, float* values) override {
    torch::NoGradGuard guard;
    auto v = nets_[net]->value(blob(obs, {n, layout_.shape.obs})).contiguous();
    std::memcpy(values, v.data_ptr<float>(), sizeof(float) * n);
  }

  void update(const UpdateBatch& b, UpdateStats& st) override {
    const std::vector<float> totals = compute(b, st);
    for (int n = 0; n < num_nets(); ++n)
      if (!std::isfinite(totals[n]))
        throw std::runtime_error("learner update: non-finite loss (" + std::to_string(totals[n]) +
                                 ") for agent " + std::to_string(n));
    std::vector<float> norms(static_cast<std::size_t>(num_nets()));
    for (int n = 0; n < num_nets(); ++n) {
      const double norm = torch::nn::utils::clip_grad_norm_(params_[n], b.max_grad_norm);
      if (!std::isfinite(norm))
        throw std::runtime_error("learner update: non-finite gradient norm for agent " +
                                 std::to_string(n));
      norms[n] = static_cast<float>(norm);
    }
    for (int n = 0; n < num_nets(); ++n) optims_[n]->step();
    for (int k = 0; k < b.num_agents; ++k) st.grad_norm[k] = norms[b.algo == Algo::kSnac ? 0 : k];
  }

  void loss_and_grad(const UpdateBatch& b, UpdateStats& st, float* grads, float* losses) override {
    const std::vector<float> totals = compute(b, st);
    for (int n = 0; n < num_nets(); ++n) {
      losses[n] = totals[n];
      float* dst = grads + static_cast<long>(n) * layout_.count;
      for (const auto& p : params_[n]) {
        const torch::Tensor g = p.grad().contiguous();
        std::memcpy(dst, g.data_ptr<float>(), sizeof(float) * g.numel());
        dst += g.numel();
      }
    }
  }

 private:
  // Losses of every network, backward into the parameters' .grad.
  std::vector<float> compute(const UpdateBatch& b, UpdateStats& st) {
    std::vector<float> totals(static_cast<std::size_t>(num_nets()));
    const int N = b.num_agents, B = b.batch, D = layout_.shape.obs, A = layout_.shape.actions;
    const bool gaussian = layout_.shape.gaussian;
    const torch::Tensor obs_all = blob(b.obs, {N * B, D});
    const torch::Tensor act_all =
        gaussian ? blob(b.cont_actions, {N * B, A})
                 : torch::from_blob(const_cast<int*>(b.actions), {N * B}, torch::kInt32).to(torch::kLong);
    const torch::Tensor old_logp = blob(b.old_logp, {N, B});
    // Action masks: the rows' available actions ([N * B, A], true = available).
    const torch::Tensor avail =
        b.masks && !gaussian
            ? torch::from_blob(const_cast<std::uint8_t*>(b.masks), {N * B, A}, torch::kUInt8).to(torch::kBool)
            : torch::Tensor();
    const float vc = b.value_coef, ec = b.entropy_coef, lam = b.seac_coef;
    const double half_log_2pi = 0.5 * std::log(2.0 * 3.14159265358979323846);

    double w_sum = 0, w_min = 0, w_max = 0;
    long w_count = 0, w_above_10 = 0;
    for (int n = 0; n < num_nets(); ++n) {
      const bool iac = b.algo == Algo::kIac;
      const torch::Tensor x = iac ? obs_all.narrow(0, n * B, B) : obs_all;
      const torch::Tensor a = iac ? act_all.narrow(0, n * B, B) : act_all;
      const torch::Tensor m = !avail.defined() ? avail : iac ? avail.narrow(0, n * B, B) : avail;
      auto [values, head] = nets_[n]->forward(x);
      torch::Tensor logp, entropy;
      if (gaussian) {
        // torch.distributions.Normal(mu, exp(log_std)).log_prob(a).sum(-1),
        // entropy().sum(-1).
        const torch::Tensor log_std = nets_[n]->gauss->logstd;
        const torch::Tensor var = (2 * log_std).exp();
        logp = (-(a - head).pow(2) / (2 * var) - log_std - half_log_2pi).sum(1);
        entropy = (0.5 + half_log_2pi + log_std).sum().expand({head.size(0)});
      } else if (!m.defined()) {
        const torch::Tensor log_probs = torch::log_softmax(head, 1);
        logp = log_probs.gather(1, a.unsqueeze(1)).squeeze(1);
        entropy = -(log_probs.exp() * log_probs).sum(1);
      } else {
        // Unavailable logits at -inf leave the softmax (p = 0); their
        // log-probabilities are zeroed before p log p (0 * -inf would be NaN,
        // in the entropy and in its gradient).
        const torch::Tensor log_probs =
            torch::log_softmax(head.masked_fill(m.logical_not(), -std::numeric_limits<float>::infinity()), 1);
        logp = log_probs.gather(1, a.unsqueeze(1)).squeeze(1);
        entropy = -(log_probs.exp() * log_probs.masked_fill(m.logical_not(), 0.f)).sum(1);
      }
      // Block k of the rows: agent k's samples (IAC: only its own block 0).
      auto block = [&](const torch::Tensor& t, int k) { return iac ? t : t.narrow(0, k * B, B); };

      torch::Tensor total;
      if (b.algo == Algo::kSnac) {
        total = torch::zeros({}, torch::kFloat32);
        for (int k = 0; k < N; ++k) {
          const torch::Tensor adv = blob(b.returns_for(n, k), {B}) - block(values, k);
          const torch::Tensor policy_loss = -(adv.detach() * block(logp, k)).mean();
          const torch::Tensor value_loss = adv.pow(2).mean();
          const torch::Tensor ent = block(entropy, k).mean();
          total = total + policy_loss + vc * value_loss - ec * ent;
          st.policy_loss[k] = policy_loss.item<float>();
          st.value_loss[k] = value_loss.item<float>();
          st.entropy[k] = ent.item<float>();
          st.seac_policy_loss[k] = 0;
          st.seac_value_loss[k] = 0;
        }
      } else {
        const int i = n;
        const torch::Tensor adv = blob(b.returns_for(n, i), {B}) - block(values, i);
        const torch::Tensor policy_loss = -(adv.detach() * block(logp, i)).mean();
        const torch::Tensor value_loss = adv.pow(2).mean();
        const torch::Tensor ent = block(entropy, i).mean();
        torch::Tensor seac_policy = torch::zeros({}, torch::kFloat32);
        torch::Tensor seac_value = torch::zeros({}, torch::kFloat32);
        if (b.algo == Algo::kSeac) {
          for (int k = 0; k < N; ++k) {
            if (k == i) continue;
            const torch::Tensor lp = block(logp, k);
            const torch::Tensor other_adv = blob(b.returns_for(n, k), {B}) - block(values, k);
            // Densities are not probabilities: the Gaussian weight is the
            // exponentiated log-ratio (no epsilon).
            const torch::Tensor raw = gaussian ? (lp - old_logp[k]).exp().detach()
                                               : (lp.exp() / (old_logp[k].exp() + 1e-7)).detach();
            const float wmin = raw.min().item<float>(), wmax = raw.max().item<float>();
            if (w_count == 0 || wmin < w_min) w_min = wmin;
            if (w_count == 0 || wmax > w_max) w_max = wmax;
            w_sum += raw.sum().item<double>();
            w_above_10 += (raw > 10.f).sum().item<std::int64_t>();
            w_count += B;
            const torch::Tensor w = b.is_clip > 0.f ? raw.clamp_max(b.is_clip) : raw;
            seac_value = seac_value + (w * other_adv.pow(2)).mean();
            seac_policy = seac_policy + (-w * lp * other_adv.detach()).mean();
          }
        }
        total = policy_loss + vc * value_loss - ec * ent + lam * seac_policy +
                lam * vc * seac_value;
        st.policy_loss[i] = policy_loss.item<float>();
        st.value_loss[i] = value_loss.item<float>();
        st.entropy[i] = ent.item<float>();
        st.seac_policy_loss[i] = seac_policy.item<float>();
        st.seac_value_loss[i] = seac_value.item<float>();
      }
      totals[n] = total.item<float>();
      optims_[n]->zero_grad();
      total.backward();
    }
    st.importance_weight_mean = w_count ? static_cast<float>(w_sum / w_count) : 0.f;
    st.importance_weight_min = static_cast<float>(w_min);
    st.importance_weight_max = static_cast<float>(w_max);
    st.importance_weight_frac_above_10 =
        w_count ? static_cast<float>(static_cast<double>(w_above_10) / static_cast<double>(w_count)) : 0.f;
    return totals;
  }

 public:

  void get_params(float* out) const override {
    for (int n = 0; n < num_nets(); ++n) {
      float* dst = out + static_cast<long>(n) * layout_.count;
      for (const auto& p : params_[n]) {
        const torch::Tensor c = p.detach().contiguous();
        std::memcpy(dst, c.data_ptr<float>(), sizeof(float) * c.numel());
        dst += c.numel();
      }
    }
  }

  void set_params(const float* in) override {
    torch::NoGradGuard guard;
    for (int n = 0; n < num_nets(); ++n) {
      const float* src = in + static_cast<long>(n) * layout_.count;
      for (auto& p : params_[n]) {
        p.copy_(blob(src, p.sizes().vec()));
        src += p.numel();
      }
    }
  }

  void get_optim(float* exp_avg, float* exp_avg_sq, std::int64_t* steps) const override {
    for (int n = 0; n < num_nets(); ++n) {
      const long base = static_cast<long>(n) * layout_.count;
      get_adam_state(*optims_[n], params_[n], exp_avg + base, exp_avg_sq + base, steps + n);
    }
  }

  void set_optim(const float* exp_avg, const float* exp_avg_sq, const std::int64_t* steps) override {
    for (int n = 0; n < num_nets(); ++n) {
      const long base = static_cast<long>(n) * layout_.count;
      set_adam_state(*optims_[n], params_[n], exp_avg + base, exp_avg_sq + base, steps[n]);
    }
  }

 private:
  ParamLayout layout_;
  std::vector<Policy> nets_;
  std::vector<std::vector<torch::Tensor>> params_;  // per net, canonical order
  std::vector<std::unique_ptr<torch::optim::Adam>> optims_;
};

}  // namespace

std::unique_ptr<NetBackend> make_torch_backend(int num_nets, const NetShape& shape,
                                            const AdamConfig& adam) {
  return std::make_unique<TorchBackend>(num_nets, shape, adam);
}

}  // namespace seac::agents
