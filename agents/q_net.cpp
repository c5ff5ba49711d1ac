// The Q-network's canonical layout, PyTorch's default initialisation and the
// target-kind names (see agents/q_net.h).
#include "agents/q_net.h"

#include <cmath>
#include <stdexcept>

#include "agents/hyperparams.h"

namespace seac::agents {

QLayout::QLayout(const QShape& s) : shape(s) {
  const int D = s.obs, H = s.hidden, A = s.actions;
  int o = 0;
  auto take = [&o](int n) {
    const int at = o;
    o += n;
    return at;
  };
  w1 = take(H * D);
  b1 = take(H);
  w2 = take(H * H);
  b2 = take(H);
  w3 = take(A * H);
  b3 = take(A);
  count = o;
}

std::vector<ParamTensor> QLayout::tensors() const {
  const int D = shape.obs, H = shape.hidden, A = shape.actions;
  return {{"fc1.weight", H, D, w1}, {"fc1.bias", H, 0, b1}, {"fc2.weight", H, H, w2},
          {"fc2.bias", H, 0, b2},   {"fc3.weight", A, H, w3}, {"fc3.bias", A, 0, b3}};
}

void init_q_params(const QLayout& layout, LearnerRng& rng, float* params) {
  // Each layer's bound is 1/sqrt(fan_in) for its weight and its bias alike
  // (kaiming_uniform_(a=sqrt(5)) gives gain sqrt(1/3) * sqrt(3/fan_in)).
  const auto fill = [&](int offset, int n, int fan_in) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
    for (int k = 0; k < n; ++k) params[offset + k] = static_cast<float>((2.0 * rng.uniform() - 1.0) * bound);
  };
  const int D = layout.shape.obs, H = layout.shape.hidden, A = layout.shape.actions;
  fill(layout.w1, H * D, D);
  fill(layout.b1, H, D);
  fill(layout.w2, H * H, H);
  fill(layout.b2, H, H);
  fill(layout.w3, A * H, H);
  fill(layout.b3, A, H);
}

std::string targets_name(Targets t) {
  switch (t) {
    case Targets::kSimple: return "simple";
    case Targets::kDouble: return "double";
    case Targets::kOurDouble: return "our-double";
    case Targets::kOurClipped: return "our-clipped";
  }
  return "?";
}

Targets parse_targets(const std::string& s) {
  if (s == "simple") return Targets::kSimple;
  if (s == "double") return Targets::kDouble;
  if (s == "our-double") return Targets::kOurDouble;
  if (s == "our-clipped") return Targets::kOurClipped;
  throw std::runtime_error(
      one_line("hyperparameter targets: expected simple, double, our-double or our-clipped, got '" + s + "'"));
}

}  // namespace seac::agents
