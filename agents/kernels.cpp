// The elementwise kernels of agents/kernels.h.
#include "agents/kernels.h"

#include <cmath>

namespace seac::agents {

// Hot elementwise loops, cloned for AVX2/FMA-class CPUs (x86-64-v3) and the
// baseline, picked at load time; the file is compiled with -fno-math-errno
// so that sqrt vectorises. No floating-point contraction (ISO C++ mode), so
// both clones give identical results.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SEAC_HOT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define SEAC_HOT_CLONES
#endif

SEAC_HOT_CLONES void add_bias_relu(int M, int N, const float* __restrict bias, float* __restrict C) {
  for (int r = 0; r < M; ++r) {
    float* __restrict row = C + static_cast<long>(r) * N;
    for (int j = 0; j < N; ++j) {
      const float v = row[j] + bias[j];
      row[j] = v < 0.f ? 0.f : v;  // NaN stays NaN, as in torch.relu
    }
  }
}
SEAC_HOT_CLONES void add_bias(int M, int N, const float* __restrict bias, float* __restrict C) {
  for (int r = 0; r < M; ++r) {
    float* __restrict row = C + static_cast<long>(r) * N;
    for (int j = 0; j < N; ++j) row[j] += bias[j];
  }
}
// db = column sums of G [M x N].
SEAC_HOT_CLONES void col_sums(int M, int N, const float* __restrict G, float* __restrict db) {
  for (int j = 0; j < N; ++j) db[j] = 0.f;
  for (int r = 0; r < M; ++r) {
    const float* __restrict row = G + static_cast<long>(r) * N;
    for (int j = 0; j < N; ++j) db[j] += row[j];
  }
}
// G *= (act > 0), elementwise (ReLU backward).
SEAC_HOT_CLONES void relu_mask(long n, const float* __restrict act, float* __restrict G) {
  for (long i = 0; i < n; ++i) G[i] = act[i] > 0.f ? G[i] : 0.f;
}

// One torch.optim.Adam step (no weight decay, no amsgrad) over n floats.
SEAC_HOT_CLONES void adam_kernel(long n, float* __restrict p, const float* __restrict g,
                                 float* __restrict m, float* __restrict v, float b1, float one_b1,
                                 float b2, float one_b2, float step_size, float sqrt_bc2,
                                 float eps) {
  for (long i = 0; i < n; ++i) {
    const float mi = m[i] * b1 + one_b1 * g[i];
    const float vi = v[i] * b2 + one_b2 * g[i] * g[i];
    m[i] = mi;
    v[i] = vi;
    p[i] = p[i] - step_size * (mi / (std::sqrt(vi) / sqrt_bc2 + eps));
  }
}

// Sum of squares in 16 float lanes, combined in double.
SEAC_HOT_CLONES double squared_norm(long n, const float* __restrict g) {
  float acc[16] = {0.f};
  long i = 0;
  for (; i + 16 <= n; i += 16)
    for (int k = 0; k < 16; ++k) acc[k] += g[i + k] * g[i + k];
  double total = 0;
  for (; i < n; ++i) total += static_cast<double>(g[i]) * g[i];
  for (float a : acc) total += a;
  return total;
}

SEAC_HOT_CLONES void scale(long n, float c, float* __restrict g) {
  for (long i = 0; i < n; ++i) g[i] *= c;
}

}  // namespace seac::agents
