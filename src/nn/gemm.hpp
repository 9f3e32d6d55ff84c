#pragma once
// The one matrix product of the engine, row-major, BLAS-style:
//   C[M, N] = alpha * op(A) op(B) + beta * C
// op(A) is [M, K] (A stored [K, M] when trans_a), op(B) is [K, N] (B stored
// [N, K] when trans_b). lda/ldb/ldc are row strides in floats.
// Runs on Eigen's kernels, which use the OpenMP threads when not already
// inside a parallel region.
#include <cstdint>

namespace roctomap::nn {

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc);

}  // namespace roctomap::nn
