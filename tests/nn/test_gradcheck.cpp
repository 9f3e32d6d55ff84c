// Gradient check of every op, one table row per op (ggml's test-backend-ops):
// random inputs with a fixed seed, L = sum(w * out) in double, analytic
// gradients from Tape::backward against central differences.
//
// Tolerances. The engine is float32: an output of order 1 carries a rounding
// error of about 6e-8 relative per operation, so L (a sum of tens of outputs,
// each after a few dozen float operations) is off by up to about 1e-5, and a
// central difference divides that by 2 eps: 5e-4 at eps = 1e-2 and 2e-3 at
// eps = 3e-3. The truncation error is eps^2 / 6 * L''' (about 2e-5 at
// eps = 1e-2 for the smooth ops, whose third derivatives are of order 1; zero
// for the ops that are linear in each input). Hence eps = 1e-2 and
// |num - ana| <= atol + rtol |num| with atol = 2e-3 (3e-3 for the deep
// recurrent rows, whose forward has more float rounding) and rtol = 1e-2. A
// wrong rule is off by O(|grad|) ~ 0.1..1, far outside.
//
// Kinks: relu inputs (and pre-activations) are kept at least 0.05 from 0, max
// pooling inputs are distinct per column with gaps of 0.25 > 2 eps, so no
// perturbation crosses a kink.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nn/gradcheck.hpp"
#include "nn/modules.hpp"
#include "nn/ops.hpp"

#include "random_tensor.hpp"

using namespace roctomap::nn;
using gradcheck::Case;
using gradcheck::leaf;

namespace {

using Vars = std::vector<Var>;

using roctomap::nn::testing::randn;

// Values at least `margin` away from 0 (either sign).
Tensor away_from_zero(const Shape& s, Rng& rng, float margin) {
  Tensor t = randn(s, rng);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = std::copysign(margin + std::abs(t.at(i)), t.at(i));
  return t;
}

// Each column a random permutation of {0, 0.25, 0.5, ...} - offset: distinct,
// with gaps of 0.25.
Tensor distinct_columns(int64_t N, int64_t C, Rng& rng) {
  Tensor t = Tensor::empty(Shape{N, C});
  std::vector<int64_t> perm(N);
  for (int64_t c = 0; c < C; ++c) {
    for (int64_t r = 0; r < N; ++r) perm[r] = r;
    for (int64_t r = N - 1; r > 0; --r) std::swap(perm[r], perm[rng.below(r + 1)]);
    for (int64_t r = 0; r < N; ++r) t.at(r * C + c) = 0.25f * static_cast<float>(perm[r]) - 1.0f;
  }
  return t;
}

// Smallest |pre-activation| of x W^T + b (plain loop, double).
double min_abs_preact(const Tensor& x, const Tensor& W, const Tensor* b) {
  const int64_t N = x.rows(), In = x.cols(), Out = W.dim(0);
  double m = INFINITY;
  for (int64_t r = 0; r < N; ++r)
    for (int64_t o = 0; o < Out; ++o) {
      double z = b ? b->at(o) : 0.0;
      for (int64_t i = 0; i < In; ++i) z += static_cast<double>(x.at(r * In + i)) * W.at(o * In + i);
      m = std::min(m, std::abs(z));
    }
  return m;
}

// --- rows ---

Case linear_case(bool with_bias, Activation act, const Shape& xshape) {
  // For relu, draw until every pre-activation is 0.1 from the kink; a step
  // eps = 1e-2 moves one by at most eps * max|x| < 0.05.
  for (uint64_t seed = 1;; ++seed) {
    Rng rng(seed);
    Tensor x = randn(xshape, rng), W = randn(Shape{3, xshape[xshape.ndim() - 1]}, rng, 0.5f),
           b = randn(Shape{3}, rng);
    if (act == Activation::Relu && min_abs_preact(x, W, with_bias ? &b : nullptr) < 0.1) continue;
    Case c;
    c.inputs = {leaf("x", x), leaf("W", W)};
    if (with_bias) c.inputs.push_back(leaf("b", b));
    c.forward = [with_bias, act](Tape*, const Vars& v) {
      return Vars{linear(v[0], v[1], with_bias ? v[2] : Var(), act)};
    };
    return c;
  }
}

Case binary_case(Var (*op)(const Var&, const Var&), const Shape& a, const Shape& b) {
  Rng rng(2);
  Case c;
  c.inputs = {leaf("a", randn(a, rng)), leaf("b", randn(b, rng))};
  c.forward = [op](Tape*, const Vars& v) { return Vars{op(v[0], v[1])}; };
  return c;
}

// One input x, one output op(x).
Case unary_case(Tensor x, std::function<Var(const Var&)> op) {
  Case c;
  c.inputs = {leaf("x", x)};
  c.forward = [op](Tape*, const Vars& v) { return Vars{op(v[0])}; };
  return c;
}
Case unary_case(const Shape& s, std::function<Var(const Var&)> op, float sd = 1.0f) {
  Rng rng(4);
  return unary_case(randn(s, rng, sd), std::move(op));
}

Case concat_case(int axis, const std::vector<Shape>& shapes) {
  Rng rng(6);
  Case c;
  for (size_t k = 0; k < shapes.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "x%zu", k);
    c.inputs.push_back(leaf(name, randn(shapes[k], rng)));
  }
  c.forward = [axis](Tape*, const Vars& v) { return Vars{concat(v, axis)}; };
  return c;
}

Case loss_case(bool fused) {
  Rng rng(7);
  // Rows 1 and 4 are ignored; the class weights make the mean a weighted one.
  const std::vector<int32_t> targets{2, -100, 0, 3, -100, 1};
  NllOptions opt;
  opt.class_weights = {0.5f, 2.0f, 1.0f, 1.5f};
  Case c;
  c.inputs = {leaf(fused ? "logits" : "logp", randn(Shape{6, 4}, rng))};
  c.forward = [fused, targets, opt](Tape*, const Vars& v) {
    return Vars{fused ? cross_entropy(v[0], targets, opt) : nll_loss(v[0], targets, opt)};
  };
  return c;
}

Case lstm_layer_case(std::vector<uint8_t> step, std::vector<uint8_t> reset) {
  const int64_t T = 4, B = 3, In = 5, H = 4;
  Rng rng(8);
  Case c;
  c.inputs = {
      leaf("x", randn(Shape{T, B, In}, rng)),          leaf("h0", randn(Shape{B, H}, rng, 0.5f)),
      leaf("c0", randn(Shape{B, H}, rng, 0.5f)),       leaf("W_ih", randn(Shape{4 * H, In}, rng, 0.4f)),
      leaf("W_hh", randn(Shape{4 * H, H}, rng, 0.4f)), leaf("b_ih", randn(Shape{4 * H}, rng, 0.3f)),
      leaf("b_hh", randn(Shape{4 * H}, rng, 0.3f))};
  c.forward = [step, reset](Tape*, const Vars& v) {
    return Vars{lstm_layer(v[0], LstmState{v[1], v[2]}, v[3], v[4], v[5], v[6], step, reset).output};
  };
  c.atol = 3e-3;
  return c;
}

// Packed: steps of 3, 3, 2, 1 rows out of a state of 4 (row 3 never steps,
// row 2 ends after t = 1, row 1 after t = 2).
Case lstm_layer_packed_case(std::vector<uint8_t> reset) {
  const std::vector<int64_t> sizes{3, 3, 2, 1};
  const int64_t P = 9, B = 4, In = 5, H = 4;
  Rng rng(18);
  Case c;
  c.inputs = {
      leaf("x", randn(Shape{P, In}, rng)),             leaf("h0", randn(Shape{B, H}, rng, 0.5f)),
      leaf("c0", randn(Shape{B, H}, rng, 0.5f)),       leaf("W_ih", randn(Shape{4 * H, In}, rng, 0.4f)),
      leaf("W_hh", randn(Shape{4 * H, H}, rng, 0.4f)), leaf("b_ih", randn(Shape{4 * H}, rng, 0.3f)),
      leaf("b_hh", randn(Shape{4 * H}, rng, 0.3f))};
  c.forward = [sizes, reset](Tape*, const Vars& v) {
    return Vars{lstm_layer_packed(v[0], sizes, LstmState{v[1], v[2]}, v[3], v[4], v[5], v[6], reset).output};
  };
  c.atol = 3e-3;
  return c;
}

// Every parameter of a store as a checked input.
void add_params(Case& c, ParamStore& store) {
  for (int i = 0; i < store.size(); ++i) c.inputs.push_back(gradcheck::param(store.entry(i).name, store, i));
}

Case lstm_module_case(bool masks) {
  const int64_t T = 3, B = 2, In = 3, H = 4;
  auto store = std::make_shared<ParamStore>();
  const Lstm lstm(*store, "lstm", In, H, 2);
  Rng rng(9);
  lstm.init(*store, rng);
  Lstm::State s0 = lstm.zero_state(B);
  for (Tensor* t : {&s0.h[0], &s0.c[0], &s0.h[1], &s0.c[1]}) *t = randn(t->shape(), rng, 0.5f);
  std::vector<uint8_t> step, reset;
  if (masks) {
    step = {1, 0, 1, 1, 0, 1};   // row 1 naps at t = 0, row 0 at t = 2
    reset = {0, 0, 0, 1, 0, 0};  // row 1 resets at t = 1
  }
  Case c;
  c.inputs = {leaf("x", randn(Shape{T, B, In}, rng))};
  add_params(c, *store);
  c.forward = [store, lstm, s0, step, reset](Tape* tape, const Vars& v) {
    Lstm::State s = s0;  // the call replaces it by the final state
    return Vars{lstm(Binder{store.get(), tape}, v[0], s, step, reset)};
  };
  c.atol = 3e-3;
  return c;
}

Case linear_module_case() {
  auto store = std::make_shared<ParamStore>();
  const Linear fc(*store, "fc", 4, 3);
  Rng rng(10);
  fc.init(*store, rng);
  Case c;
  c.inputs = {leaf("x", randn(Shape{5, 4}, rng))};
  add_params(c, *store);
  c.forward = [store, fc](Tape* tape, const Vars& v) { return Vars{fc(Binder{store.get(), tape}, v[0])}; };
  return c;
}

Case mlp_module_case() {
  // Hidden pre-activations 0.05 from the relu kink (drawn until they are);
  // eps = 3e-3 moves one by less than 0.02. atol 5e-3 for the smaller eps.
  for (uint64_t seed = 1;; ++seed) {
    auto store = std::make_shared<ParamStore>();
    const Mlp mlp(*store, "mlp", {4, 6, 5, 3}, /*relu_last=*/false);
    Rng rng(seed);
    mlp.init(*store, rng);
    Tensor x = randn(Shape{3, 4}, rng);
    double margin = INFINITY;
    {
      NoGrad no_grad;
      Var h(x);
      for (size_t k = 0; k + 1 < mlp.layers.size(); ++k) {
        const Linear& l = mlp.layers[k];
        Tensor bias = store->value(l.bias);
        margin = std::min(margin, min_abs_preact(h.value, store->value(l.weight), &bias));
        h = linear(h, Var(store->value(l.weight)), Var(bias), Activation::Relu);
      }
    }
    if (margin < 0.05) continue;
    Case c;
    c.inputs = {leaf("x", x)};
    add_params(c, *store);
    c.forward = [store, mlp](Tape* tape, const Vars& v) {
      return Vars{mlp(Binder{store.get(), tape}, v[0])};
    };
    c.eps = 3e-3f;
    c.atol = 5e-3;
    return c;
  }
}

struct Row {
  const char* name;
  std::function<Case()> make;
};

// clang-format off
const std::vector<Row>& rows() {
  static const std::vector<Row> table = {
      {"linear_bias_none", [] { return linear_case(true, Activation::None, Shape{5, 4}); }},
      {"linear_bias_relu", [] { return linear_case(true, Activation::Relu, Shape{5, 4}); }},
      {"linear_nobias_none", [] { return linear_case(false, Activation::None, Shape{5, 4}); }},
      {"linear_nobias_relu_3d", [] { return linear_case(false, Activation::Relu, Shape{2, 3, 4}); }},
      {"matmul", [] { return binary_case(matmul, Shape{3, 4}, Shape{4, 2}); }},
      {"add_same", [] { return binary_case(add, Shape{3, 4}, Shape{3, 4}); }},
      {"add_row", [] { return binary_case(add, Shape{2, 3, 4}, Shape{4}); }},
      {"sub_same", [] { return binary_case(sub, Shape{3, 4}, Shape{3, 4}); }},
      {"sub_row", [] { return binary_case(sub, Shape{3, 4}, Shape{4}); }},
      {"mul_same", [] { return binary_case(mul, Shape{3, 4}, Shape{3, 4}); }},
      {"mul_row", [] { return binary_case(mul, Shape{2, 3, 4}, Shape{4}); }},
      {"scale", [] { return unary_case(Shape{3, 4}, [](const Var& x) { return scale(x, -1.7f); }); }},
      {"relu", [] { Rng rng(4); return unary_case(away_from_zero(Shape{3, 5}, rng, 0.05f), relu); }},
      {"sigmoid", [] { return unary_case(Shape{3, 5}, sigmoid, 2.0f); }},
      {"tanh", [] { return unary_case(Shape{3, 5}, roctomap::nn::tanh, 1.5f); }},
      // The same seed on every evaluation: the same mask.
      {"dropout", [] { return unary_case(Shape{4, 5}, [](const Var& x) { Rng r(77); return dropout(x, 0.3f, true, r); }); }},
      {"reshape", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return reshape(x, Shape{4, 6}); }); }},
      {"concat_axis0", [] { return concat_case(0, {Shape{1, 3, 2}, Shape{2, 3, 2}, Shape{3, 3, 2}}); }},
      {"concat_axis1", [] { return concat_case(1, {Shape{2, 1, 3}, Shape{2, 2, 3}, Shape{2, 3, 3}}); }},
      {"concat_last", [] { return concat_case(-1, {Shape{2, 3, 1}, Shape{2, 3, 2}, Shape{2, 3, 3}}); }},
      {"slice_middle", [] { return unary_case(Shape{2, 5, 3}, [](const Var& x) { return slice(x, 1, 1, 4); }); }},
      {"split",
       [] {
         Rng rng(4);
         Case c;
         c.inputs = {leaf("x", randn(Shape{2, 6, 3}, rng))};
         c.forward = [](Tape*, const Vars& v) { return split(v[0], 1, {1, 2, 3}); };
         return c;
       }},
      {"sum", [] { return unary_case(Shape{3, 4}, [](const Var& x) { return sum(x); }); }},
      {"mean", [] { return unary_case(Shape{3, 4}, [](const Var& x) { return mean(x); }); }},
      {"sum_axis0", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return sum(x, 0); }); }},
      {"sum_axis1", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return sum(x, 1); }); }},
      {"sum_axis2", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return sum(x, 2); }); }},
      {"mean_axis0", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return mean(x, 0); }); }},
      {"mean_axis1", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return mean(x, 1); }); }},
      {"mean_axis2", [] { return unary_case(Shape{2, 3, 4}, [](const Var& x) { return mean(x, 2); }); }},
      {"softmax", [] { return unary_case(Shape{3, 5}, softmax, 1.5f); }},
      {"log_softmax", [] { return unary_case(Shape{3, 5}, log_softmax, 1.5f); }},
      {"nll_loss", [] { return loss_case(false); }},
      {"cross_entropy", [] { return loss_case(true); }},
      // Segments 1 and 3 are empty; row 2 belongs to none.
      {"segment_max",
       [] {
         Rng rng(11);
         return unary_case(distinct_columns(7, 3, rng), [](const Var& x) {
           return segment_max(x, std::vector<int32_t>{0, 2, -1, 0, 2, 0, 2}, 4);
         });
       }},
      {"lstm_layer", [] { return lstm_layer_case({}, {}); }},
      // step [T*B]: row 2 naps at t = 0 (its h0 passes through), row 0 at t = 1
      // and t = 3, row 1 at t = 2.
      {"lstm_layer_nap", [] { return lstm_layer_case({1, 1, 0, 0, 1, 1, 1, 0, 1, 0, 1, 1}, {}); }},
      // reset [T*B]: row 1 at t = 0 (no gradient to its h0, c0), row 0 at t = 1,
      // row 2 at t = 3.
      {"lstm_layer_reset", [] { return lstm_layer_case({}, {0, 1, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1}); }},
      // Both: row 0 naps and resets at t = 2 (its state becomes zero).
      {"lstm_layer_nap_reset",
       [] { return lstm_layer_case({1, 1, 0, 1, 0, 1, 0, 1, 1, 1, 1, 0}, {0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0}); }},
      {"lstm_layer_packed", [] { return lstm_layer_packed_case({}); }},
      // reset [P]: row 1 at t = 0 (no gradient to its h0, c0), row 0 at t = 2.
      {"lstm_layer_packed_reset", [] { return lstm_layer_packed_case({0, 1, 0, 0, 0, 0, 1, 0, 0}); }},
      {"lstm_module_2_layers", [] { return lstm_module_case(false); }},
      {"lstm_module_2_layers_masks", [] { return lstm_module_case(true); }},
      {"linear_module", [] { return linear_module_case(); }},
      {"mlp_module", [] { return mlp_module_case(); }},
  };
  return table;
}
// clang-format on

class GradCheck : public ::testing::TestWithParam<size_t> {};

TEST_P(GradCheck, MatchesCentralDifferences) {
  const Row& row = rows()[GetParam()];
  Case c = row.make();
  const gradcheck::Report rep = gradcheck::check(c);
  std::printf("[gradcheck] %-28s eps %.0e  max|err| %.2e  %s\n", row.name, c.eps, rep.max_abs_err,
              rep.ok ? "pass" : "FAIL");
  EXPECT_TRUE(rep.ok) << row.name << "\n" << rep.str();
}

INSTANTIATE_TEST_SUITE_P(Ops, GradCheck, ::testing::Range<size_t>(0, rows().size()),
                         [](const ::testing::TestParamInfo<size_t>& info) {
                           return std::string(rows()[info.param].name);
                         });

// The check itself: a node whose backward is wrong in one element is caught,
// and the report names that element with both values.
TEST(GradCheckHelper, CatchesAWrongRuleAndNamesTheElement) {
  Rng rng(1);
  Case c;
  c.inputs = {leaf("x", randn(Shape{2, 3}, rng))};
  c.forward = [](Tape* tape, const Vars& v) {
    Var y = scale(v[0], 2.0f);
    if (!tape) return Vars{y};
    const int xid = v[0].id;
    // y = 2x, but the rule sends 2g everywhere except element 4, which gets 3g.
    return Vars{tape->record(y.value, [xid](Tape& t, const Tensor& g) {
      Tensor d = g.clone();
      d.vec() *= 2.0f;
      d.at(4) *= 1.5f;
      t.accumulate(xid, std::move(d));
    })};
  };
  const gradcheck::Report rep = gradcheck::check(c);
  ASSERT_EQ(rep.inputs.size(), 1u);
  EXPECT_FALSE(rep.ok);
  EXPECT_EQ(rep.inputs[0].worst, 4);
  EXPECT_NEAR(rep.inputs[0].analytic, 1.5 * rep.inputs[0].numeric, 1e-3);
  EXPECT_NE(rep.str().find("FAIL"), std::string::npos);
}

}  // namespace
