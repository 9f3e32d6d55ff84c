#pragma once
// The row kernel of the softmax, shared by softmax, log_softmax and
// cross_entropy (one code path, so the three agree bit for bit).
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace roctomap::nn {

struct ExpRow {
  float max;  // of the row
  double z;   // sum of exp(x - max), accumulated in double
};

// e[c] = exp(x[c] - max) for one row of C > 0 values.
inline ExpRow exp_row(const float* x, float* e, int64_t C) {
  float mx = x[0];
  for (int64_t c = 1; c < C; ++c) mx = std::max(mx, x[c]);
  double z = 0;
  for (int64_t c = 0; c < C; ++c) z += (e[c] = std::exp(x[c] - mx));
  return {mx, z};
}

// p[c] = softmax(x)[c] for one row of C > 0 values.
inline ExpRow softmax_row(const float* x, float* p, int64_t C) {
  const ExpRow r = exp_row(x, p, C);
  const float inv = static_cast<float>(1.0 / r.z);
  for (int64_t c = 0; c < C; ++c) p[c] *= inv;
  return r;
}

}  // namespace roctomap::nn
