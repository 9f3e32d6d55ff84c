#include "nn/lstm_kernels.hpp"

#include <Eigen/Core>
#include <cmath>

#include "nn/parallel.hpp"

namespace roctomap::nn {
void lstm_cell_forward(float* h, float* c, float* tanh_c, float* gates, const float* c_prev,
                       int64_t B, int64_t H) {
#pragma omp parallel for schedule(static) if (B * H > kParallelElems && !omp_in_parallel())
  for (int64_t b = 0; b < B; ++b) {
    using A = Eigen::Map<Eigen::ArrayXf>;
    A i(gates + b * 4 * H, H), f(i.data() + H, H), g(i.data() + 2 * H, H), o(i.data() + 3 * H, H);
    A cb(c + b * H, H), hb(h + b * H, H);
    const Eigen::Map<const Eigen::ArrayXf> cp(c_prev + b * H, H);
    // Eigen's vectorised logistic and tanh (libm's are scalar).
    i = i.logistic();
    f = f.logistic();
    g = g.tanh();
    o = o.logistic();
    cb = f * cp + i * g;  // c_prev may alias c: elementwise, read before written
    if (tanh_c) {
      A tc(tanh_c + b * H, H);
      tc = cb.tanh();
      hb = o * tc;
    } else {
      hb = o * cb.tanh();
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
