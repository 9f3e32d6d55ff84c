#include "nn/gemm.hpp"

#include <Eigen/Core>
#include <algorithm>

#include "nn/gemm_kernel.hpp"
#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {

using Stride = Eigen::OuterStride<>;
using RM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using CM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;

template <class AMap, class BMap>
void eigen_run(const AMap& a, const BMap& b, float alpha, float beta, float* C, int64_t M, int64_t N,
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

// Eigen's product is always run on the calling thread: its own OpenMP split
// puts a barrier into every small product (the LSTM's per-step recurrent
// product runs hundreds of times per segment, and each barrier waits for a
// descheduled thread on a loaded machine), and its blocking depends on the
// thread count (other bits for other thread counts). Eigen reads the thread
// count from OpenMP (omp_get_max_threads) on every product.
class EigenOnThisThread {
 public:
  EigenOnThisThread() : saved_(omp_get_max_threads()) {
    if (saved_ != 1) omp_set_num_threads(1);
  }
  ~EigenOnThisThread() {
    if (saved_ != 1) omp_set_num_threads(saved_);
  }
  EigenOnThisThread(const EigenOnThisThread&) = delete;
  EigenOnThisThread& operator=(const EigenOnThisThread&) = delete;

 private:
  int saved_;
};

// Eigen's product: used for small or thin problems, where packing whole
// panels does not pay, and where the kernel is not compiled in.
void eigen_gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha,
                const float* A, int64_t lda, const float* B, int64_t ldb, float beta, float* C,
                int64_t ldc) {
  const EigenOnThisThread serial;
  // A row-major [K, M] matrix is a column-major [M, K] one: transposes are free.
  if (!trans_a && !trans_b)
    eigen_run(Eigen::Map<const RM, 0, Stride>(A, M, K, Stride(lda)),
              Eigen::Map<const RM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
  else if (!trans_a && trans_b)
    eigen_run(Eigen::Map<const RM, 0, Stride>(A, M, K, Stride(lda)),
              Eigen::Map<const CM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
  else if (trans_a && !trans_b)
    eigen_run(Eigen::Map<const CM, 0, Stride>(A, M, K, Stride(lda)),
              Eigen::Map<const RM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
  else
    eigen_run(Eigen::Map<const CM, 0, Stride>(A, M, K, Stride(lda)),
              Eigen::Map<const CM, 0, Stride>(B, K, N, Stride(ldb)), alpha, beta, C, M, N, ldc);
}

void apply_bias_act(float* C, int64_t M, int64_t N, int64_t ldc, const float* bias, bool relu) {
  if (!bias && !relu) return;
  for (int64_t i = 0; i < M; ++i) {
    float* row = C + i * ldc;
    if (bias)
      for (int64_t j = 0; j < N; ++j) row[j] += bias[j];
    if (relu)
      for (int64_t j = 0; j < N; ++j) row[j] = row[j] > 0.0f ? row[j] : 0.0f;
  }
}

// Products below these sizes go to Eigen (the LSTM's per-step recurrent
// product, the 4-class decoders).
constexpr int64_t kKernelMinRows = 48;
constexpr int64_t kKernelMinCols = 16;
constexpr int64_t kKernelMinDepth = 8;
constexpr double kParallelFlops = 4e6;
// Large products on Eigen's (builds without the kernel) are split into blocks
// of this many rows of C, fixed by M alone (a multiple of Eigen's 24-row
// panel): every row's sum runs the same way for every thread count.
constexpr int64_t kEigenRowBlock = 96;

void run(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
         int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc,
         const float* bias, bool relu) {
  if (M == 0 || N == 0) return;
  if (K == 0) {
    for (int64_t i = 0; i < M; ++i)
      for (int64_t j = 0; j < N; ++j) C[i * ldc + j] = beta == 0.0f ? 0.0f : beta * C[i * ldc + j];
    apply_bias_act(C, M, N, ldc, bias, relu);
    return;
  }
  const bool kernel = gemm_kernel_available() && M >= kKernelMinRows && N >= kKernelMinCols &&
                      K >= kKernelMinDepth;
  if (!kernel) {
    if (2.0 * M * N * K < kParallelFlops || M < 2 * kEigenRowBlock) {
      eigen_gemm(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc);
      apply_bias_act(C, M, N, ldc, bias, relu);
      return;
    }
    // Threads take blocks as they finish (dynamic): a thread the system
    // deschedules delays the product by its one block in progress.
    const int64_t nblocks = (M + kEigenRowBlock - 1) / kEigenRowBlock;
#pragma omp parallel for schedule(dynamic, 1) if (num_threads() > 1)
    for (int64_t blk = 0; blk < nblocks; ++blk) {
      const int64_t lo = blk * kEigenRowBlock, hi = std::min(M, lo + kEigenRowBlock);
      const float* a = trans_a ? A + lo : A + lo * lda;
      eigen_gemm(trans_a, trans_b, hi - lo, N, K, alpha, a, lda, B, ldb, beta, C + lo * ldc, ldc);
      apply_bias_act(C + lo * ldc, hi - lo, N, ldc, bias, relu);
    }
    return;
  }
  const int threads = num_threads();
  const double flops = 2.0 * M * N * K;
  if (threads == 1 || flops < kParallelFlops) {
    gemm_kernel(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias, relu);
    return;
  }
  // Split C into one block of rows (or of columns, when C is wide) per thread.
  const bool by_rows = M >= N || M >= 48 * threads;
  const int64_t extent = by_rows ? M : N;
  const int64_t align = by_rows ? 12 : 32;  // the kernel's register tile
  const int64_t chunk = ((extent + threads - 1) / threads + align - 1) / align * align;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int t = 0; t < threads; ++t) {
    const int64_t lo = t * chunk, hi = std::min(extent, lo + chunk);
    if (lo >= hi) continue;
    if (by_rows) {
      const float* a = trans_a ? A + lo : A + lo * lda;
      gemm_kernel(trans_a, trans_b, hi - lo, N, K, alpha, a, lda, B, ldb, beta, C + lo * ldc, ldc,
                  bias, relu);
    } else {
      const float* b = trans_b ? B + lo * ldb : B + lo;
      gemm_kernel(trans_a, trans_b, M, hi - lo, K, alpha, A, lda, b, ldb, beta, C + lo, ldc,
                  bias ? bias + lo : nullptr, relu);
    }
  }
}

}  // namespace

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc) {
  run(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, nullptr, false);
}

void gemm_bias_act(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, const float* A,
                   int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc,
                   const float* bias, bool relu) {
  run(trans_a, trans_b, M, N, K, 1.0f, A, lda, B, ldb, beta, C, ldc, bias, relu);
}

}  // namespace roctomap::nn
