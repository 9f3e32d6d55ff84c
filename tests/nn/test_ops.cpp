// Forward values of every op against plain-loop references or hand-computed
// cases, the edge cases the op comments promise (ties, empty segments, ignored
// rows, napping and reset), shape errors, and the models' fast inference paths
// against their tape forwards.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "nn/models/fusion_lstm.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/modules.hpp"
#include "nn/ops.hpp"
#include "nn/segment.hpp"

#include "random_tensor.hpp"

using namespace roctomap::nn;

namespace {

// --- helpers and plain references ---

using roctomap::nn::testing::randn;

std::vector<double> as_double(const Tensor& t) {
  std::vector<double> v(t.numel());
  for (int64_t i = 0; i < t.numel(); ++i) v[i] = t.at(i);
  return v;
}

// Every element within tol of the reference; on failure names the worst one.
void expect_all_near(const Tensor& got, const std::vector<double>& ref, double tol, const std::string& what) {
  ASSERT_EQ(got.numel(), static_cast<int64_t>(ref.size())) << what;
  double worst = 0;
  int64_t at = -1;
  for (int64_t i = 0; i < got.numel(); ++i) {
    const double e = std::abs(got.at(i) - ref[i]);
    if (!(e <= worst)) {
      worst = e;
      at = i;
    }
  }
  EXPECT_LE(worst, tol) << what << ": worst element [" << at << "] got " << (at >= 0 ? got.at(at) : 0.0)
                        << " want " << (at >= 0 ? ref[at] : 0.0);
}
void expect_all_near(const Tensor& got, const Tensor& ref, double tol, const std::string& what) {
  expect_all_near(got, as_double(ref), tol, what);
}

bool same_bits(const float* a, const float* b, int64_t n) {
  return std::memcmp(a, b, n * sizeof(float)) == 0;
}

// A copy of n floats as a tensor [n].
Tensor row_tensor(const float* p, int64_t n) { return Tensor::from(std::vector<float>(p, p + n), Shape{n}); }

// y = act(x W^T + b) in double.
std::vector<double> ref_linear(const Tensor& x, const Tensor& W, const Tensor* b, bool relu) {
  const int64_t N = x.rows(), In = x.cols(), Out = W.dim(0);
  std::vector<double> y(N * Out);
  for (int64_t r = 0; r < N; ++r)
    for (int64_t o = 0; o < Out; ++o) {
      double z = b ? b->at(o) : 0.0;
      for (int64_t i = 0; i < In; ++i) z += static_cast<double>(x.at(r * In + i)) * W.at(o * In + i);
      y[r * Out + o] = relu ? std::max(z, 0.0) : z;
    }
  return y;
}

// Softmax of each row in double.
std::vector<double> ref_softmax(const Tensor& x, bool log) {
  const int64_t R = x.rows(), C = x.cols();
  std::vector<double> y(R * C);
  for (int64_t r = 0; r < R; ++r) {
    double mx = -INFINITY, z = 0;
    for (int64_t c = 0; c < C; ++c) mx = std::max(mx, static_cast<double>(x.at(r * C + c)));
    for (int64_t c = 0; c < C; ++c) z += std::exp(x.at(r * C + c) - mx);
    for (int64_t c = 0; c < C; ++c)
      y[r * C + c] = log ? x.at(r * C + c) - mx - std::log(z) : std::exp(x.at(r * C + c) - mx) / z;
  }
  return y;
}

double sigm(double v) { return 1.0 / (1.0 + std::exp(-v)); }

// Expects fn to throw std::invalid_argument whose message names `op`.
template <class F>
void expect_shape_error(F fn, const std::string& op) {
  try {
    fn();
    ADD_FAILURE() << op << ": no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(op), std::string::npos)
        << "message \"" << e.what() << "\" lacks " << op;
  } catch (...) {
    ADD_FAILURE() << op << ": not std::invalid_argument";
  }
}

// sum(w * y) as a recorded scalar, w a constant.
Var weighted(const Var& y, const Tensor& w) { return sum(mul(y, Var(w))); }

// --- forward values ---

TEST(OpsForward, LinearMatchesPlainLoopSmallAndBlocked) {
  Rng rng(1);
  // [2100, 8] x [512, 8]^T runs the forward in row blocks of 512 and the input
  // gradient in row blocks of 1024 (in parallel when there are threads).
  for (int64_t N : {5, 2100}) {
    const int64_t In = 8, Out = N > 100 ? 512 : 3;
    Tensor x = randn(Shape{N, In}, rng), W = randn(Shape{Out, In}, rng), b = randn(Shape{Out}, rng);
    for (bool relu : {false, true})
      for (bool bias : {false, true}) {
        Tape tape;
        Var xv = tape.leaf(x), Wv = tape.leaf(W), bv = bias ? tape.leaf(b) : Var();
        Var y = linear(xv, Wv, bv, relu ? Activation::Relu : Activation::None);
        const std::string what =
            "linear N=" + std::to_string(N) + (relu ? " relu" : "") + (bias ? " bias" : "");
        expect_all_near(y.value, ref_linear(x, W, bias ? &b : nullptr, relu), 1e-4, what);
        // Backward with g = w: dz = w * relu'(y), dx = dz W, dW = dz^T x, db = colsum dz.
        Tensor w = randn(y.shape(), rng);
        tape.backward(weighted(y, w));
        std::vector<double> dz(N * Out), dx(N * In, 0.0), dW(Out * In, 0.0), db(Out, 0.0);
        for (int64_t i = 0; i < N * Out; ++i) dz[i] = (!relu || y.value.at(i) > 0) ? w.at(i) : 0.0;
        for (int64_t r = 0; r < N; ++r)
          for (int64_t o = 0; o < Out; ++o) {
            db[o] += dz[r * Out + o];
            for (int64_t i = 0; i < In; ++i) {
              dx[r * In + i] += dz[r * Out + o] * W.at(o * In + i);
              dW[o * In + i] += dz[r * Out + o] * x.at(r * In + i);
            }
          }
        expect_all_near(tape.grad(xv.id), dx, 1e-3, what + " dx");
        expect_all_near(tape.grad(Wv.id), dW, 1e-2, what + " dW");
        if (bias) expect_all_near(tape.grad(bv.id), db, 1e-2, what + " db");
      }
  }
}

TEST(OpsForward, MatmulMatchesPlainLoop) {
  Rng rng(2);
  Tensor a = randn(Shape{7, 5}, rng), b = randn(Shape{5, 3}, rng);
  std::vector<double> ref(7 * 3, 0.0);
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 5; ++k) ref[i * 3 + j] += static_cast<double>(a.at(i * 5 + k)) * b.at(k * 3 + j);
  expect_all_near(matmul(Var(a), Var(b)).value, ref, 1e-5, "matmul");
}

TEST(OpsForward, ElementwiseMatchPlainLoops) {
  Rng rng(3);
  // [300, 128] is above the parallel threshold of the elementwise loops.
  for (int64_t N : {3, 300}) {
    const int64_t C = N > 100 ? 128 : 4;
    Tensor a = randn(Shape{N, C}, rng), b = randn(Shape{N, C}, rng), r = randn(Shape{C}, rng);
    std::vector<double> add_s(N * C), sub_s(N * C), mul_s(N * C), add_r(N * C), sub_r(N * C), mul_r(N * C),
        sc(N * C), re(N * C), sg(N * C), th(N * C);
    for (int64_t i = 0; i < N * C; ++i) {
      const double u = a.at(i), v = b.at(i), w = r.at(i % C);
      add_s[i] = u + v, sub_s[i] = u - v, mul_s[i] = u * v;
      add_r[i] = u + w, sub_r[i] = u - w, mul_r[i] = u * w;
      sc[i] = -2.5 * u, re[i] = std::max(u, 0.0), sg[i] = sigm(u), th[i] = std::tanh(u);
    }
    const Var A(a), B(b), R(r);
    expect_all_near(add(A, B).value, add_s, 1e-6, "add");
    expect_all_near(sub(A, B).value, sub_s, 1e-6, "sub");
    expect_all_near(mul(A, B).value, mul_s, 1e-6, "mul");
    expect_all_near(add(A, R).value, add_r, 1e-6, "add row");
    expect_all_near(sub(A, R).value, sub_r, 1e-6, "sub row");
    expect_all_near(mul(A, R).value, mul_r, 1e-6, "mul row");
    expect_all_near(scale(A, -2.5f).value, sc, 1e-6, "scale");
    expect_all_near(relu(A).value, re, 0.0, "relu");
    expect_all_near(sigmoid(A).value, sg, 1e-6, "sigmoid");
    expect_all_near(tanh(A).value, th, 1e-6, "tanh");
  }
}

TEST(OpsForward, DropoutScalesKeptValuesAndIsSeeded) {
  Rng rng(4);
  Tensor x = randn(Shape{200, 50}, rng);
  const float p = 0.3f;
  Rng r1(9), r2(9);
  Var y1 = dropout(Var(x), p, true, r1), y2 = dropout(Var(x), p, true, r2);
  int64_t dropped = 0;
  for (int64_t i = 0; i < x.numel(); ++i) {
    const float v = y1.value.at(i);
    if (v == 0.0f && x.at(i) != 0.0f) {
      ++dropped;
    } else {
      EXPECT_FLOAT_EQ(v, x.at(i) * (1.0f / (1.0f - p))) << i;
    }
  }
  EXPECT_TRUE(same_bits(y1.value.data(), y2.value.data(), x.numel()));
  EXPECT_NEAR(static_cast<double>(dropped) / x.numel(), p, 0.02);
  // The identity when not training or p == 0.
  Rng r3(9);
  EXPECT_TRUE(dropout(Var(x), p, false, r3).value.shares_storage(x));
  EXPECT_TRUE(dropout(Var(x), 0.0f, true, r3).value.shares_storage(x));
}

TEST(OpsForward, ShapeOpsMoveValues) {
  Tensor x = Tensor::empty(Shape{2, 3, 2});
  for (int64_t i = 0; i < x.numel(); ++i) x.at(i) = static_cast<float>(i);
  // x[o, m, i] = 6 o + 2 m + i
  expect_all_near(slice(Var(x), 1, 1, 3).value, {2, 3, 4, 5, 8, 9, 10, 11}, 0.0, "slice axis 1");
  expect_all_near(slice(Var(x), -1, 1, 2).value, {1, 3, 5, 7, 9, 11}, 0.0, "slice last axis");
  Tensor y = Tensor::full(Shape{2, 1, 2}, -1.0f);
  expect_all_near(concat({Var(x), Var(y)}, 1).value, {0, 1, 2, 3, 4, 5, -1, -1, 6, 7, 8, 9, 10, 11, -1, -1},
                  0.0, "concat axis 1");
  Var r = reshape(Var(x), Shape{3, 4});
  EXPECT_EQ(r.shape(), (Shape{3, 4}));
  EXPECT_TRUE(r.value.shares_storage(x));
}

TEST(OpsForward, ConcatSliceSplitRoundTrip) {
  Rng rng(5);
  Tensor x = randn(Shape{3, 6, 4}, rng);
  for (int axis : {0, 1, 2}) {
    const int64_t n = x.dim(axis);
    // Pieces of sizes 1, 0 (empty) and the rest.
    std::vector<Var> parts = split(Var(x), axis, {1, 0, n - 1});
    ASSERT_EQ(parts.size(), 3u);
    EXPECT_EQ(parts[1].value.numel(), 0);
    Var back = concat(parts, axis);
    ASSERT_EQ(back.shape(), x.shape());
    EXPECT_TRUE(same_bits(back.value.data(), x.data(), x.numel())) << "axis " << axis;
    Var s = slice(Var(x), axis, 1, n);
    EXPECT_TRUE(same_bits(s.value.data(), parts[2].value.data(), s.value.numel())) << "axis " << axis;
  }
}

TEST(OpsForward, ReductionsMatchPlainLoops) {
  Rng rng(6);
  Tensor x = randn(Shape{2, 3, 4}, rng);
  double total = 0;
  for (int64_t i = 0; i < x.numel(); ++i) total += x.at(i);
  EXPECT_NEAR(sum(Var(x)).value.at(0), total, 1e-5);
  EXPECT_NEAR(mean(Var(x)).value.at(0), total / 24, 1e-6);
  const int64_t d[3] = {2, 3, 4};
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> s;
    for (int64_t a = 0; a < d[0]; ++a)
      for (int64_t b = 0; b < d[1]; ++b)
        for (int64_t c = 0; c < d[2]; ++c) {
          const int64_t idx[3] = {a, b, c};
          if (idx[axis] != 0) continue;
          double acc = 0;
          for (int64_t k = 0; k < d[axis]; ++k) {
            int64_t j[3] = {a, b, c};
            j[axis] = k;
            acc += x.at((j[0] * 3 + j[1]) * 4 + j[2]);
          }
          s.push_back(acc);
        }
    std::vector<double> m(s);
    for (double& v : m) v /= static_cast<double>(d[axis]);
    Var sv = sum(Var(x), axis), mv = mean(Var(x), axis);
    EXPECT_EQ(sv.value.ndim(), 2) << axis;
    expect_all_near(sv.value, s, 1e-5, "sum axis " + std::to_string(axis));
    expect_all_near(mv.value, m, 1e-6, "mean axis " + std::to_string(axis));
  }
}

TEST(OpsForward, SoftmaxRowsSumToOneAndAreStableForLargeInputs) {
  Rng rng(7);
  // [300, 128] runs the rows in parallel; the small one serially.
  for (Shape s : {Shape{3, 5}, Shape{300, 128}}) {
    Tensor x = randn(s, rng, 2.0f);
    const Var p = softmax(Var(x)), lp = log_softmax(Var(x));
    expect_all_near(p.value, ref_softmax(x, false), 1e-6, "softmax");
    expect_all_near(lp.value, ref_softmax(x, true), 1e-5, "log_softmax");
    for (int64_t r = 0; r < x.rows(); ++r) {
      double z = 0;
      for (int64_t c = 0; c < x.cols(); ++c) z += p.value.at(r * x.cols() + c);
      EXPECT_NEAR(z, 1.0, 1e-5) << "row " << r;
    }
  }
  // Magnitude 1000: exp would overflow without the max shift.
  for (float base : {1000.0f, -1000.0f}) {
    Tensor x = randn(Shape{4, 6}, rng), big = Tensor::empty(Shape{4, 6});
    for (int64_t i = 0; i < x.numel(); ++i) big.at(i) = base + x.at(i);
    for (int64_t i = 0; i < x.numel(); ++i) x.at(i) = big.at(i) - base;  // exact
    const Var p = softmax(Var(big)), lp = log_softmax(Var(big));
    for (int64_t i = 0; i < big.numel(); ++i) {
      ASSERT_TRUE(std::isfinite(p.value.at(i)) && std::isfinite(lp.value.at(i))) << i;
    }
    expect_all_near(p.value, ref_softmax(x, false), 1e-6, "softmax of x + 1000");
    expect_all_near(lp.value, ref_softmax(x, true), 1e-5, "log_softmax of x + 1000");
    const std::vector<int32_t> t{0, 5, 2, 3};
    const float ce = cross_entropy(Var(big), t).value.at(0);
    EXPECT_NEAR(ce, nll_loss(lp, t).value.at(0), 1e-5);
    EXPECT_TRUE(std::isfinite(ce));
  }
}

// --- segment pools ---

TEST(OpsSegment, MaxTiesGoToLowestRowAndEmptySegmentsAreZero) {
  // Segment 0 ties: column 0 at rows 1, 2, 4 (value 3); column 1 at rows 0,
  // 1, 4 (value 5). Segment 2 is empty; row 5 is in no segment.
  Tensor x = Tensor::from({1, 5, 3, 5, 3, 2, 9, 9, 3, 5, 50, 50}, Shape{6, 2});
  const std::vector<int32_t> seg{0, 0, 0, 1, 0, -1};
  Tape tape;
  Var xv = tape.leaf(x);
  Var y = segment_max(xv, seg, 3);
  expect_all_near(y.value, {3, 5, 9, 9, 0, 0}, 0.0, "segment_max");
  expect_all_near(segment_max(Var(x), seg, 3).value, {3, 5, 9, 9, 0, 0}, 0.0, "segment_max unrecorded");
  const Tensor w = Tensor::from({0.5f, -2.0f, 1.5f, 4.0f, 7.0f, 11.0f}, Shape{3, 2});
  tape.backward(weighted(y, w));
  // Exactly: each (segment, column) sends its gradient to one row only; the
  // empty segment's weights (7, 11) reach nobody.
  const Tensor& d = tape.grad(xv.id);
  const std::vector<float> want{0, -2.0f, 0.5f, 0, 0, 0, 1.5f, 4.0f, 0, 0, 0, 0};
  for (int64_t i = 0; i < d.numel(); ++i) EXPECT_EQ(d.at(i), want[i]) << "element " << i;
}

TEST(OpsSegment, MaxUpdateKeepsLowestRowAcrossChunks) {
  // The chunked path: rows 0-2, then rows 3-4 with their offset.
  Tensor x = Tensor::from({1, 4, 2, 2, 4, 0, 4, 4, 2, 1}, Shape{5, 2});
  const std::vector<int32_t> seg{0, 0, 1, 0, 1};
  std::vector<float> y(4, -std::numeric_limits<float>::infinity());
  std::vector<int32_t> arg(4, -1);
  segment_max_update(y.data(), arg.data(), x.data(), seg.data(), 3, 2, 2, 0);
  segment_max_update(y.data(), arg.data(), x.data() + 6, seg.data() + 3, 2, 2, 2, 3);
  EXPECT_EQ(y, (std::vector<float>{4, 4, 4, 1}));
  EXPECT_EQ(arg, (std::vector<int32_t>{3, 0, 2, 4}));
}

TEST(OpsSegment, MaxMatchesPlainLoopOnLargeInput) {
  // [600, 130] with 20 segments runs over column blocks in parallel.
  Rng rng(9);
  const int64_t N = 600, C = 130, S = 20;
  Tensor x = randn(Shape{N, C}, rng);
  std::vector<int32_t> seg(N);
  for (int64_t r = 0; r < N; ++r) seg[r] = static_cast<int32_t>(rng.below(S + 1)) - 1;  // -1 .. S-1
  for (int32_t& s : seg)
    if (s == 7) s = 8;  // segment 7 empty
  std::vector<double> ref(S * C, -INFINITY);
  std::vector<int64_t> arg(S * C, -1);
  for (int64_t r = 0; r < N; ++r)
    if (seg[r] >= 0)
      for (int64_t c = 0; c < C; ++c)
        if (x.at(r * C + c) > ref[seg[r] * C + c]) {
          ref[seg[r] * C + c] = x.at(r * C + c);
          arg[seg[r] * C + c] = r;
        }
  for (double& v : ref)
    if (v == -INFINITY) v = 0;
  Tape tape;
  Var xv = tape.leaf(x);
  Var y = segment_max(xv, seg, S);
  expect_all_near(y.value, ref, 0.0, "segment_max");
  expect_all_near(segment_max(Var(x), seg, S).value, ref, 0.0, "segment_max unrecorded");
  Tensor w = randn(y.shape(), rng);
  tape.backward(weighted(y, w));
  std::vector<double> d(N * C, 0.0);
  for (int64_t i = 0; i < S * C; ++i)
    if (arg[i] >= 0) d[arg[i] * C + i % C] += w.at(i);
  expect_all_near(tape.grad(xv.id), d, 0.0, "segment_max dx");
}

TEST(OpsSegment, SegmentIdOutOfRangeThrows) {
  Tensor x = Tensor::zeros(Shape{3, 2});
  const std::vector<int32_t> seg{0, 3, 1};
  expect_shape_error([&] { segment_max(Var(x), seg, 3); }, "segment_max");
  std::vector<float> y(6, -INFINITY);
  expect_shape_error([&] { segment_max_update(y.data(), nullptr, x.data(), seg.data(), 3, 2, 3, 0); },
                     "segment_max");
  const std::vector<int32_t> short_seg{0, 1};
  expect_shape_error([&] { segment_max(Var(x), short_seg, 3); }, "segment_max");
}

// --- losses ---

TEST(OpsLoss, NllWeightedMeanIsPyTorchsDefinition) {
  // Hand example: rows 0, 1, 3 count with weights w[0] = 2, w[1] = 1,
  // w[2] = 0.5; row 2 is ignored.
  //   loss = (2 * 0.5 + 1 * 0.25 + 0.5 * 0.5) / (2 + 1 + 0.5) = 1.5 / 3.5 = 3/7
  Tensor logp =
      Tensor::from({-0.5f, -1, -2, -3, -0.25f, -1, -1.5f, -0.75f, -0.125f, -2, -2, -0.5f}, Shape{4, 3});
  const std::vector<int32_t> t{0, 1, -100, 2};
  NllOptions opt;
  opt.class_weights = {2.0f, 1.0f, 0.5f};
  Tape tape;
  Var lp = tape.leaf(logp);
  Var loss = nll_loss(lp, t, opt);
  EXPECT_NEAR(loss.value.at(0), 3.0 / 7.0, 1e-7);
  tape.backward(loss);
  // d loss / d logp[r, t_r] = -w[t_r] / 3.5
  expect_all_near(tape.grad(lp.id), {-4.0 / 7, 0, 0, 0, -2.0 / 7, 0, 0, 0, 0, 0, 0, -1.0 / 7}, 1e-7,
                  "nll dlogp");
}

TEST(OpsLoss, CrossEntropyHandExample) {
  // Row 0: logits (0, 0), target 1, p = (1/2, 1/2); row 1: logits (ln 3, 0),
  // target 0, p = (3/4, 1/4); row 2 ignored. Weights w = (1, 3):
  //   loss = (3 ln 2 + 1 ln(4/3)) / (3 + 1)
  //   d logits = w[t] (p - onehot) / 4: row 0 (3/8, -3/8), row 1 (-1/16, 1/16)
  Tensor logits = Tensor::from({0, 0, std::log(3.0f), 0, 5, -5}, Shape{3, 2});
  const std::vector<int32_t> t{1, 0, 7};
  NllOptions opt;
  opt.ignore_index = 7;
  opt.class_weights = {1.0f, 3.0f};
  Tape tape;
  Var x = tape.leaf(logits);
  Var loss = cross_entropy(x, t, opt);
  EXPECT_NEAR(loss.value.at(0), (3 * std::log(2.0) + std::log(4.0 / 3.0)) / 4, 1e-6);
  tape.backward(loss);
  expect_all_near(tape.grad(x.id), {0.375, -0.375, -0.0625, 0.0625, 0, 0}, 1e-6, "cross_entropy dlogits");
}

TEST(OpsLoss, CrossEntropyEqualsNllOfLogSoftmax) {
  Rng rng(10);
  Tensor logits = randn(Shape{8, 5}, rng, 2.0f);
  const std::vector<int32_t> t{0, 4, -100, 2, 2, 1, -100, 3};
  NllOptions opt;
  opt.class_weights = {0.3f, 1.0f, 2.0f, 0.7f, 1.2f};
  Tape t1, t2;
  Var a = t1.leaf(logits), b = t2.leaf(logits);
  Var la = cross_entropy(a, t, opt), lb = nll_loss(log_softmax(b), t, opt);
  EXPECT_NEAR(la.value.at(0), lb.value.at(0), 1e-6);
  t1.backward(la);
  t2.backward(lb);
  expect_all_near(t1.grad(a.id), t2.grad(b.id), 1e-6, "d logits");
}

TEST(OpsLoss, EveryRowIgnoredGivesZeroLossAndZeroGradient) {
  Rng rng(11);
  Tensor logits = randn(Shape{3, 4}, rng);
  const std::vector<int32_t> t{-100, -100, -100};
  for (bool fused : {false, true}) {
    Tape tape;
    Var x = tape.leaf(logits);
    Var loss = fused ? cross_entropy(x, t) : nll_loss(log_softmax(x), t);
    EXPECT_EQ(loss.value.at(0), 0.0f);
    tape.backward(loss);
    const Tensor& d = tape.grad(x.id);
    for (int64_t i = 0; i < d.numel(); ++i)
      EXPECT_EQ(d.at(i), 0.0f) << (fused ? "cross_entropy " : "nll ") << i;
  }
  // No rows at all.
  Tensor none = Tensor::zeros(Shape{0, 4});
  EXPECT_EQ(cross_entropy(Var(none), std::span<const int32_t>{}).value.at(0), 0.0f);
}

TEST(OpsLoss, TargetOutOfRangeThrows) {
  Tensor x = Tensor::zeros(Shape{2, 3});
  for (const std::vector<int32_t>& t : {std::vector<int32_t>{0, 3}, std::vector<int32_t>{-1, 0}}) {
    expect_shape_error([&] { nll_loss(Var(x), t); }, "nll_loss");
    expect_shape_error([&] { cross_entropy(Var(x), t); }, "cross_entropy");
  }
  const std::vector<int32_t> short_t{0};
  expect_shape_error([&] { nll_loss(Var(x), short_t); }, "nll_loss");
  NllOptions bad;
  bad.class_weights = {1, 2};
  const std::vector<int32_t> ok{0, 1};
  expect_shape_error([&] { cross_entropy(Var(x), ok, bad); }, "cross_entropy");
}

// --- LSTM layer ---

struct LstmFixture {
  static constexpr int64_t T = 4, B = 3, In = 5, H = 4;
  Tensor x, h0, c0, W_ih, W_hh, b_ih, b_hh;
  LstmFixture() {
    Rng rng(12);
    x = randn(Shape{T, B, In}, rng);
    h0 = randn(Shape{B, H}, rng, 0.5f);
    c0 = randn(Shape{B, H}, rng, 0.5f);
    W_ih = randn(Shape{4 * H, In}, rng, 0.4f);
    W_hh = randn(Shape{4 * H, H}, rng, 0.4f);
    b_ih = randn(Shape{4 * H}, rng, 0.3f);
    b_hh = randn(Shape{4 * H}, rng, 0.3f);
  }
  LstmSequence run(const Tensor& xs, const Tensor& h, const Tensor& c, std::span<const uint8_t> step = {},
                   std::span<const uint8_t> reset = {}) const {
    return lstm_layer(Var(xs), LstmState{Var(h), Var(c)}, Var(W_ih), Var(W_hh), Var(b_ih), Var(b_hh), step,
                      reset);
  }
  const float* row(const Tensor& seq, int64_t t, int64_t b) const { return seq.data() + (t * B + b) * H; }
};

namespace {

// The reference cell, composed of the elementwise ops: gates [B, 4H] in
// PyTorch's order (i, f, g, o), c' = sigmoid(f) c + sigmoid(i) tanh(g),
// h' = sigmoid(o) tanh(c').
LstmState composed_lstm_cell(const Var& gates, const Var& c_prev) {
  const int64_t H = c_prev.value.cols();
  const std::vector<Var> g = split(gates, 1, {H, H, H, H});
  const Var c = add(mul(sigmoid(g[1]), c_prev), mul(sigmoid(g[0]), roctomap::nn::tanh(g[2])));
  return {mul(sigmoid(g[3]), roctomap::nn::tanh(c)), c};
}

}  // namespace

TEST(OpsLstm, LayerEqualsCellsWithLinearGates) {
  const LstmFixture f;
  constexpr int64_t T = LstmFixture::T, B = LstmFixture::B, H = LstmFixture::H;
  // Both on tapes, to compare the fused backward with the composed one too.
  Tape t1, t2;
  auto leaves = [&](Tape& t) {
    return std::vector<Var>{t.leaf(f.x),    t.leaf(f.h0),   t.leaf(f.c0),  t.leaf(f.W_ih),
                            t.leaf(f.W_hh), t.leaf(f.b_ih), t.leaf(f.b_hh)};
  };
  const std::vector<Var> a = leaves(t1), b = leaves(t2);
  LstmSequence seq = lstm_layer(a[0], LstmState{a[1], a[2]}, a[3], a[4], a[5], a[6]);
  // T cells: gates = linear(x_t, W_ih, b_ih) + linear(h, W_hh, b_hh).
  LstmState s{b[1], b[2]};
  std::vector<Var> hs;
  for (int64_t t = 0; t < T; ++t) {
    Var xt = reshape(slice(b[0], 0, t, t + 1), Shape{B, LstmFixture::In});
    s = composed_lstm_cell(add(linear(xt, b[3], b[5]), linear(s.h, b[4], b[6])), s.c);
    hs.push_back(reshape(s.h, Shape{1, B, H}));
    expect_all_near(seq.output.value.rows_view(t, t + 1).reshape(Shape{B, H}).clone(), s.h.value, 1e-5,
                    "h at t = " + std::to_string(t));
  }
  expect_all_near(seq.h_last, s.h.value, 1e-5, "h_last");
  expect_all_near(seq.c_last, s.c.value, 1e-5, "c_last");
  Rng rng(13);
  Tensor w = randn(Shape{T, B, H}, rng);
  t1.backward(weighted(seq.output, w));
  t2.backward(weighted(concat(hs, 0), w));
  const char* names[] = {"x", "h0", "c0", "W_ih", "W_hh", "b_ih", "b_hh"};
  for (int i = 0; i < 7; ++i)
    expect_all_near(t1.grad(a[i].id), t2.grad(b[i].id), 1e-5, std::string("d") + names[i]);
}

TEST(OpsLstm, NappingRowsKeepTheirState) {
  const LstmFixture f;
  constexpr int64_t B = LstmFixture::B, H = LstmFixture::H;
  // step [T*B]: row 2 naps at t = 0; row 1 at t = 1 and at the last step t = 3.
  const std::vector<uint8_t> step{1, 1, 0, 1, 0, 1, 1, 1, 1, 1, 0, 1};
  const LstmSequence s = f.run(f.x, f.h0, f.c0, step);
  const Tensor& out = s.output.value;
  // A napping row's output repeats its h.
  EXPECT_TRUE(same_bits(f.row(out, 0, 2), f.h0.data() + 2 * H, H));
  EXPECT_TRUE(same_bits(f.row(out, 1, 1), f.row(out, 0, 1), H));
  EXPECT_TRUE(same_bits(f.row(out, 3, 1), f.row(out, 2, 1), H));
  EXPECT_TRUE(same_bits(s.h_last.data() + H, f.row(out, 2, 1), H));
  // Its c is carried unchanged: row 1's final c is its c after three steps.
  const std::span<const uint8_t> steps(step);
  const LstmSequence s3 = f.run(f.x.rows_view(0, 3).clone(), f.h0, f.c0, steps.first(3 * B));
  expect_all_near(row_tensor(s.c_last.data() + H, H), row_tensor(s3.c_last.data() + H, H), 1e-6,
                  "napping c at the last step");
  // One step in which row 2 naps: its state is h0's and c0's row.
  const LstmSequence s1 = f.run(f.x.rows_view(0, 1).clone(), f.h0, f.c0, steps.first(B));
  EXPECT_TRUE(same_bits(s1.c_last.data() + 2 * H, f.c0.data() + 2 * H, H));
  EXPECT_TRUE(same_bits(s1.h_last.data() + 2 * H, f.h0.data() + 2 * H, H));
  // Row 0 never naps: it is unaffected by the others' napping.
  const LstmSequence plain = f.run(f.x, f.h0, f.c0);
  for (int64_t t = 0; t < LstmFixture::T; ++t)
    EXPECT_TRUE(same_bits(f.row(out, t, 0), f.row(plain.output.value, t, 0), H)) << "row 0, t = " << t;
}

TEST(OpsLstm, ResetRowsStartFromZero) {
  const LstmFixture f;
  constexpr int64_t B = LstmFixture::B, H = LstmFixture::H;
  // reset [T*B]: row 0 at t = 2, row 2 at t = 0.
  const std::vector<uint8_t> reset{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0};
  const LstmSequence s = f.run(f.x, f.h0, f.c0, {}, reset);
  const Tensor zeros = Tensor::zeros(Shape{B, H});
  for (auto [t, b] : {std::pair<int64_t, int64_t>{2, 0}, {0, 2}}) {
    // The same step from a fresh zero state.
    const LstmSequence fresh = f.run(f.x.rows_view(t, t + 1).clone(), zeros, zeros);
    expect_all_near(row_tensor(f.row(s.output.value, t, b), H),
                    row_tensor(fresh.output.value.data() + b * H, H), 1e-6,
                    "reset row " + std::to_string(b) + " at t = " + std::to_string(t));
  }
  // Steps before a reset are those of the plain run.
  const LstmSequence plain = f.run(f.x, f.h0, f.c0);
  for (int64_t t = 0; t < 2; ++t)
    EXPECT_TRUE(same_bits(f.row(s.output.value, t, 0), f.row(plain.output.value, t, 0), H));
}

// --- shape errors ---

TEST(OpsErrors, ShapeErrorsNameTheOp) {
  const Var a(Tensor::zeros(Shape{2, 3})), b(Tensor::zeros(Shape{3, 2})), v4(Tensor::zeros(Shape{4}));
  expect_shape_error([&] { linear(a, b, Var()); }, "linear");
  expect_shape_error(
      [&] {
        linear(a, Var(Tensor::zeros(Shape{4, 3})), Var(Tensor::zeros(Shape{3})));
      },
      "linear");
  expect_shape_error([&] { matmul(a, a); }, "matmul");
  expect_shape_error([&] { add(a, b); }, "add");
  expect_shape_error([&] { sub(a, v4); }, "sub");
  expect_shape_error([&] { mul(a, b); }, "mul");
  expect_shape_error([&] { reshape(a, Shape{4}); }, "reshape");
  expect_shape_error([&] { concat({a, b}, 0); }, "concat");
  expect_shape_error([&] { concat({}, 0); }, "concat");
  expect_shape_error([&] { concat({a}, 2); }, "concat");
  expect_shape_error([&] { slice(a, 1, 2, 4); }, "slice");
  expect_shape_error([&] { slice(a, 3, 0, 1); }, "slice");
  expect_shape_error([&] { split(a, 1, {1, 1}); }, "split");
  expect_shape_error([&] { sum(a, 2); }, "sum");
  expect_shape_error([&] { mean(a, -3); }, "mean");
  expect_shape_error([&] { softmax(Var(Tensor::zeros(Shape{2, 0}))); }, "softmax");
  expect_shape_error([&] { log_softmax(Var(Tensor::zeros(Shape{2, 0}))); }, "log_softmax");
  const LstmFixture f;
  expect_shape_error([&] { f.run(f.x.rows_view(0, 1).reshape(Shape{3, 5}), f.h0, f.c0); }, "lstm_layer");
  expect_shape_error([&] { f.run(f.x, f.c0.rows_view(0, 2), f.c0); }, "lstm_layer");
  const std::vector<uint8_t> short_mask(5, 1);
  expect_shape_error([&] { f.run(f.x, f.h0, f.c0, short_mask); }, "lstm_layer");
  expect_shape_error([&] { f.run(f.x, f.h0, f.c0, {}, short_mask); }, "lstm_layer");
  expect_shape_error(
      [&] {
        lstm_layer(Var(f.x), LstmState{Var(f.h0), Var(f.c0)}, Var(f.W_hh), Var(f.W_hh), Var(f.b_ih),
                   Var(f.b_hh));
      },
      "lstm_layer");
}

// --- models: fast inference paths against the tape forwards ---

TEST(Models, PointNetInferEqualsForwardPlusSoftmax) {
  PointNetConfig cfg;
  cfg.point_mlp = {3, 16, 32, 48};
  cfg.object_mlp = {48, 24, 16};
  cfg.num_classes = 4;
  ParamStore store;
  PointNet net(store, cfg);
  Rng rng(14);
  net.init(rng);
  // 1300 points (three blocks of the chunked point MLP) in 7 clusters; cluster
  // 4 is empty.
  const int64_t N = 1300, S = 7;
  Tensor points = Tensor::empty(Shape{N, 3});
  std::vector<int32_t> seg(N);
  for (int64_t r = 0; r < N; ++r) {
    int32_t s = static_cast<int32_t>(rng.below(S - 1));
    seg[r] = s >= 4 ? s + 1 : s;
    for (int k = 0; k < 3; ++k)
      points.at(r * 3 + k) = 0.5f * rng.normal() + 0.2f * static_cast<float>(seg[r] - 3);
  }
  const PointNet::Output out = net.forward(nullptr, points, seg, S);
  const Tensor ref_probs = softmax(out.logits).value;
  Tensor features, probs;
  net.infer(points, seg, S, &features, &probs);
  ASSERT_EQ(features.shape(), (Shape{S, 16}));
  ASSERT_EQ(probs.shape(), (Shape{S, 4}));
  expect_all_near(features, out.features.value, 1e-4, "features");
  expect_all_near(probs, ref_probs, 1e-4, "probs");
}

// Dropout acts on the classifier's input only: the object features are the
// undropped ones, the logits change, and p = 0 is the plain forward.
TEST(Models, PointNetDropoutOnlyBeforeTheClassifier) {
  PointNetConfig cfg;
  cfg.point_mlp = {3, 16, 32};
  cfg.object_mlp = {32, 24, 16};
  ParamStore store;
  PointNet net(store, cfg);
  Rng rng(21);
  net.init(rng);
  const int64_t N = 60, S = 3;
  Tensor points = Tensor::empty(Shape{N, 3});
  std::vector<int32_t> seg(N);
  for (int64_t r = 0; r < N; ++r) {
    seg[r] = static_cast<int32_t>(r % S);
    for (int k = 0; k < 3; ++k) points.at(r * 3 + k) = rng.normal();
  }
  const PointNet::Output plain = net.forward(nullptr, points, seg, S);
  Rng d1(5), d0(5);
  const PointNet::Output dropped = net.forward(nullptr, points, seg, S, 0.5f, &d1);
  const PointNet::Output zero = net.forward(nullptr, points, seg, S, 0.0f, &d0);
  expect_all_near(dropped.features.value, plain.features.value, 0.0, "features");
  expect_all_near(zero.logits.value, plain.logits.value, 0.0, "logits with p = 0");
  double diff = 0;
  for (int64_t i = 0; i < plain.logits.value.numel(); ++i)
    diff = std::max<double>(diff, std::abs(dropped.logits.value.at(i) - plain.logits.value.at(i)));
  EXPECT_GT(diff, 1e-3) << "dropout did not change the logits";
}

TEST(Models, FusionLstmStepEqualsForwardOfOneStep) {
  FusionLstmConfig cfg;
  cfg.input = 24;
  cfg.hidden = 20;
  cfg.num_layers = 2;
  cfg.num_classes = 4;
  ParamStore store;
  FusionLstm net(store, cfg);
  Rng rng(15);
  net.init(rng);
  // 600 cells: three blocks of the batched step.
  const int64_t N = 600, L = cfg.num_layers, H = cfg.hidden;
  Tensor x = randn(Shape{N, cfg.input}, rng);
  Tensor h = randn(Shape{L, N, H}, rng, 0.5f), c = randn(Shape{L, N, H}, rng, 0.5f);
  Lstm::State state;
  for (int64_t l = 0; l < L; ++l) {
    state.h.push_back(h.rows_view(l, l + 1).reshape(Shape{N, H}).clone());
    state.c.push_back(c.rows_view(l, l + 1).reshape(Shape{N, H}).clone());
  }
  const Var logits = net.forward(nullptr, x.reshape(Shape{1, N, cfg.input}), state);
  const Tensor ref_probs = softmax(logits).value;
  Tensor probs = Tensor::empty(Shape{N, cfg.num_classes});
  net.step(x, h, c, probs);
  expect_all_near(probs, ref_probs, 1e-4, "probs");
  for (int64_t l = 0; l < L; ++l) {
    expect_all_near(h.rows_view(l, l + 1).reshape(Shape{N, H}).clone(), state.h[l], 1e-4,
                    "h layer " + std::to_string(l));
    expect_all_near(c.rows_view(l, l + 1).reshape(Shape{N, H}).clone(), state.c[l], 1e-4,
                    "c layer " + std::to_string(l));
  }
}

// The map's path (FusionLstm::input_gates once per detector row, mixed per
// cell by step_from_mixture) against step() on the mean features: the first
// layer's product is linear, so the two agree up to rounding.
TEST(Models, FusionLstmStepFromRowMixturesEqualsStepOfTheMean) {
  FusionLstmConfig cfg;
  cfg.input = 32;
  cfg.hidden = 16;
  ParamStore store;
  FusionLstm net(store, cfg);
  Rng rng(21);
  net.init(rng);
  const int64_t R = 9, N = 700, L = cfg.num_layers, H = cfg.hidden, G = 4 * H;
  const Tensor rows = randn(Shape{R, cfg.input}, rng);
  Tensor table = Tensor::empty(Shape{R, G});
  net.input_gates(rows, table);
  // Each cell: the mean of 1-3 distinct rows with point counts 1-5.
  Tensor x = Tensor::zeros(Shape{N, cfg.input});
  std::vector<int32_t> begin, count, index;
  std::vector<float> weight;
  for (int64_t m = 0; m < N; ++m) {
    const int64_t parts = 1 + m % 3;
    std::vector<float> w(parts);
    float total = 0;
    for (int64_t p = 0; p < parts; ++p) total += (w[p] = static_cast<float>(1 + (m + p) % 5));
    begin.push_back(static_cast<int32_t>(index.size()));
    count.push_back(static_cast<int32_t>(parts));
    for (int64_t p = 0; p < parts; ++p) {
      const int64_t r = (m * 7 + p * 4) % R;
      index.push_back(static_cast<int32_t>(r));
      weight.push_back(w[p] / total);
      for (int64_t j = 0; j < cfg.input; ++j) x.at(m * cfg.input + j) += w[p] * rows.at(r * cfg.input + j);
    }
    for (int64_t j = 0; j < cfg.input; ++j) x.at(m * cfg.input + j) /= total;
  }
  Tensor h = randn(Shape{L, N, H}, rng, 0.5f), c = randn(Shape{L, N, H}, rng, 0.5f);
  Tensor h2 = h.clone(), c2 = c.clone();
  Tensor probs = Tensor::empty(Shape{N, cfg.num_classes}), probs2 = Tensor::empty(Shape{N, cfg.num_classes});
  net.step(x, h, c, probs);
  const InputMixture mix{&table, begin.data(), count.data(), index.data(), weight.data()};
  net.step_from_mixture(N, mix, h2, c2, probs2);
  expect_all_near(probs2, probs, 1e-5, "probs");
  expect_all_near(h2, h, 1e-5, "h");
  expect_all_near(c2, c, 1e-5, "c");
  // One row's products are x W_ih0^T.
  Tensor one = Tensor::empty(Shape{1, G});
  net.input_gates(rows.rows_view(3, 4).clone(), one);
  expect_all_near(one, table.rows_view(3, 4).clone(), 1e-5, "row 3");
  // A row outside the table is refused.
  index[5] = static_cast<int32_t>(R);
  EXPECT_THROW(net.step_from_mixture(N, mix, h2, c2, probs2), std::invalid_argument);
}

}  // namespace
