#include "nn/gemm.hpp"

#include <Eigen/Core>

namespace roctomap::nn {
namespace {

using Stride = Eigen::OuterStride<>;
using RM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using CM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;

template <class AMap, class BMap>
void run(const AMap& a, const BMap& b, float alpha, float beta, float* C, int64_t M, int64_t N,
         int64_t ldc) {
  Eigen::Map<RM, 0, Stride> c(C, M, N, Stride(ldc));
  if (beta == 0.0f) {
    if (alpha == 1.0f)
      c.noalias() = a * b;
    else
      c.noalias() = alpha * (a * b);
  } else {
    if (beta != 1.0f) c *= beta;
    if (alpha == 1.0f)
      c.noalias() += a * b;
    else
      c.noalias() += alpha * (a * b);
  }
}

}  // namespace

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc) {
  if (M == 0 || N == 0) return;
  if (K == 0) {
    Eigen::Map<RM, 0, Stride> c(C, M, N, Stride(ldc));
    if (beta == 0.0f) c.setZero(); else c *= beta;
    return;
  }
  // A row-major [K, M] matrix is a column-major [M, K] one: transposes are free.
  if (!trans_a && !trans_b)
    run(Eigen::Map<const RM, 0, Stride>(A, M, K, Stride(lda)),
        Eigen::Map<const RM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
  else if (!trans_a && trans_b)
    run(Eigen::Map<const RM, 0, Stride>(A, M, K, Stride(lda)),
        Eigen::Map<const CM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
  else if (trans_a && !trans_b)
    run(Eigen::Map<const CM, 0, Stride>(A, M, K, Stride(lda)),
        Eigen::Map<const RM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
  else
    run(Eigen::Map<const CM, 0, Stride>(A, M, K, Stride(lda)),
        Eigen::Map<const CM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
}

}  // namespace roctomap::nn
