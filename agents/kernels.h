// The dense kernels both fast backends (agents/fast_backend.cpp for the
// actor-critics, agents/q_fast_backend.cpp for the Q-networks) are built
// from: sgemm wrappers for row-major layer weights, and the elementwise loops
// of the forward and backward pass and of Adam (agents/kernels.cpp).
#pragma once

#include <cblas.h>

namespace seac::agents {

// C[M x N] = A[M x K] * W^T, W row-major [N x K] (a layer's weight).
inline void gemm_nt(int M, int N, int K, const float* A, int lda, const float* W, int ldw,
                    float* C, int ldc) {
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, M, N, K, 1.f, A, lda, W, ldw, 0.f, C, ldc);
}
// C[M x N] = A[M x K] * W, W row-major [K x N].
inline void gemm_nn(int M, int N, int K, const float* A, int lda, const float* W, int ldw,
                    float* C, int ldc) {
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, M, N, K, 1.f, A, lda, W, ldw, 0.f, C,
              ldc);
}
// C[M x N] = G^T * X, G row-major [K x M], X row-major [K x N] (weight gradient).
inline void gemm_tn(int M, int N, int K, const float* G, int ldg, const float* X, int ldx,
                    float* C, int ldc) {
  cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, M, N, K, 1.f, G, ldg, X, ldx, 0.f, C, ldc);
}

// Row-wise C += bias, then ReLU (NaN stays NaN, as in torch.relu).
void add_bias_relu(int M, int N, const float* __restrict bias, float* __restrict C);
// Row-wise C += bias.
void add_bias(int M, int N, const float* __restrict bias, float* __restrict C);
// db = column sums of G [M x N].
void col_sums(int M, int N, const float* __restrict G, float* __restrict db);
// G *= (act > 0), elementwise (ReLU backward).
void relu_mask(long n, const float* __restrict act, float* __restrict G);
// One torch.optim.Adam step (no weight decay, no amsgrad) over n floats.
void adam_kernel(long n, float* __restrict p, const float* __restrict g, float* __restrict m,
                 float* __restrict v, float b1, float one_b1, float b2, float one_b2, float step_size,
                 float sqrt_bc2, float eps);
// Sum of squares in 16 float lanes, combined in double.
double squared_norm(long n, const float* __restrict g);
// g *= c.
void scale(long n, float c, float* __restrict g);

}  // namespace seac::agents
