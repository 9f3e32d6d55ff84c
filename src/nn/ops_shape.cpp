// Shape ops: reshape, concat, slice, split.
#include <algorithm>
#include <cstring>

#include "nn/ops.hpp"

namespace roctomap::nn {
namespace {

// A tensor seen as [outer, mid, inner] around `axis`.
struct AxisView {
  int64_t outer = 1, mid = 1, inner = 1;
};

int normalise_axis(const char* op, int axis, int ndim) {
  if (axis < 0) axis += ndim;
  if (axis < 0 || axis >= ndim) shape_error(op, "axis " + std::to_string(axis) + " out of range");
  return axis;
}

AxisView around(const Shape& s, int axis) {
  AxisView v;
  for (int i = 0; i < axis; ++i) v.outer *= s[i];
  v.mid = s[axis];
  for (int i = axis + 1; i < s.ndim(); ++i) v.inner *= s[i];
  return v;
}

// Copies the [outer, len, inner] block starting at `src_off` along the axis of
// src (mid = src_mid) into dst at `dst_off` (mid = dst_mid); add instead of copy
// when accumulate.
void copy_axis_block(float* dst, int64_t dst_mid, int64_t dst_off, const float* src,
                     int64_t src_mid, int64_t src_off, int64_t len, const AxisView& v,
                     bool accumulate) {
  const int64_t run = len * v.inner;
  for (int64_t o = 0; o < v.outer; ++o) {
    float* d = dst + (o * dst_mid + dst_off) * v.inner;
    const float* s = src + (o * src_mid + src_off) * v.inner;
    if (accumulate)
      for (int64_t i = 0; i < run; ++i) d[i] += s[i];
    else
      std::memcpy(d, s, run * sizeof(float));
  }
}

}  // namespace

Var reshape(const Var& x, const Shape& shape) {
  Tensor y = x.value.reshape(shape);
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) { t.accumulate(xid, g); });
}

Var concat(const std::vector<Var>& xs, int axis) {
  if (xs.empty()) shape_error("concat", "no inputs");
  const Shape& s0 = xs[0].shape();
  axis = normalise_axis("concat", axis, s0.ndim());
  std::vector<int64_t> dims = s0.vec();
  int64_t total = 0;
  for (const Var& x : xs) {
    const Shape& s = x.shape();
    bool ok = s.ndim() == s0.ndim();
    for (int i = 0; ok && i < s.ndim(); ++i) ok = i == axis || s[i] == s0[i];
    if (!ok) shape_error("concat", "cannot join " + s0.str() + " and " + s.str() + " on axis " +
                                       std::to_string(axis));
    total += s[axis];
  }
  dims[axis] = total;
  Tensor y = Tensor::empty(Shape(dims));
  const AxisView vy = around(y.shape(), axis);
  std::vector<int64_t> offsets;
  int64_t off = 0;
  for (const Var& x : xs) {
    offsets.push_back(off);
    const int64_t len = x.shape()[axis];
    copy_axis_block(y.data(), vy.mid, off, x.value.data(), len, 0, len, vy, false);
    off += len;
  }
  bool rec = false;
  for (const Var& x : xs) rec = rec || any_recorded({&x});
  if (!rec) return Var(y);
  Tape* tape = nullptr;
  std::vector<int> ids;
  std::vector<int64_t> lens;
  for (const Var& x : xs) {
    if (x.recorded()) tape = x.tape;
    ids.push_back(x.id);
    lens.push_back(x.shape()[axis]);
  }
  return tape->record(y, [=](Tape& t, const Tensor& g) {
    for (size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] < 0) continue;
      copy_axis_block(t.grad(ids[k]).data(), lens[k], 0, g.data(), vy.mid, offsets[k], lens[k], vy,
                      true);
    }
  });
}

Var slice(const Var& x, int axis, int64_t begin, int64_t end) {
  const Shape& s = x.shape();
  axis = normalise_axis("slice", axis, s.ndim());
  if (begin < 0 || end < begin || end > s[axis])
    shape_error("slice", "range [" + std::to_string(begin) + ", " + std::to_string(end) + ") of axis " +
                             std::to_string(axis) + " of " + s.str());
  std::vector<int64_t> dims = s.vec();
  dims[axis] = end - begin;
  Tensor y = Tensor::empty(Shape(dims));
  const AxisView vx = around(s, axis);
  copy_axis_block(y.data(), end - begin, 0, x.value.data(), vx.mid, begin, end - begin, vx, false);
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    copy_axis_block(t.grad(xid).data(), vx.mid, begin, g.data(), end - begin, 0, end - begin, vx, true);
  });
}

std::vector<Var> split(const Var& x, int axis, const std::vector<int64_t>& sizes) {
  axis = normalise_axis("split", axis, x.shape().ndim());
  int64_t total = 0;
  for (int64_t s : sizes) total += s;
  if (total != x.shape()[axis])
    shape_error("split", "sizes add to " + std::to_string(total) + ", axis has " +
                             std::to_string(x.shape()[axis]));
  std::vector<Var> out;
  int64_t off = 0;
  for (int64_t s : sizes) {
    out.push_back(slice(x, axis, off, off + s));
    off += s;
  }
  return out;
}

}  // namespace roctomap::nn
