#pragma once
// The one matrix product of the engine, row-major, BLAS-style:
//   C[M, N] = alpha * op(A) op(B) + beta * C
// op(A) is [M, K] (A stored [K, M] when trans_a), op(B) is [K, N] (B stored
// [N, K] when trans_b). lda/ldb/ldc are row strides in floats.
//
// Large products run on our packed AVX-512 kernel (gemm_kernel.cpp), small or
// thin ones on Eigen's. Outside a parallel region the product is split over
// the OpenMP threads by rows (or columns) of C; the summation order over k does
// not depend on the split, so results are the same for every thread count.
#include <cstdint>

namespace roctomap::nn {

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc);

// The same with an epilogue applied to every element of C once the product is
// complete: C[i, j] = act(C[i, j] + bias[j]) (bias may be null; relu or not).
void gemm_bias_act(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, const float* A,
                   int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc,
                   const float* bias, bool relu);

}  // namespace roctomap::nn
