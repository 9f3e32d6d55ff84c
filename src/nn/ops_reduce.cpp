// Reductions and softmax: forward and backward side by side.
#include <cmath>

#include "nn/ops.hpp"
#include "nn/ops_softmax_row.hpp"
#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {

int normalise_axis(int axis, int ndim) {
  if (axis < 0) axis += ndim;
  if (axis < 0 || axis >= ndim) shape_error("sum/mean", "axis " + std::to_string(axis) + " out of range");
  return axis;
}

Var sum_scaled(const Var& x, float s) {
  Tensor y = Tensor::empty(Shape{1});
  y.at(0) = static_cast<float>(x.value.vec().cast<double>().sum() * s);
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    t.grad(xid).vec().array() += g.at(0) * s;
  });
}

Var axis_sum_scaled(const Var& x, int axis, bool average) {
  const Shape& s = x.shape();
  axis = normalise_axis(axis, s.ndim());
  int64_t outer = 1, mid = s[axis], inner = 1;
  for (int i = 0; i < axis; ++i) outer *= s[i];
  for (int i = axis + 1; i < s.ndim(); ++i) inner *= s[i];
  std::vector<int64_t> dims = s.vec();
  dims.erase(dims.begin() + axis);
  if (dims.empty()) dims.push_back(1);
  const float k = average ? (mid > 0 ? 1.0f / static_cast<float>(mid) : 0.0f) : 1.0f;
  Tensor y = Tensor::zeros(Shape(dims));
  const float* xp = x.value.data();
  for (int64_t o = 0; o < outer; ++o)
    for (int64_t m = 0; m < mid; ++m)
      for (int64_t i = 0; i < inner; ++i) y.at(o * inner + i) += xp[(o * mid + m) * inner + i];
  y.vec() *= k;
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    float* d = t.grad(xid).data();
    for (int64_t o = 0; o < outer; ++o)
      for (int64_t m = 0; m < mid; ++m)
        for (int64_t i = 0; i < inner; ++i) d[(o * mid + m) * inner + i] += k * g.at(o * inner + i);
  });
}

}  // namespace

Var sum(const Var& x) { return sum_scaled(x, 1.0f); }
Var mean(const Var& x) {
  return sum_scaled(x, x.value.numel() > 0 ? 1.0f / static_cast<float>(x.value.numel()) : 0.0f);
}
Var sum(const Var& x, int axis) { return axis_sum_scaled(x, axis, false); }
Var mean(const Var& x, int axis) { return axis_sum_scaled(x, axis, true); }

Var softmax(const Var& x) {
  const int64_t R = x.value.rows(), C = x.value.cols();
  if (C == 0) shape_error("softmax", "empty last dimension");
  Tensor y = Tensor::empty(x.shape());
  const float* xp = x.value.data();
  float* yp = y.data();
#pragma omp parallel for if (R * C > kParallelElems) schedule(static)
  for (int64_t r = 0; r < R; ++r) softmax_row(xp + r * C, yp + r * C, C);
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  const Tensor yv = y;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    // dx = y * (g - sum(g * y))
    Tensor dx = Tensor::empty(g.shape());
    for (int64_t r = 0; r < R; ++r) {
      const float* gr = g.data() + r * C;
      const float* yr = yv.data() + r * C;
      double dot = 0;
      for (int64_t c = 0; c < C; ++c) dot += gr[c] * yr[c];
      for (int64_t c = 0; c < C; ++c) dx.data()[r * C + c] = yr[c] * (gr[c] - static_cast<float>(dot));
    }
    t.accumulate(xid, std::move(dx));
  });
}

Var log_softmax(const Var& x) {
  const int64_t R = x.value.rows(), C = x.value.cols();
  if (C == 0) shape_error("log_softmax", "empty last dimension");
  Tensor y = Tensor::empty(x.shape());
  const float* xp = x.value.data();
  float* yp = y.data();
#pragma omp parallel for if (R * C > kParallelElems) schedule(static)
  for (int64_t r = 0; r < R; ++r) {
    const float* xr = xp + r * C;
    const auto [mx, z] = exp_row(xr, yp + r * C, C);  // the exps are overwritten below
    // (x - max) - log(z): x - max is exact, while rounding max + log(z) to a
    // float would cost up to half an ulp of |max| in every output.
    const float log_z = static_cast<float>(std::log(z));
    for (int64_t c = 0; c < C; ++c) yp[r * C + c] = (xr[c] - mx) - log_z;
  }
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  const Tensor yv = y;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    // dx = g - softmax(x) * sum(g)
    Tensor dx = Tensor::empty(g.shape());
    for (int64_t r = 0; r < R; ++r) {
      const float* gr = g.data() + r * C;
      const float* yr = yv.data() + r * C;
      double gs = 0;
      for (int64_t c = 0; c < C; ++c) gs += gr[c];
      for (int64_t c = 0; c < C; ++c)
        dx.data()[r * C + c] = gr[c] - std::exp(yr[c]) * static_cast<float>(gs);
    }
    t.accumulate(xid, std::move(dx));
  });
}

}  // namespace roctomap::nn
