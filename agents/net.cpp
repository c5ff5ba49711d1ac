// Canonical parameter layout and upstream's orthogonal initialisation.
#include "agents/net.h"

#include <cmath>

#include <Eigen/Dense>

namespace seac::agents {

ParamLayout::ParamLayout(const NetShape& s) : shape(s) {
  const int D = s.obs, H = s.hidden, A = s.actions;
  int o = 0;
  auto take = [&o](int n) {
    const int at = o;
    o += n;
    return at;
  };
  w1a = take(H * D);
  b1a = take(H);
  w2a = take(H * H);
  b2a = take(H);
  w1c = take(H * D);
  b1c = take(H);
  w2c = take(H * H);
  b2c = take(H);
  wv = take(H);
  bv = take(1);
  wp = take(A * H);
  bp = take(A);
  ls = s.gaussian ? take(A) : -1;
  count = o;
}

std::vector<ParamTensor> ParamLayout::tensors() const {
  const int D = shape.obs, H = shape.hidden, A = shape.actions;
  const bool g = shape.gaussian;
  std::vector<ParamTensor> t = {
      {"base.actor.0.weight", H, D, w1a},     {"base.actor.0.bias", H, 0, b1a},
      {"base.actor.2.weight", H, H, w2a},     {"base.actor.2.bias", H, 0, b2a},
      {"base.critic.0.weight", H, D, w1c},    {"base.critic.0.bias", H, 0, b1c},
      {"base.critic.2.weight", H, H, w2c},    {"base.critic.2.bias", H, 0, b2c},
      {"base.critic_linear.weight", 1, H, wv}, {"base.critic_linear.bias", 1, 0, bv},
      {g ? "dist.fc_mean.weight" : "dist.linear.weight", A, H, wp},
      {g ? "dist.fc_mean.bias" : "dist.linear.bias", A, 0, bp},
  };
  if (g) t.push_back({"dist.logstd", A, 0, ls});
  return t;
}

namespace {

// torch.nn.init.orthogonal_ on a rows x cols weight: QR of a standard-normal
// matrix (transposed when rows < cols), columns of Q multiplied by the signs of
// R's diagonal, times gain.
void orthogonal(int rows, int cols, double gain, LearnerRng& rng, float* out) {
  const int big = rows >= cols ? rows : cols;
  const int small = rows >= cols ? cols : rows;
  Eigen::MatrixXd flat(big, small);
  // Draw in the weight's row-major order so the stream does not depend on
  // the transposition.
  Eigen::MatrixXd w(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) w(r, c) = rng.normal();
  if (rows >= cols)
    flat = w;
  else
    flat = w.transpose();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(flat);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(big, small);
  const Eigen::MatrixXd& r = qr.matrixQR();
  for (int j = 0; j < small; ++j)
    if (r(j, j) < 0) q.col(j) *= -1.0;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const double v = rows >= cols ? q(i, j) : q(j, i);
      out[static_cast<long>(i) * cols + j] = static_cast<float>(gain * v);
    }
}

}  // namespace

void init_params(const ParamLayout& layout, LearnerRng& rng, float* params) {
  const double relu_gain = std::sqrt(2.0);
  for (const ParamTensor& t : layout.tensors()) {
    float* p = params + t.offset;
    if (t.cols == 0) {  // biases and dist.logstd
      for (int i = 0; i < t.rows; ++i) p[i] = 0.f;
    } else {
      const bool policy_head = t.offset == layout.wp;
      orthogonal(t.rows, t.cols, policy_head ? 0.01 : relu_gain, rng, p);
    }
  }
}

}  // namespace seac::agents
