// Elementwise ops: forward and backward side by side.
#include <cmath>

#include "nn/ops.hpp"
#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {

// out[i] = f(in[i]) over n floats.
template <class F>
void map1(float* out, const float* in, int64_t n, F f) {
#pragma omp parallel for simd if (n > kParallelElems) schedule(static)
  for (int64_t i = 0; i < n; ++i) out[i] = f(in[i]);
}

// out[i] = f(a[i], b[i]) over n floats.
template <class F>
void map2(float* out, const float* a, const float* b, int64_t n, F f) {
#pragma omp parallel for simd if (n > kParallelElems) schedule(static)
  for (int64_t i = 0; i < n; ++i) out[i] = f(a[i], b[i]);
}

// Whether b is a row vector broadcast over a's rows ([C] against [N, C]).
bool row_broadcast(const char* op, const Tensor& a, const Tensor& b) {
  if (a.shape() == b.shape()) return false;
  if (b.ndim() == 1 && b.dim(0) == a.cols()) return true;
  shape_error(op, "shapes " + a.shape().str() + " and " + b.shape().str() + " do not match");
}

// Sum of g's rows into a row vector [C] (the gradient of a broadcast row).
Tensor sum_rows(const Tensor& g, const Shape& row_shape) {
  Tensor r = Tensor::empty(row_shape);
  r.vec() = g.mat().colwise().sum().transpose();
  return r;
}

// Shared body of add and sub (sign = +1 / -1 for b).
Var add_signed(const char* op, const Var& a, const Var& b, float sign) {
  const bool bcast = row_broadcast(op, a.value, b.value);
  Tensor y = Tensor::empty(a.shape());
  if (bcast) {
    y.mat() = a.value.mat();
    y.mat().rowwise() += sign * b.value.vec().transpose();
  } else {
    map2(y.data(), a.value.data(), b.value.data(), y.numel(),
         [sign](float u, float v) { return u + sign * v; });
  }
  if (!any_recorded({&a, &b})) return Var(y);
  const int aid = a.id, bid = b.id;
  const Shape bshape = b.shape();
  return tape_of({&a, &b})->record(y, [=](Tape& t, const Tensor& g) {
    if (aid >= 0) t.accumulate(aid, g);
    if (bid >= 0) {
      if (bcast) {
        Tensor gb = sum_rows(g, bshape);
        if (sign < 0) gb.vec() *= -1.0f;
        t.accumulate(bid, std::move(gb));
      } else if (sign > 0) {
        t.accumulate(bid, g);
      } else {
        t.grad(bid).vec() -= g.vec();
      }
    }
  });
}

// Shared body of the unary ops whose derivative is a function of the output y.
// The forward is an Eigen array expression, so that Eigen's vectorised
// functions are used (libm's transcendental functions are scalar).
template <class FwdArray, class DyFromY>
Var unary(const Var& x, FwdArray fwd, DyFromY dy) {
  Tensor y = Tensor::empty(x.shape());
  y.vec().array() = fwd(x.value.vec().array());
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  const Tensor yv = y;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    Tensor dx = Tensor::empty(g.shape());
    map2(dx.data(), g.data(), yv.data(), g.numel(), [dy](float gi, float yi) { return gi * dy(yi); });
    t.accumulate(xid, std::move(dx));
  });
}

}  // namespace

Var add(const Var& a, const Var& b) { return add_signed("add", a, b, 1.0f); }
Var sub(const Var& a, const Var& b) { return add_signed("sub", a, b, -1.0f); }

Var mul(const Var& a, const Var& b) {
  const bool bcast = row_broadcast("mul", a.value, b.value);
  Tensor y = Tensor::empty(a.shape());
  if (bcast) {
    y.mat() = a.value.mat().array().rowwise() * b.value.vec().transpose().array();
  } else {
    map2(y.data(), a.value.data(), b.value.data(), y.numel(), [](float u, float v) { return u * v; });
  }
  if (!any_recorded({&a, &b})) return Var(y);
  const int aid = a.id, bid = b.id;
  const Tensor av = a.value, bv = b.value;
  return tape_of({&a, &b})->record(y, [=](Tape& t, const Tensor& g) {
    if (aid >= 0) {  // da = g * b
      Tensor da = Tensor::empty(av.shape());
      if (bcast)
        da.mat() = g.mat().array().rowwise() * bv.vec().transpose().array();
      else
        map2(da.data(), g.data(), bv.data(), g.numel(), [](float u, float v) { return u * v; });
      t.accumulate(aid, std::move(da));
    }
    if (bid >= 0) {  // db = g * a (summed over rows when broadcast)
      Tensor ga = Tensor::empty(av.shape());
      map2(ga.data(), g.data(), av.data(), g.numel(), [](float u, float v) { return u * v; });
      t.accumulate(bid, bcast ? sum_rows(ga, bv.shape()) : std::move(ga));
    }
  });
}

Var scale(const Var& x, float s) {
  Tensor y = Tensor::empty(x.shape());
  map1(y.data(), x.value.data(), y.numel(), [s](float v) { return s * v; });
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    Tensor dx = Tensor::empty(g.shape());
    map1(dx.data(), g.data(), g.numel(), [s](float v) { return s * v; });
    t.accumulate(xid, std::move(dx));
  });
}

Var relu(const Var& x) {
  return unary(x, [](auto in) { return in.max(0.0f); }, [](float y) { return y > 0.0f ? 1.0f : 0.0f; });
}

Var sigmoid(const Var& x) {
  return unary(x, [](auto in) { return in.logistic(); }, [](float y) { return y * (1.0f - y); });
}

Var tanh(const Var& x) {
  return unary(x, [](auto in) { return in.tanh(); }, [](float y) { return 1.0f - y * y; });
}

Var dropout(const Var& x, float p, bool training, Rng& rng) {
  if (!training || p <= 0.0f) return x;
  if (p >= 1.0f) shape_error("dropout", "p must be below 1");
  // The mask is drawn sequentially so it depends on the seed alone.
  Tensor mask = Tensor::empty(x.shape());
  const float keep_scale = 1.0f / (1.0f - p);
  for (int64_t i = 0; i < mask.numel(); ++i) mask.at(i) = rng.uniform() >= p ? keep_scale : 0.0f;
  Tensor y = Tensor::empty(x.shape());
  map2(y.data(), x.value.data(), mask.data(), y.numel(), [](float u, float m) { return u * m; });
  if (!any_recorded({&x})) return Var(y);
  const int xid = x.id;
  return x.tape->record(y, [=](Tape& t, const Tensor& g) {
    Tensor dx = Tensor::empty(g.shape());
    map2(dx.data(), g.data(), mask.data(), g.numel(), [](float u, float m) { return u * m; });
    t.accumulate(xid, std::move(dx));
  });
}

}  // namespace roctomap::nn
