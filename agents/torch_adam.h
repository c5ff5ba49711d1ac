// What both LibTorch reference backends (torch_backend.cpp, q_torch_backend.cpp)
// share: float views of the canonical flat buffers, and torch::optim::Adam's
// per-parameter state to and from the canonical layout. Internal to
// seac::agents; include it only from those two files (it pulls in LibTorch).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

namespace seac::agents {

inline torch::Tensor blob(const float* p, std::vector<std::int64_t> sizes) {
  return torch::from_blob(const_cast<float*>(p), sizes, torch::kFloat32);
}

// The key torch::optim keeps a parameter's state under.
inline std::string state_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

// One network's Adam moments in the canonical order of `params` (a parameter
// that never stepped has no state in LibTorch: zeros) and its step count (0
// when none stepped).
inline void get_adam_state(const torch::optim::Adam& optim, const std::vector<torch::Tensor>& params,
                           float* exp_avg, float* exp_avg_sq, std::int64_t* steps) {
  long off = 0;
  *steps = 0;
  const auto& state = optim.state();
  for (const auto& p : params) {
    const auto it = state.find(state_key(p));
    if (it == state.end()) {
      std::fill(exp_avg + off, exp_avg + off + p.numel(), 0.f);
      std::fill(exp_avg_sq + off, exp_avg_sq + off + p.numel(), 0.f);
    } else {
      const auto& s = static_cast<const torch::optim::AdamParamState&>(*it->second);
      std::memcpy(exp_avg + off, s.exp_avg().contiguous().data_ptr<float>(), sizeof(float) * p.numel());
      std::memcpy(exp_avg_sq + off, s.exp_avg_sq().contiguous().data_ptr<float>(), sizeof(float) * p.numel());
      *steps = s.step();
    }
    off += p.numel();
  }
}

// The inverse: a step count of 0 leaves the network without state.
inline void set_adam_state(torch::optim::Adam& optim, const std::vector<torch::Tensor>& params,
                           const float* exp_avg, const float* exp_avg_sq, std::int64_t steps) {
  auto& state = optim.state();
  state.clear();
  if (steps == 0) return;
  long off = 0;
  for (const auto& p : params) {
    auto s = std::make_unique<torch::optim::AdamParamState>();
    s->step(steps);
    s->exp_avg(blob(exp_avg + off, p.sizes().vec()).clone());
    s->exp_avg_sq(blob(exp_avg_sq + off, p.sizes().vec()).clone());
    state[state_key(p)] = std::move(s);
    off += p.numel();
  }
}

}  // namespace seac::agents
