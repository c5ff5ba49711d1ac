// The LibTorch reference Q backend: per network an online and a target
// QNetwork module (fc1, ReLU, fc2, ReLU, fc3: the names of upstream
// seac/seql/model.py), the DQN targets and the two MSE terms of
// agents/q_net.h written with autograd, torch::nn::utils::clip_grad_norm_
// and torch::optim::Adam per online network. The fast backend is tested
// against it.
//
// Until set_params, online network n holds init_q_params drawn from
// LearnerRng(n) and its target network a copy of it (LibTorch's own
// initialisation, drawn from its global generator, is overwritten).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "agents/torch_adam.h"

#include "agents/q_net.h"

namespace seac::agents {
namespace {

struct QNetworkImpl : torch::nn::Module {
  explicit QNetworkImpl(const QShape& s) {
    fc1 = register_module("fc1", torch::nn::Linear(s.obs, s.hidden));
    fc2 = register_module("fc2", torch::nn::Linear(s.hidden, s.hidden));
    fc3 = register_module("fc3", torch::nn::Linear(s.hidden, s.actions));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return fc3(torch::relu(fc2(torch::relu(fc1(x)))));
  }
  torch::nn::Linear fc1{nullptr}, fc2{nullptr}, fc3{nullptr};
};
TORCH_MODULE(QNetwork);

// A module's parameters in the canonical order, found by name.
std::vector<torch::Tensor> ordered_params(const QNetwork& net, const QLayout& layout) {
  const auto tensors = layout.tensors();
  const auto named = net->named_parameters();
  if (named.size() != tensors.size()) throw std::logic_error("torch Q backend: unexpected parameter count");
  std::vector<torch::Tensor> out;
  for (const ParamTensor& t : tensors) {
    const torch::Tensor* p = named.find(t.name);
    if (!p || p->numel() != t.size())
      throw std::logic_error("torch Q backend: parameter " + t.name + " does not match the canonical layout");
    out.push_back(*p);
  }
  return out;
}

void copy_out(const std::vector<torch::Tensor>& params, float* dst) {
  for (const auto& p : params) {
    const torch::Tensor c = p.detach().contiguous();
    std::memcpy(dst, c.data_ptr<float>(), sizeof(float) * c.numel());
    dst += c.numel();
  }
}

void copy_in(std::vector<torch::Tensor>& params, const float* src) {
  torch::NoGradGuard guard;
  for (auto& p : params) {
    p.copy_(blob(src, p.sizes().vec()));
    src += p.numel();
  }
}

class TorchQBackend final : public QBackend {
 public:
  TorchQBackend(int num_nets, const QShape& shape, const AdamConfig& adam) : layout_(shape) {
    if (num_nets < 1) throw std::invalid_argument("torch Q backend: need at least one network");
    std::vector<float> init(static_cast<std::size_t>(layout_.count));
    for (int n = 0; n < num_nets; ++n) {
      online_.emplace_back(shape);
      target_.emplace_back(shape);
      online_params_.push_back(ordered_params(online_.back(), layout_));
      target_params_.push_back(ordered_params(target_.back(), layout_));
      LearnerRng rng(static_cast<std::uint64_t>(n));
      init_q_params(layout_, rng, init.data());
      copy_in(online_params_.back(), init.data());
      copy_in(target_params_.back(), init.data());
      optims_.push_back(std::make_unique<torch::optim::Adam>(
          online_params_.back(),
          torch::optim::AdamOptions(adam.lr).eps(adam.eps).betas({adam.beta1, adam.beta2})));
    }
  }

  int num_nets() const override { return static_cast<int>(online_.size()); }
  const QLayout& layout() const override { return layout_; }

  void q_values(int net, const float* obs, int n, float* q) override {
    torch::NoGradGuard guard;
    const torch::Tensor out = online_[net]->forward(blob(obs, {n, layout_.shape.obs})).contiguous();
    std::memcpy(q, out.data_ptr<float>(), sizeof(float) * n * layout_.shape.actions);
  }

  QStats update(int net, const QBatch& batch) override {
    QStats st = compute(net, batch);
    const std::string who = "agent " + std::to_string(net);
    if (!std::isfinite(st.own_loss) || !std::isfinite(st.other_loss))
      throw std::runtime_error("Q update: non-finite loss (own " + std::to_string(st.own_loss) + ", other " +
                               std::to_string(st.other_loss) + ") for " + who);
    if (!std::isfinite(st.grad_norm))
      throw std::runtime_error("Q update: non-finite gradient norm (" + std::to_string(st.grad_norm) + ") for " +
                               who);
    const double norm = torch::nn::utils::clip_grad_norm_(online_params_[net], batch.max_grad_norm);
    st.grad_norm = static_cast<float>(norm);
    optims_[net]->step();
    return st;
  }

  QStats loss_and_grad(int net, const QBatch& batch, float* grad) override {
    const QStats st = compute(net, batch);
    for (const auto& p : online_params_[net]) {
      const torch::Tensor g = p.grad().defined() ? p.grad().contiguous() : torch::zeros_like(p);
      std::memcpy(grad, g.data_ptr<float>(), sizeof(float) * g.numel());
      grad += g.numel();
    }
    return st;
  }

  void soft_update(float tau) override {
    torch::NoGradGuard guard;
    for (int n = 0; n < num_nets(); ++n)
      for (std::size_t k = 0; k < online_params_[n].size(); ++k) {
        torch::Tensor& t = target_params_[n][k];
        t.copy_(t * (1.f - tau) + online_params_[n][k] * tau);
      }
  }

  void get_params(float* online, float* target) const override {
    for (int n = 0; n < num_nets(); ++n) {
      const long base = static_cast<long>(n) * layout_.count;
      copy_out(online_params_[n], online + base);
      copy_out(target_params_[n], target + base);
    }
  }

  void set_params(const float* online, const float* target) override {
    for (int n = 0; n < num_nets(); ++n) {
      const long base = static_cast<long>(n) * layout_.count;
      copy_in(online_params_[n], online + base);
      copy_in(target_params_[n], target + base);
    }
  }

  // A parameter that never stepped has no Adam state in LibTorch: zeros and
  // step 0.
  void get_optim(float* exp_avg, float* exp_avg_sq, std::int64_t* steps) const override {
    for (int n = 0; n < num_nets(); ++n) {
      const long base = static_cast<long>(n) * layout_.count;
      get_adam_state(*optims_[n], online_params_[n], exp_avg + base, exp_avg_sq + base, steps + n);
    }
  }

  void set_optim(const float* exp_avg, const float* exp_avg_sq, const std::int64_t* steps) override {
    for (int n = 0; n < num_nets(); ++n) {
      const long base = static_cast<long>(n) * layout_.count;
      set_adam_state(*optims_[n], online_params_[n], exp_avg + base, exp_avg_sq + base, steps[n]);
    }
  }

 private:
  // The targets y [R] of agent `i`'s update, with every network as it is now.
  torch::Tensor targets(int i, const QBatch& b) {
    torch::NoGradGuard guard;
    const int R = b.rows;
    const torch::Tensor next = blob(b.next_obs, {R, layout_.shape.obs});
    // With next-state masks, unavailable Q-values at -inf before every max / argmax.
    const torch::Tensor unavailable =
        b.next_masks ? torch::from_blob(const_cast<std::uint8_t*>(b.next_masks), {R, layout_.shape.actions},
                                        torch::kUInt8)
                           .eq(0)
                     : torch::Tensor();
    auto avail = [&](const torch::Tensor& q) {
      return unavailable.defined() ? q.masked_fill(unavailable, -std::numeric_limits<float>::infinity()) : q;
    };
    torch::Tensor bootstrap;  // [R]
    switch (b.targets) {
      case Targets::kSimple:
        bootstrap = std::get<0>(avail(target_[i]->forward(next)).max(1));
        break;
      case Targets::kDouble: {
        const torch::Tensor best = avail(online_[i]->forward(next)).argmax(1, true);
        bootstrap = target_[i]->forward(next).gather(1, best).squeeze(1);
        break;
      }
      case Targets::kOurDouble: {
        if (num_nets() < 2)
          throw std::invalid_argument("Q update: targets our-double need at least two networks");
        const int j = i == 0 ? 1 : 0;
        const torch::Tensor best = avail(online_[i]->forward(next)).argmax(1, true);
        bootstrap = online_[j]->forward(next).gather(1, best).squeeze(1);
        break;
      }
      case Targets::kOurClipped: {
        std::vector<torch::Tensor> maxima;
        for (int j = 0; j < num_nets(); ++j)
          maxima.push_back(std::get<0>(avail(online_[j]->forward(next)).max(1)));
        bootstrap = std::get<0>(torch::stack(maxima).min(0));
        break;
      }
    }
    if (b.done_mask) bootstrap = bootstrap * (1 - blob(b.dones, {R}));
    return blob(b.rewards, {R}) + b.gamma * bootstrap;
  }

  // Both loss terms, backward into the online network's .grad; grad_norm is
  // the total 2-norm of that gradient (as clip_grad_norm_ computes it).
  QStats compute(int i, const QBatch& b) {
    const int R = b.rows;
    if (i < 0 || i >= num_nets()) throw std::out_of_range("Q update: no network " + std::to_string(i));
    if (b.own_begin < 0 || b.own_begin > b.own_end || b.own_end > R)
      throw std::invalid_argument("Q update: own rows [" + std::to_string(b.own_begin) + ", " +
                                  std::to_string(b.own_end) + ") outside the batch of " + std::to_string(R));
    const torch::Tensor y = targets(i, b);
    const torch::Tensor actions =
        torch::from_blob(const_cast<int*>(b.actions), {R, 1}, torch::kInt32).to(torch::kLong);
    const torch::Tensor q = online_[i]->forward(blob(b.obs, {R, layout_.shape.obs})).gather(1, actions).squeeze(1);
    const torch::Tensor err = q - y;
    const int own_n = b.own_end - b.own_begin;
    const torch::Tensor own =
        own_n > 0 ? err.narrow(0, b.own_begin, own_n).pow(2).mean() : torch::zeros({}, torch::kFloat32);
    std::vector<torch::Tensor> others;
    if (b.own_begin > 0) others.push_back(err.narrow(0, 0, b.own_begin));
    if (b.own_end < R) others.push_back(err.narrow(0, b.own_end, R - b.own_end));
    const torch::Tensor other = others.empty() ? torch::zeros({}, torch::kFloat32) : torch::cat(others).pow(2).mean();
    const torch::Tensor total = own + b.lambda * other;
    optims_[i]->zero_grad();
    total.backward();

    QStats st;
    st.own_loss = own.item<float>();
    st.other_loss = other.item<float>();
    std::vector<torch::Tensor> norms;
    for (const auto& p : online_params_[i]) norms.push_back(p.grad().norm(2));
    st.grad_norm = torch::stack(norms).norm(2).item<float>();
    return st;
  }

  QLayout layout_;
  std::vector<QNetwork> online_, target_;
  std::vector<std::vector<torch::Tensor>> online_params_, target_params_;  // per net, canonical order
  std::vector<std::unique_ptr<torch::optim::Adam>> optims_;
};

}  // namespace

std::unique_ptr<QBackend> make_torch_q_backend(int num_nets, const QShape& shape, const AdamConfig& adam) {
  return std::make_unique<TorchQBackend>(num_nets, shape, adam);
}

}  // namespace seac::agents
