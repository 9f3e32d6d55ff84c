// linear and matmul: forward and backward side by side.
#include <algorithm>
#include <vector>

#include "nn/gemm.hpp"
#include "nn/ops.hpp"
#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {

// dz = g * relu'(y) (when relu), and db += column sums of dz, in one pass over
// the rows. Column sums run in a fixed row order for any thread count: each
// thread sums a fixed block of rows, and the blocks are added in order.
void relu_mask_and_bias_grad(float* dz, const float* g, const float* y, int64_t N, int64_t Out,
                             bool relu, float* db) {
  constexpr int64_t kRows = 1024;
  const int64_t nblocks = (N + kRows - 1) / kRows;
  std::vector<float> partial(db ? nblocks * Out : 0, 0.0f);
  auto block = [&](int64_t b) {
    const int64_t r0 = b * kRows, r1 = std::min(N, r0 + kRows);
    float* acc = db ? partial.data() + b * Out : nullptr;
    for (int64_t r = r0; r < r1; ++r) {
      const float* gr = g + r * Out;
      float* dr = dz + r * Out;
      if (relu) {
        const float* yr = y + r * Out;
#pragma omp simd
        for (int64_t c = 0; c < Out; ++c) dr[c] = yr[c] > 0.0f ? gr[c] : 0.0f;
      }
      if (acc) {
        const float* src = relu ? dr : gr;
#pragma omp simd
        for (int64_t c = 0; c < Out; ++c) acc[c] += src[c];
      }
    }
  };
  if (nblocks > 1 && num_threads() > 1) {
#pragma omp parallel for schedule(static)
    for (int64_t b = 0; b < nblocks; ++b) block(b);
  } else {
    for (int64_t b = 0; b < nblocks; ++b) block(b);
  }
  if (db)
    for (int64_t b = 0; b < nblocks; ++b)
      for (int64_t c = 0; c < Out; ++c) db[c] += partial[b * Out + c];
}

}  // namespace

// y[N, Out] = act(x[N, In] W^T + b): one product whose epilogue adds the bias
// and applies the activation on each tile while it is in registers.
Var linear(const Var& x, const Var& W, const Var& b, Activation act) {
  const int64_t In = x.value.cols(), N = x.value.rows();
  if (W.value.ndim() != 2 || W.value.dim(1) != In)
    shape_error("linear", "weight " + W.shape().str() + " does not take input " + x.shape().str());
  const int64_t Out = W.value.dim(0);
  const bool has_bias = b.value.defined();
  if (has_bias) check_shape("linear (bias)", b.value, Shape{Out});

  std::vector<int64_t> dims = x.value.shape().vec();
  dims.back() = Out;
  Tensor y = Tensor::empty(Shape(dims));
  const bool relu = act == Activation::Relu;
  gemm_bias_act(false, true, N, Out, In, x.value.data(), In, W.value.data(), In, 0.0f, y.data(), Out,
                has_bias ? b.value.data() : nullptr, relu);
  if (!any_recorded({&x, &W, &b})) return Var(y);

  Tape* tape = tape_of({&x, &W, &b});
  const Tensor xv = x.value, Wv = W.value;
  const Tensor yv = relu ? y : Tensor();  // relu mask source
  const int xid = x.id, Wid = W.id, bid = b.id;
  return tape->record(y, [=](Tape& t, const Tensor& g) {
    // dz = g * relu'(y); db += sum over rows of dz
    Tensor dz = g;
    if (relu) dz = Tensor::empty(g.shape());
    if (relu || bid >= 0)
      relu_mask_and_bias_grad(dz.data(), g.data(), relu ? yv.data() : nullptr, N, Out, relu,
                              bid >= 0 ? t.grad(bid).data() : nullptr);
    if (xid >= 0) {  // dx[N, In] = dz[N, Out] W[Out, In]
      Tensor dx = Tensor::empty(xv.shape());
      gemm(false, false, N, In, Out, 1.0f, dz.data(), Out, Wv.data(), In, 0.0f, dx.data(), In);
      t.accumulate(xid, std::move(dx));
    }
    if (Wid >= 0)  // dW[Out, In] += dz^T x
      gemm(true, false, Out, In, N, 1.0f, dz.data(), Out, xv.data(), In, 1.0f, t.grad(Wid).data(), In);
  });
}

Var matmul(const Var& a, const Var& b) {
  if (a.value.ndim() != 2 || b.value.ndim() != 2 || a.value.dim(1) != b.value.dim(0))
    shape_error("matmul", "cannot multiply " + a.shape().str() + " by " + b.shape().str());
  const int64_t N = a.value.dim(0), K = a.value.dim(1), M = b.value.dim(1);
  Tensor c = Tensor::empty(Shape{N, M});
  gemm(false, false, N, M, K, 1.0f, a.value.data(), K, b.value.data(), M, 0.0f, c.data(), M);
  if (!any_recorded({&a, &b})) return Var(c);
  const Tensor av = a.value, bv = b.value;
  const int aid = a.id, bid = b.id;
  return tape_of({&a, &b})->record(c, [=](Tape& t, const Tensor& g) {
    if (aid >= 0)  // da[N, K] += g[N, M] b^T
      gemm(false, true, N, K, M, 1.0f, g.data(), M, bv.data(), M, 1.0f, t.grad(aid).data(), K);
    if (bid >= 0)  // db[K, M] += a^T g
      gemm(true, false, K, M, N, 1.0f, av.data(), K, g.data(), M, 1.0f, t.grad(bid).data(), M);
  });
}

}  // namespace roctomap::nn
