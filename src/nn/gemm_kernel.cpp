#include "nn/gemm_kernel.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include <cstdlib>
#include <new>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace roctomap::nn {

#if defined(__AVX512F__)
namespace {

constexpr int64_t MR = 12, NR = 32;                 // register tile
constexpr int64_t KC = 256, MC = 384, NC = 4096;    // cache blocks (L1 / L2 / L3)
// Row stride of a row-major A panel: KC plus one cache line, so the 12 rows of
// a panel fall into different L1 sets.
constexpr int64_t KCP = KC + 16;

// Per-thread packing buffers, kept for the life of the thread.
struct PackBuffers {
  float* a = nullptr;
  float* b = nullptr;
  PackBuffers()
      : a(static_cast<float*>(std::aligned_alloc(64, MC * KCP * sizeof(float)))),
        b(static_cast<float*>(std::aligned_alloc(64, KC * NC * sizeof(float)))) {
    if (a == nullptr || b == nullptr) throw std::bad_alloc();
  }
  ~PackBuffers() {
    std::free(a);
    std::free(b);
  }
  PackBuffers(const PackBuffers&) = delete;
  PackBuffers& operator=(const PackBuffers&) = delete;
};

// op(A)[i0 : i0+mc, p0 : p0+kc] as MR-row panels, zero padded. A stored
// row-major (not trans) is copied row by row into row-major panels
// (Ap[i * KCP + k]): plain memcpy, no transposition. A stored transposed is
// already k-major in memory and goes into k-major panels (Ap[k * MR + i]).
void pack_a(float* dst, const float* A, int64_t lda, bool trans, int64_t i0, int64_t mc, int64_t p0,
            int64_t kc) {
  for (int64_t ir = 0; ir < mc; ir += MR) {
    const int64_t m = std::min(MR, mc - ir);
    if (trans) {
      float* panel = dst + ir * kc;
      for (int64_t k = 0; k < kc; ++k) {
        const float* src = A + (p0 + k) * lda + i0 + ir;
        float* d = panel + k * MR;
        if (m == MR) {
          std::memcpy(d, src, MR * sizeof(float));
          continue;
        }
        for (int64_t i = 0; i < m; ++i) d[i] = src[i];
        for (int64_t i = m; i < MR; ++i) d[i] = 0.0f;
      }
    } else {
      float* panel = dst + ir * KCP;
      for (int64_t i = 0; i < MR; ++i) {
        if (i < m)
          std::memcpy(panel + i * KCP, A + (i0 + ir + i) * lda + p0, kc * sizeof(float));
        else
          std::memset(panel + i * KCP, 0, kc * sizeof(float));
      }
    }
  }
}

// op(B)[p0 : p0+kc, j0 : j0+nc] as NR-column panels, k-major, zero padded.
void pack_b(float* dst, const float* B, int64_t ldb, bool trans, int64_t p0, int64_t kc, int64_t j0,
            int64_t nc) {
  for (int64_t jr = 0; jr < nc; jr += NR) {
    const int64_t n = std::min(NR, nc - jr);
    float* panel = dst + jr * kc;
    if (!trans) {
      for (int64_t k = 0; k < kc; ++k) {
        const float* src = B + (p0 + k) * ldb + j0 + jr;
        float* d = panel + k * NR;
        if (n == NR) {
          std::memcpy(d, src, NR * sizeof(float));
        } else {
          for (int64_t j = 0; j < n; ++j) d[j] = src[j];
          for (int64_t j = n; j < NR; ++j) d[j] = 0.0f;
        }
      }
    } else {
      for (int64_t j = 0; j < NR; ++j) {
        if (j < n) {
          const float* src = B + (j0 + jr + j) * ldb + p0;
          for (int64_t k = 0; k < kc; ++k) panel[k * NR + j] = src[k];
        } else {
          for (int64_t k = 0; k < kc; ++k) panel[k * NR + j] = 0.0f;
        }
      }
    }
  }
}

// The epilogue of one finished tile row segment: x = act(x + bias).
inline __m512 epilogue(__m512 x, const float* bias, bool relu) {
  if (bias) x = _mm512_add_ps(x, _mm512_loadu_ps(bias));
  if (relu) x = _mm512_max_ps(x, _mm512_setzero_ps());
  return x;
}

// C tile (m x n valid of MR x NR) = alpha * Ap Bp (+ C when accumulate), then
// the epilogue when last (the final k block).
// kRowPanel: A panel element (i, k) at Ap[i * KCP + k], else at Ap[k * MR + i].
template <bool kRowPanel>
void micro_kernel(int64_t kc, const float* __restrict Ap, const float* __restrict Bp, float* C,
                  int64_t ldc, int64_t m, int64_t n, float alpha, bool accumulate, bool last,
                  const float* bias, bool relu) {
  __m512 c[MR][2];
  for (int i = 0; i < MR; ++i) c[i][0] = c[i][1] = _mm512_setzero_ps();
  for (int64_t k = 0; k < kc; ++k) {
    const __m512 b0 = _mm512_load_ps(Bp + k * NR), b1 = _mm512_load_ps(Bp + k * NR + 16);
    const float* a = kRowPanel ? Ap + k : Ap + k * MR;
#pragma GCC unroll 12
    for (int i = 0; i < MR; ++i) {
      const __m512 ai = _mm512_set1_ps(kRowPanel ? a[i * KCP] : a[i]);
      c[i][0] = _mm512_fmadd_ps(ai, b0, c[i][0]);
      c[i][1] = _mm512_fmadd_ps(ai, b1, c[i][1]);
    }
  }
  const __m512 va = _mm512_set1_ps(alpha);
  const bool do_epilogue = last && (bias || relu);
  if (m == MR && n == NR) {
    for (int i = 0; i < MR; ++i) {
      float* ci = C + i * ldc;
      __m512 r0 = _mm512_mul_ps(va, c[i][0]), r1 = _mm512_mul_ps(va, c[i][1]);
      if (accumulate) {
        r0 = _mm512_add_ps(r0, _mm512_loadu_ps(ci));
        r1 = _mm512_add_ps(r1, _mm512_loadu_ps(ci + 16));
      }
      if (do_epilogue) {
        r0 = epilogue(r0, bias, relu);
        r1 = epilogue(r1, bias ? bias + 16 : nullptr, relu);
      }
      _mm512_storeu_ps(ci, r0);
      _mm512_storeu_ps(ci + 16, r1);
    }
    return;
  }
  alignas(64) float tile[MR * NR];
  for (int i = 0; i < MR; ++i) {
    _mm512_store_ps(tile + i * NR, _mm512_mul_ps(va, c[i][0]));
    _mm512_store_ps(tile + i * NR + 16, _mm512_mul_ps(va, c[i][1]));
  }
  for (int64_t i = 0; i < m; ++i)
    for (int64_t j = 0; j < n; ++j) {
      float v = tile[i * NR + j] + (accumulate ? C[i * ldc + j] : 0.0f);
      if (do_epilogue) {
        if (bias) v += bias[j];
        if (relu) v = std::max(v, 0.0f);
      }
      C[i * ldc + j] = v;
    }
}

}  // namespace

bool gemm_kernel_available() { return true; }

void gemm_kernel(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha,
                 const float* A, int64_t lda, const float* B, int64_t ldb, float beta, float* C,
                 int64_t ldc, const float* bias, bool relu) {
  static thread_local PackBuffers buf;
  if (beta != 0.0f && beta != 1.0f)
    for (int64_t i = 0; i < M; ++i)
      for (int64_t j = 0; j < N; ++j) C[i * ldc + j] *= beta;
  for (int64_t jc = 0; jc < N; jc += NC) {
    const int64_t nc = std::min(NC, N - jc);
    for (int64_t pc = 0; pc < K; pc += KC) {
      const int64_t kc = std::min(KC, K - pc);
      const bool accumulate = pc > 0 || beta != 0.0f;
      const bool last = pc + kc >= K;
      pack_b(buf.b, B, ldb, trans_b, pc, kc, jc, nc);
      for (int64_t ic = 0; ic < M; ic += MC) {
        const int64_t mc = std::min(MC, M - ic);
        pack_a(buf.a, A, lda, trans_a, ic, mc, pc, kc);
        for (int64_t jr = 0; jr < nc; jr += NR)
          for (int64_t ir = 0; ir < mc; ir += MR) {
            float* c = C + (ic + ir) * ldc + jc + jr;
            const int64_t m = std::min(MR, mc - ir), n = std::min(NR, nc - jr);
            const float* bj = bias ? bias + jc + jr : nullptr;
            if (trans_a)
              micro_kernel<false>(kc, buf.a + ir * kc, buf.b + jr * kc, c, ldc, m, n, alpha,
                                  accumulate, last, bj, relu);
            else
              micro_kernel<true>(kc, buf.a + ir * KCP, buf.b + jr * kc, c, ldc, m, n, alpha,
                                 accumulate, last, bj, relu);
          }
      }
    }
  }
}

#else

bool gemm_kernel_available() { return false; }
void gemm_kernel(bool, bool, int64_t, int64_t, int64_t, float, const float*, int64_t, const float*,
                 int64_t, float, float*, int64_t, const float*, bool) {}

#endif

}  // namespace roctomap::nn
