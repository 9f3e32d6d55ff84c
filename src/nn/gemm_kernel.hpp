#pragma once
// Packed single-precision GEMM for AVX-512 (Goto's blocking): panels of
// op(B) (KC x NR) and op(A) (MR x KC) are packed k-major, and a 12 x 32
// register tile of C accumulates in 24 zmm registers. Single-threaded; see
// gemm.hpp for the threading and the contract.
#include <cstdint>

namespace roctomap::nn {

// Whether this build has the kernel (compiled with AVX-512F).
bool gemm_kernel_available();

void gemm_kernel(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha,
                 const float* A, int64_t lda, const float* B, int64_t ldb, float beta, float* C,
                 int64_t ldc, const float* bias, bool relu);

}  // namespace roctomap::nn
