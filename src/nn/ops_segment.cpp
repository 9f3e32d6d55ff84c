// The segment pool of the detector: objectness max-pooling (Sec. III-B).
// Forward and backward side by side.
#include <limits>

#include "nn/ops.hpp"
#include "nn/parallel.hpp"
#include "nn/segment.hpp"

namespace roctomap::nn {
namespace {

constexpr int64_t kColBlock = 64;

void check_segments(const char* op, std::span<const int32_t> seg, int64_t rows, int64_t S) {
  if (static_cast<int64_t>(seg.size()) != rows)
    shape_error(op, std::to_string(seg.size()) + " segment ids for " + std::to_string(rows) + " rows");
  for (size_t r = 0; r < seg.size(); ++r)
    if (seg[r] >= S)
      shape_error(op, "segment id " + std::to_string(seg[r]) + " at row " + std::to_string(r) +
                          " with " + std::to_string(S) + " segments");
}

}  // namespace

void segment_max_update(float* y, int32_t* argmax, const float* x, const int32_t* seg, int64_t N,
                        int64_t C, int64_t S, int64_t row_offset) {
  for (int64_t r = 0; r < N; ++r)
    if (seg[r] >= S) shape_error("segment_max", "segment id " + std::to_string(seg[r]) + " >= " + std::to_string(S));
  // Parallel over column blocks: each output element has one writer, and the
  // row order (hence tie-breaking) is the same for any thread count.
  const int64_t nblocks = (C + kColBlock - 1) / kColBlock;
#pragma omp parallel for schedule(static) if (N * C > kParallelElems && nblocks > 1)
  for (int64_t b = 0; b < nblocks; ++b) {
    const int64_t c0 = b * kColBlock, c1 = std::min(C, c0 + kColBlock);
    for (int64_t r = 0; r < N; ++r) {
      const int32_t s = seg[r];
      if (s < 0) continue;
      const float* xr = x + r * C;
      float* ys = y + s * C;
      if (argmax) {
        int32_t* as = argmax + s * C;
        for (int64_t c = c0; c < c1; ++c)
          if (xr[c] > ys[c]) {
            ys[c] = xr[c];
            as[c] = static_cast<int32_t>(row_offset + r);
          }
      } else {
#pragma omp simd
        for (int64_t c = c0; c < c1; ++c) ys[c] = std::max(ys[c], xr[c]);
      }
    }
  }
}

Var segment_max(const Var& x, std::span<const int32_t> segment, int64_t num_segments) {
  const int64_t N = x.value.rows(), C = x.value.cols(), S = num_segments;
  check_segments("segment_max", segment, N, S);
  Tensor y = Tensor::full(Shape{S, C}, -std::numeric_limits<float>::infinity());
  const bool rec = any_recorded({&x});
  std::vector<int32_t> argmax(rec ? S * C : 0, -1);
  if (rec) {
    segment_max_update(y.data(), argmax.data(), x.value.data(), segment.data(), N, C, S, 0);
  } else {
    segment_max_update(y.data(), nullptr, x.value.data(), segment.data(), N, C, S, 0);
  }
  // Empty segments pool to 0. (A present NaN never compares greater and would
  // also leave -inf; the NaN-free input is the caller's contract.)
  float* yp = y.data();
  for (int64_t i = 0; i < S * C; ++i)
    if (yp[i] == -std::numeric_limits<float>::infinity()) {
      yp[i] = 0.0f;
      if (rec) argmax[i] = -1;
    }
  if (!rec) return Var(y);
  const int xid = x.id;
  const Shape x_shape = x.shape();
  std::vector<int32_t> seg(segment.begin(), segment.end());
  return x.tape->record(y, [=, argmax = std::move(argmax)](Tape& t, const Tensor& g) {
    // The gradient goes to the arg-max row of each (segment, column): one
    // dense pass writes every row (no zero-fill and scatter).
    Tensor dx = Tensor::empty(x_shape);
    const float* gp = g.data();
    float* d = dx.data();
#pragma omp parallel for schedule(static) if (N * C > kParallelElems)
    for (int64_t r = 0; r < N; ++r) {
      float* dr = d + r * C;
      const int32_t s = seg[r];
      if (s < 0) {
        std::fill(dr, dr + C, 0.0f);
        continue;
      }
      const int32_t* as = argmax.data() + s * C;
      const float* gs = gp + s * C;
      const int32_t row = static_cast<int32_t>(r);
#pragma omp simd
      for (int64_t c = 0; c < C; ++c) dr[c] = as[c] == row ? gs[c] : 0.0f;
    }
    t.accumulate(xid, std::move(dx));
  });
}

}  // namespace roctomap::nn
