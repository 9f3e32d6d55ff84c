#pragma once
// Products with one right-hand side packed once for many calls: the LSTM's
// recurrent weight is multiplied by a few rows of h (or of the gate
// gradients) at every step of a segment, hundreds of times with the same
// matrix. gemm() packs op(B) on every call (our kernel) or the whole matrix
// (Eigen's), which costs more than a product of a few rows; here op(B) is
// transposed once into column panels of 32, k-major (a B stored [K, N] is
// read in place), and each product streams its A rows straight from memory
// through a register tile of up to 12 rows.
//   C[M, N] = A[M, K] op(B)[K, N] + beta * C   (beta 0 or 1; A row-major)
// Single-threaded; every element sums over k in order 0..K-1 whatever M is,
// so a row's result does not depend on the other rows of the call.
#include <cstdint>
#include <vector>

namespace roctomap::nn {

struct PackedRhs {
  int64_t K = 0, N = 0;
  // op(B) as given (B must outlive the products): read in place when stored
  // [K, N], and by gemm() in builds without AVX-512.
  const float* B = nullptr;
  int64_t ldb = 0;
  bool trans = false;
  // AVX-512 builds, B stored [N, K]: ceil(N / 32) panels of [K][32] floats.
  std::vector<float> panels;
};

// op(B) is [K, N]: B stored [N, K] when trans_b (as W in x W^T), else [K, N].
void pack_rhs(PackedRhs& out, bool trans_b, int64_t K, int64_t N, const float* B, int64_t ldb);

void gemm_packed_rhs(int64_t M, const float* A, int64_t lda, const PackedRhs& B, float beta, float* C, int64_t ldc);

}  // namespace roctomap::nn
