// linear and matmul: forward and backward side by side.
#include <algorithm>

#include "nn/gemm.hpp"
#include "nn/ops.hpp"
#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {

// Rows per block: a block's output (block x Out floats) stays in L2 while the
// bias and activation are applied.
int64_t row_block(int64_t out_features) {
  return std::clamp<int64_t>((256 * 1024) / std::max<int64_t>(out_features, 1), 32, 1024);
}

// y[N, Out] = act(x[N, In] W^T + b) in row blocks; large N in parallel over
// blocks (each block's product single-threaded), small N with a parallel product.
void linear_forward(float* y, const float* x, const float* W, const float* b, int64_t N,
                    int64_t In, int64_t Out, Activation act) {
  // The bias and the activation are applied by the product's epilogue, on
  // each tile while it is still in registers.
  auto block = [&](int64_t r0, int64_t r1) {
    gemm_bias_act(false, true, r1 - r0, Out, In, x + r0 * In, In, W, In, 0.0f, y + r0 * Out, Out, b,
                  act == Activation::Relu);
  };
  const int64_t rb = row_block(Out);
  if (N >= 2 * rb)
    for_row_blocks(N, rb, block);
  else
    block(0, N);
}

}  // namespace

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
  linear_forward(y.data(), x.value.data(), W.value.data(), has_bias ? b.value.data() : nullptr, N,
                 In, Out, act);
  if (!any_recorded({&x, &W, &b})) return Var(y);

  Tape* tape = tape_of({&x, &W, &b});
  const Tensor xv = x.value, Wv = W.value;
  const Tensor yv = act == Activation::Relu ? y : Tensor();  // relu mask source
  const int xid = x.id, Wid = W.id, bid = b.id;
  return tape->record(y, [=](Tape& t, const Tensor& g) {
    // dz = g * relu'(y)
    Tensor dz = g;
    if (act == Activation::Relu) {
      dz = Tensor::empty(g.shape());
      const float* gp = g.data();
      const float* yp = yv.data();
      float* dp = dz.data();
      const int64_t m = g.numel();
#pragma omp parallel for simd if (m > kParallelElems) schedule(static)
      for (int64_t i = 0; i < m; ++i) dp[i] = yp[i] > 0.0f ? gp[i] : 0.0f;
    }
    if (xid >= 0) {  // dx[N, In] = dz[N, Out] W[Out, In]
      Tensor dx = Tensor::empty(xv.shape());
      const int64_t rb = row_block(In);
      auto block = [&](int64_t r0, int64_t r1) {
        gemm(false, false, r1 - r0, In, Out, 1.0f, dz.data() + r0 * Out, Out, Wv.data(), In, 0.0f,
             dx.data() + r0 * In, In);
      };
      if (N >= 2 * rb) for_row_blocks(N, rb, block); else block(0, N);
      t.accumulate(xid, std::move(dx));
    }
    if (Wid >= 0)  // dW[Out, In] += dz^T x
      gemm(true, false, Out, In, N, 1.0f, dz.data(), Out, xv.data(), In, 1.0f, t.grad(Wid).data(), In);
    if (bid >= 0) t.grad(bid).vec() += dz.mat().colwise().sum().transpose();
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
