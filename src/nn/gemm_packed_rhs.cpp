#include "nn/gemm_packed_rhs.hpp"

#include <algorithm>

#include "nn/gemm.hpp"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace roctomap::nn {

#if defined(__AVX512F__)
namespace {

constexpr int64_t NR = 32, MR = 12;

// R rows of C (R <= 12) times one packed column panel [K][32]; n valid columns.
// Panel row k at panel + k * stride (32 floats; the columns past n are not read).
template <int R>
void tile(int64_t K, const float* __restrict A, int64_t lda, const float* __restrict panel, int64_t stride,
          float beta, float* C, int64_t ldc, int64_t n) {
  // Columns [0, n) of the tile: a mask per half.
  const __mmask16 m0 = n >= 16 ? 0xffff : static_cast<__mmask16>((1u << n) - 1);
  const __mmask16 m1 = n >= 32 ? 0xffff : n <= 16 ? 0 : static_cast<__mmask16>((1u << (n - 16)) - 1);
  __m512 c[R][2];
  for (int i = 0; i < R; ++i) c[i][0] = c[i][1] = _mm512_setzero_ps();
  for (int64_t k = 0; k < K; ++k) {
    const __m512 b0 = _mm512_maskz_loadu_ps(m0, panel + k * stride);
    const __m512 b1 = _mm512_maskz_loadu_ps(m1, panel + k * stride + 16);
#pragma GCC unroll 12
    for (int i = 0; i < R; ++i) {
      const __m512 a = _mm512_set1_ps(A[i * lda + k]);
      c[i][0] = _mm512_fmadd_ps(a, b0, c[i][0]);
      c[i][1] = _mm512_fmadd_ps(a, b1, c[i][1]);
    }
  }
  for (int i = 0; i < R; ++i) {
    float* ci = C + i * ldc;
    __m512 r0 = c[i][0], r1 = c[i][1];
    if (beta != 0.0f) {
      r0 = _mm512_add_ps(r0, _mm512_maskz_loadu_ps(m0, ci));
      r1 = _mm512_add_ps(r1, _mm512_maskz_loadu_ps(m1, ci + 16));
    }
    _mm512_mask_storeu_ps(ci, m0, r0);
    _mm512_mask_storeu_ps(ci + 16, m1, r1);
  }
}

using TileFn = void (*)(int64_t, const float*, int64_t, const float*, int64_t, float, float*, int64_t, int64_t);
constexpr TileFn kTiles[MR + 1] = {nullptr,  tile<1>, tile<2>, tile<3>,  tile<4>,  tile<5>, tile<6>,
                                   tile<7>,  tile<8>, tile<9>, tile<10>, tile<11>, tile<12>};

}  // namespace

void gemm_packed_rhs(int64_t M, const float* A, int64_t lda, const PackedRhs& B, float beta, float* C, int64_t ldc) {
  const int64_t K = B.K, N = B.N, panels = (N + NR - 1) / NR;
  if (K == 0) {
    for (int64_t i = 0; i < M; ++i)
      for (int64_t j = 0; j < N; ++j) C[i * ldc + j] = beta == 0.0f ? 0.0f : C[i * ldc + j];
    return;
  }
  // Panel p: packed [K][32] (trans), or columns [32 p, 32 p + 32) of B's rows.
  const float* base = B.trans ? B.panels.data() : B.B;
  const int64_t stride = B.trans ? NR : B.ldb, panel_step = B.trans ? K * NR : NR;
  for (int64_t i0 = 0; i0 < M; i0 += MR) {
    const int64_t r = std::min(MR, M - i0);
    for (int64_t p = 0; p < panels; ++p)
      kTiles[r](K, A + i0 * lda, lda, base + p * panel_step, stride, beta, C + i0 * ldc + p * NR, ldc,
                std::min(NR, N - p * NR));
  }
}

#else

void gemm_packed_rhs(int64_t M, const float* A, int64_t lda, const PackedRhs& B, float beta, float* C, int64_t ldc) {
  gemm(false, B.trans, M, B.N, B.K, 1.0f, A, lda, B.B, B.ldb, beta, C, ldc);
}

#endif

void pack_rhs(PackedRhs& out, bool trans_b, int64_t K, int64_t N, const float* B, int64_t ldb) {
  out.K = K;
  out.N = N;
  out.B = B;
  out.ldb = ldb;
  out.trans = trans_b;
#if defined(__AVX512F__)
  if (!trans_b) return;  // op(B) = B row-major: its rows are the panels' rows already
  // B stored [N, K]: transposed into panels [K][32], 32 rows of B at a time.
  const int64_t panels = (N + NR - 1) / NR;
  out.panels.resize(panels * K * NR);
  for (int64_t p = 0; p < panels; ++p) {
    float* panel = out.panels.data() + p * K * NR;
    const int64_t j0 = p * NR, n = std::min(NR, N - j0);
    for (int64_t k = 0; k < K; ++k)
      for (int64_t j = 0; j < n; ++j) panel[k * NR + j] = B[(j0 + j) * ldb + k];
  }
#endif
}

}  // namespace roctomap::nn
