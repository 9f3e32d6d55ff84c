// nn::gemm against a plain double-precision triple loop, over every
// transpose combination, edge sizes of the kernel's tiles and cache blocks,
// alpha/beta, the bias + ReLU epilogue and thread counts.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <vector>

#include "nn/gemm.hpp"
#include "nn/gemm_kernel.hpp"
#include "nn/gemm_packed_rhs.hpp"
#include "nn/rng.hpp"

using namespace roctomap::nn;

namespace {

// Reference: C = act(alpha op(A) op(B) + beta C + bias).
std::vector<float> reference(bool ta, bool tb, int64_t M, int64_t N, int64_t K, float alpha,
                             const std::vector<float>& A, int64_t lda, const std::vector<float>& B,
                             int64_t ldb, float beta, std::vector<float> C, int64_t ldc,
                             const float* bias, bool relu) {
  for (int64_t i = 0; i < M; ++i)
    for (int64_t j = 0; j < N; ++j) {
      double s = 0;
      for (int64_t k = 0; k < K; ++k) {
        const double a = ta ? A[k * lda + i] : A[i * lda + k];
        const double b = tb ? B[j * ldb + k] : B[k * ldb + j];
        s += a * b;
      }
      double v = alpha * s + (beta == 0.0f ? 0.0 : beta * C[i * ldc + j]);
      if (bias) v += bias[j];
      if (relu) v = std::max(v, 0.0);
      C[i * ldc + j] = static_cast<float>(v);
    }
  return C;
}

std::vector<float> random_vec(size_t n, Rng& rng) {
  std::vector<float> v(n);
  for (float& x : v) x = rng.uniform(-1, 1);
  return v;
}

struct Case {
  int64_t M, N, K;
};

}  // namespace

TEST(Gemm, MatchesReferenceOnEdgeShapes) {
  // Sizes around the kernel's 12 x 32 tile, its 256-deep k blocks, the
  // Eigen fallback thresholds, and the empty product.
  const std::vector<Case> cases = {{1, 1, 1},     {5, 7, 3},     {47, 15, 7},   {48, 16, 8},
                                   {13, 33, 257}, {60, 70, 300}, {97, 65, 513}, {130, 40, 20},
                                   {24, 1000, 9}, {50, 50, 0}};
  Rng rng(11);
  int checked = 0;
  for (const Case& c : cases)
    for (int t = 0; t < 4; ++t) {
      const bool ta = t & 1, tb = t & 2;
      // Padded strides catch any use of the wrong leading dimension.
      const int64_t lda = (ta ? c.M : c.K) + 3, ldb = (tb ? c.K : c.N) + 5, ldc = c.N + 2;
      const auto A = random_vec((ta ? c.K : c.M) * lda, rng);
      const auto B = random_vec((tb ? c.N : c.K) * ldb, rng);
      const auto C0 = random_vec(c.M * ldc, rng);
      const auto bias = random_vec(c.N, rng);
      for (float beta : {0.0f, 1.0f, 0.5f})
        for (int epi = 0; epi < 2; ++epi) {
          std::vector<float> C = C0;
          const float alpha = epi ? 1.0f : 0.75f;
          if (epi)
            gemm_bias_act(ta, tb, c.M, c.N, c.K, A.data(), lda, B.data(), ldb, beta, C.data(), ldc,
                          bias.data(), true);
          else
            gemm(ta, tb, c.M, c.N, c.K, alpha, A.data(), lda, B.data(), ldb, beta, C.data(), ldc);
          const auto R = reference(ta, tb, c.M, c.N, c.K, alpha, A, lda, B, ldb, beta, C0, ldc,
                                   epi ? bias.data() : nullptr, epi != 0);
          double worst = 0;
          for (int64_t i = 0; i < c.M; ++i)
            for (int64_t j = 0; j < ldc; ++j) {
              const double d = std::abs(C[i * ldc + j] - R[i * ldc + j]);
              if (j >= c.N) {
                ASSERT_EQ(C[i * ldc + j], C0[i * ldc + j]) << "padding column written";
              } else {
                worst = std::max(worst, d);
              }
            }
          // float32 sums of K products of magnitude <= 1: error ~ K * 6e-8.
          EXPECT_LE(worst, 1e-5 * (c.K + 1)) << "M=" << c.M << " N=" << c.N << " K=" << c.K
                                             << " ta=" << ta << " tb=" << tb << " beta=" << beta
                                             << " epilogue=" << epi;
          ++checked;
        }
    }
  EXPECT_EQ(checked, 10 * 4 * 3 * 2);
}

TEST(Gemm, SameResultForEveryThreadCount) {
  Rng rng(5);
  const int64_t M = 300, N = 200, K = 700;
  const auto A = random_vec(M * K, rng), B = random_vec(K * N, rng);
  std::vector<std::vector<float>> results;
  const int saved = omp_get_max_threads();
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    std::vector<float> C(M * N);
    gemm(false, false, M, N, K, 1.0f, A.data(), K, B.data(), N, 0.0f, C.data(), N);
    results.push_back(C);
  }
  omp_set_num_threads(saved);
  if (gemm_kernel_available()) {
    // Our kernel's sum over k runs in the same order for every split of C.
    for (size_t r = 1; r < results.size(); ++r) EXPECT_EQ(results[r], results[0]) << "threads " << r + 1;
  } else {
    // Builds without AVX-512 use Eigen's product, whose blocking depends on
    // the thread count: deterministic per thread count, close across them.
    for (size_t r = 1; r < results.size(); ++r)
      for (size_t i = 0; i < results[0].size(); ++i)
        ASSERT_NEAR(results[r][i], results[0][i], 1e-4f * (1.0f + std::abs(results[0][i])))
            << "threads " << r + 1 << " element " << i;
  }
}

TEST(GemmPackedRhs, MatchesReferenceAndDoesNotDependOnTheOtherRows) {
  // Row counts around the 12-row tile, columns around the 32-column panels,
  // both storages of B, beta 0 and 1, row strides wider than the rows.
  const std::vector<Case> cases = {{1, 1, 1}, {5, 7, 3}, {12, 32, 128}, {13, 33, 17}, {30, 512, 128}, {3, 128, 512},
                                   {4, 40, 0}};
  Rng rng(12);
  for (const Case& c : cases)
    for (bool tb : {false, true})
      for (float beta : {0.0f, 1.0f}) {
        const int64_t lda = c.K + 3, ldb = (tb ? c.K : c.N) + 2, ldc = c.N + 5;
        const std::vector<float> A = random_vec(c.M * lda, rng), B = random_vec((tb ? c.N : c.K) * ldb, rng);
        std::vector<float> C = random_vec(c.M * ldc, rng);
        if (beta == 0.0f)
          for (int64_t i = 0; i < c.M; ++i)
            for (int64_t j = 0; j < c.N; ++j) C[i * ldc + j] = NAN;  // never read
        const std::vector<float> want = reference(false, tb, c.M, c.N, c.K, 1.0f, A, lda, B, ldb, beta, C, ldc,
                                                  nullptr, false);
        PackedRhs P;
        pack_rhs(P, tb, c.K, c.N, B.data(), ldb);
        std::vector<float> got = C;
        gemm_packed_rhs(c.M, A.data(), lda, P, beta, got.data(), ldc);
        for (int64_t i = 0; i < c.M; ++i) {
          for (int64_t j = 0; j < c.N; ++j)
            ASSERT_NEAR(got[i * ldc + j], want[i * ldc + j], 1e-4 * (1 + std::sqrt(static_cast<double>(c.K))))
                << "M " << c.M << " N " << c.N << " K " << c.K << " trans_b " << tb << " beta " << beta << " at " << i
                << ", " << j;
          for (int64_t j = c.N; j < ldc; ++j) ASSERT_EQ(got[i * ldc + j], C[i * ldc + j]) << "wrote past N";
        }
        // The last row alone gives the same bits as within the whole call.
        if (c.M > 1) {
          std::vector<float> one(C.begin() + (c.M - 1) * ldc, C.begin() + c.M * ldc);
          gemm_packed_rhs(1, A.data() + (c.M - 1) * lda, lda, P, beta, one.data(), ldc);
          for (int64_t j = 0; j < c.N; ++j) ASSERT_EQ(one[j], got[(c.M - 1) * ldc + j]) << "row alone, column " << j;
        }
      }
}
