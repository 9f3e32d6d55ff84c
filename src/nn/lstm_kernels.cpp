#include "nn/lstm_kernels.hpp"

#include <cmath>

#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {
inline float sigm(float x) { return 1.0f / (1.0f + std::exp(-x)); }
}  // namespace

void lstm_cell_forward(float* h, float* c, float* tanh_c, float* gates, const float* c_prev,
                       int64_t B, int64_t H) {
#pragma omp parallel for schedule(static) if (B * H > kParallelElems && !omp_in_parallel())
  for (int64_t b = 0; b < B; ++b) {
    float* gi = gates + b * 4 * H;
    float* gf = gi + H;
    float* gg = gf + H;
    float* go = gg + H;
    const float* cp = c_prev + b * H;
    float* cb = c + b * H;
    float* hb = h + b * H;
#pragma omp simd
    for (int64_t k = 0; k < H; ++k) {
      const float i = sigm(gi[k]), f = sigm(gf[k]), g = std::tanh(gg[k]), o = sigm(go[k]);
      gi[k] = i;
      gf[k] = f;
      gg[k] = g;
      go[k] = o;
      const float cn = f * cp[k] + i * g;
      const float tc = std::tanh(cn);
      cb[k] = cn;
      hb[k] = o * tc;
      if (tanh_c) tanh_c[b * H + k] = tc;
    }
  }
}

void lstm_cell_backward(float* dgates, float* dc_prev, const float* dh, const float* dc,
                        const float* act, const float* c_prev, const float* tanh_c, int64_t B,
                        int64_t H) {
#pragma omp parallel for schedule(static) if (B * H > kParallelElems && !omp_in_parallel())
  for (int64_t b = 0; b < B; ++b) {
    const float* a = act + b * 4 * H;
    float* d = dgates + b * 4 * H;
    for (int64_t k = 0; k < H; ++k) {
      const float i = a[k], f = a[H + k], g = a[2 * H + k], o = a[3 * H + k];
      const float tc = tanh_c[b * H + k];
      const float dhk = dh[b * H + k];
      // dL/dc through h = o tanh(c), plus the gradient from later steps.
      const float dct = dhk * o * (1.0f - tc * tc) + (dc ? dc[b * H + k] : 0.0f);
      d[k] = dct * g * i * (1.0f - i);
      d[H + k] = dct * c_prev[b * H + k] * f * (1.0f - f);
      d[2 * H + k] = dct * i * (1.0f - g * g);
      d[3 * H + k] = dhk * tc * o * (1.0f - o);
      if (dc_prev) dc_prev[b * H + k] = dct * f;
    }
  }
}

}  // namespace roctomap::nn
