// The tape (recording, NoGrad, accumulation, clearing), the caching
// allocator's steady state, the optimizers against PyTorch's update rules
// worked by hand, and bit-exact determinism of a training run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

#include "nn/allocator.hpp"
#include "nn/modules.hpp"
#include "nn/ops.hpp"
#include "nn/optim.hpp"

#include "random_tensor.hpp"

using namespace roctomap::nn;

namespace {

using roctomap::nn::testing::randn;

// --- recording ---

TEST(Tape, NoGradRecordsNothing) {
  Tape tape;
  Var x = tape.leaf(Tensor::full(Shape{2, 3}, 0.5f));
  ParamStore store;
  const Linear fc(store, "fc", 3, 2);
  const std::size_t before = tape.size();
  {
    NoGrad no_grad;
    EXPECT_FALSE(grad_enabled());
    Var y = sigmoid(fc(Binder{&store, &tape}, relu(x)));
    Var l = sum(mul(y, y));
    EXPECT_EQ(y.id, -1);
    EXPECT_EQ(l.id, -1);
    EXPECT_FALSE(y.recorded());
    {
      NoGrad nested;
      EXPECT_FALSE(grad_enabled());
    }
    EXPECT_FALSE(grad_enabled());  // the outer scope is still in force
  }
  EXPECT_EQ(tape.size(), before);
  EXPECT_TRUE(grad_enabled());
  // Recording is per thread: another thread records while this one is in NoGrad.
  NoGrad no_grad;
  bool other = false;
  std::thread([&] { other = grad_enabled(); }).join();
  EXPECT_TRUE(other);
}

TEST(Tape, OpsOnUnrecordedInputsRecordNothing) {
  Tape tape;
  Var x = tape.leaf(Tensor::full(Shape{2, 2}, 1.0f));
  const std::size_t before = tape.size();
  const Var a(Tensor::full(Shape{2, 2}, 2.0f)), b(Tensor::full(Shape{2}, 3.0f));
  const Var y = sum(softmax(tanh(add(mul(a, b), scale(a, 2.0f)))));
  EXPECT_EQ(y.id, -1);
  EXPECT_EQ(concat({a, a}, 0).id, -1);
  EXPECT_EQ(tape.size(), before);
  // One recorded input is enough for a node.
  const Var z = add(a, x);
  EXPECT_TRUE(z.recorded());
  EXPECT_EQ(z.tape, &tape);
  EXPECT_EQ(tape.size(), before + 1);
}

TEST(Tape, BackwardNeedsARecordedScalarOfThisTape) {
  Tape tape, other;
  Var x = tape.leaf(Tensor::full(Shape{2, 3}, 1.0f));
  EXPECT_THROW(tape.backward(relu(x)), std::invalid_argument);
  EXPECT_THROW(tape.backward(Var(Tensor::zeros(Shape{1}))), std::invalid_argument);
  EXPECT_THROW(other.backward(sum(x)), std::invalid_argument);
  EXPECT_NO_THROW(tape.backward(sum(x)));
}

TEST(Tape, GradientsOfAParameterUsedTwiceAccumulate) {
  ParamStore store;
  const int w = store.add("w", Shape{2, 3});
  Rng rng(1);
  store.value(w).copy_from(randn(Shape{2, 3}, rng));
  const Tensor x = randn(Shape{4, 3}, rng);
  // Bound twice (two leaves into the same store gradient) ...
  auto grad_of = [&](bool twice) {
    store.zero_grad();
    Tape tape;
    const Binder p{&store, &tape};
    Var y = linear(Var(x), p(w), Var());
    if (twice) y = add(y, linear(Var(x), p(w), Var()));
    tape.backward(sum(y));
    return store.grad(w).clone();
  };
  const Tensor g1 = grad_of(false), g2 = grad_of(true);
  for (int64_t i = 0; i < g1.numel(); ++i) EXPECT_FLOAT_EQ(g2.at(i), 2.0f * g1.at(i)) << i;
  // ... one leaf used twice: d sum(w * w) = 2 w ...
  store.zero_grad();
  {
    Tape tape;
    Var v = Binder{&store, &tape}(w);
    tape.backward(sum(mul(v, v)));
  }
  for (int64_t i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(store.grad(w).at(i), 2.0f * store.value(w).at(i)) << i;
  // ... and a second backward without zero_grad adds to the store.
  {
    Tape tape;
    Var v = Binder{&store, &tape}(w);
    tape.backward(sum(mul(v, v)));
  }
  for (int64_t i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(store.grad(w).at(i), 4.0f * store.value(w).at(i)) << i;
  // A tape leaf used twice: d sum(x + x) = 2.
  Tape tape;
  Var l = tape.leaf(x);
  tape.backward(sum(add(l, l)));
  for (int64_t i = 0; i < x.numel(); ++i) EXPECT_EQ(tape.grad(l.id).at(i), 2.0f);
}

TEST(Tape, ClearFreesSavedTensors) {
  const std::size_t live0 = pool_stats().live_bytes;
  Tape tape;
  {
    Var x = tape.leaf(Tensor::full(Shape{256, 256}, 0.25f));
    Var y = sigmoid(tanh(relu(x)));  // each saves its output
    sum(y);
  }
  EXPECT_GE(pool_stats().live_bytes, live0 + 3 * 256 * 256 * sizeof(float));
  EXPECT_GT(tape.size(), 0u);
  tape.clear();
  EXPECT_EQ(tape.size(), 0u);
  EXPECT_EQ(pool_stats().live_bytes, live0);
}

TEST(Allocator, SteadyStateReusesBlocks) {
  ParamStore store;
  const Mlp mlp(store, "mlp", {16, 64, 64, 5}, false);
  Rng rng(2);
  mlp.init(store, rng);
  const Tensor x = randn(Shape{200, 16}, rng);
  std::vector<int32_t> targets(200);
  for (int32_t& t : targets) t = static_cast<int32_t>(rng.below(5));
  std::vector<std::size_t> fresh;
  for (int it = 0; it < 3; ++it) {
    store.zero_grad();
    Tape tape;
    Var loss = cross_entropy(mlp(Binder{&store, &tape}, Var(x)), targets);
    tape.backward(loss);
    tape.clear();
    fresh.push_back(pool_stats().fresh_allocs);
  }
  EXPECT_EQ(fresh[1], fresh[0]) << "the second iteration took fresh blocks";
  EXPECT_EQ(fresh[2], fresh[0]) << "the third iteration took fresh blocks";
}

// --- optimizers ---

// A 2-parameter store: a [2], b [1].
struct TwoParams {
  ParamStore store;
  int a, b;
  TwoParams() {
    a = store.add("a", Shape{2});
    b = store.add("b", Shape{1});
    store.value(a).copy_from(Tensor::from({1.0f, -2.0f}, Shape{2}));
    store.value(b).copy_from(Tensor::from({0.5f}, Shape{1}));
  }
  void set_grads(float g0, float g1, float g2) {
    store.grad(a).copy_from(Tensor::from({g0, g1}, Shape{2}));
    store.grad(b).copy_from(Tensor::from({g2}, Shape{1}));
  }
  std::vector<float> values() { return {store.value(a).at(0), store.value(a).at(1), store.value(b).at(0)}; }
};

TEST(Optim, SgdMomentumClosedForm) {
  // Constant g, momentum m: v1 = g, v2 = (1 + m) g, v3 = (1 + m + m^2) g, so
  // p3 = p0 - lr g (3 + 2 m + m^2).
  TwoParams P;
  const float lr = 0.1f, m = 0.9f;
  Sgd sgd(P.store, SgdOptions{lr, m, 0.0f});
  const double g[3] = {0.5, -1.0, 2.0}, p0[3] = {1.0, -2.0, 0.5};
  for (int s = 0; s < 3; ++s) {
    P.set_grads(0.5f, -1.0f, 2.0f);
    sgd.step();
  }
  const std::vector<float> p = P.values();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], p0[i] - lr * g[i] * (3 + 2 * m + m * m), 1e-6) << i;
  EXPECT_EQ(sgd.steps(), 3);
}

TEST(Optim, SgdWeightDecayFollowsPyTorch) {
  // Changing gradients and weight decay, against torch.optim.SGD's rule in
  // double: d = g + wd p; buf = d (first step) or m buf + d; p -= lr buf.
  TwoParams P;
  const double lr = 0.05, m = 0.8, wd = 0.1;
  Sgd sgd(P.store, SgdOptions{static_cast<float>(lr), static_cast<float>(m), static_cast<float>(wd)});
  double p[3] = {1.0, -2.0, 0.5}, buf[3] = {0, 0, 0};
  const float grads[3][3] = {{0.5f, -1.0f, 2.0f}, {-0.25f, 0.75f, 1.0f}, {1.5f, 0.1f, -3.0f}};
  for (int s = 0; s < 3; ++s) {
    P.set_grads(grads[s][0], grads[s][1], grads[s][2]);
    sgd.step();
    for (int i = 0; i < 3; ++i) {
      const double d = grads[s][i] + wd * p[i];
      buf[i] = s == 0 ? d : m * buf[i] + d;
      p[i] -= lr * buf[i];
    }
  }
  const std::vector<float> got = P.values();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], p[i], 1e-6) << i;
}

TEST(Optim, AdamClosedForm) {
  // Constant g: m_t = (1 - b1^t) g and v_t = (1 - b2^t) g^2, so the
  // bias-corrected step is lr g / (|g| + eps) every time:
  //   p3 = p0 - 3 lr g / (|g| + eps).
  TwoParams P;
  const float lr = 0.01f;
  Adam adam(P.store, AdamOptions{lr, 0.9f, 0.999f, 1e-8f, 0.0f});
  const double g[3] = {0.5, -1.0, 2.0}, p0[3] = {1.0, -2.0, 0.5};
  for (int s = 0; s < 3; ++s) {
    P.set_grads(0.5f, -1.0f, 2.0f);
    adam.step();
  }
  const std::vector<float> p = P.values();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], p0[i] - 3 * lr * g[i] / (std::abs(g[i]) + 1e-8), 1e-6) << i;
  EXPECT_EQ(adam.steps(), 3);
}

TEST(Optim, AdamWeightDecayFollowsPyTorch) {
  // torch.optim.Adam in double: d = g + wd p; m = b1 m + (1 - b1) d;
  // v = b2 v + (1 - b2) d^2; p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
  TwoParams P;
  const double lr = 0.02, b1 = 0.8, b2 = 0.99, eps = 1e-6, wd = 0.05;
  Adam adam(P.store, AdamOptions{static_cast<float>(lr), static_cast<float>(b1), static_cast<float>(b2),
                                 static_cast<float>(eps), static_cast<float>(wd)});
  double p[3] = {1.0, -2.0, 0.5}, m[3] = {0, 0, 0}, v[3] = {0, 0, 0};
  const float grads[3][3] = {{0.5f, -1.0f, 2.0f}, {-0.25f, 0.75f, 1.0f}, {1.5f, 0.1f, -3.0f}};
  for (int s = 0; s < 3; ++s) {
    P.set_grads(grads[s][0], grads[s][1], grads[s][2]);
    adam.step();
    const int t = s + 1;
    for (int i = 0; i < 3; ++i) {
      const double d = grads[s][i] + wd * p[i];
      m[i] = b1 * m[i] + (1 - b1) * d;
      v[i] = b2 * v[i] + (1 - b2) * d * d;
      p[i] -= lr / (1 - std::pow(b1, t)) * m[i] / (std::sqrt(v[i]) / std::sqrt(1 - std::pow(b2, t)) + eps);
    }
  }
  const std::vector<float> got = P.values();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], p[i], 1e-6) << i;
}

TEST(Optim, AdamWeightAverageIsTheWarmedUpEmaOfTheSteps) {
  // Plain Adam gives the parameter sequence p_1..p_t; the average starts at
  // p_0 and follows a = d a + (1 - d) p_t with d = min(ema, t / (9 + t)),
  // t = 1, 2, ... (TensorFlow's num_updates warm-up). Checked in double
  // against the sequence of a second Adam without averaging.
  TwoParams P, Q;
  const float ema = 0.2f;  // below the warm-up from the third step on
  Adam averaged(P.store, AdamOptions{.lr = 0.05f, .ema = ema});
  Adam plain(Q.store, AdamOptions{.lr = 0.05f});
  ASSERT_TRUE(averaged.averaging());
  ASSERT_FALSE(plain.averaging());
  const std::vector<float> p0 = P.values();
  std::vector<double> a(p0.begin(), p0.end());
  const float grads[4][3] = {{0.5f, -1.0f, 2.0f}, {-0.25f, 0.75f, 1.0f}, {1.5f, 0.1f, -3.0f}, {0.2f, 0.2f, 0.2f}};
  for (int s = 0; s < 4; ++s) {
    P.set_grads(grads[s][0], grads[s][1], grads[s][2]);
    Q.set_grads(grads[s][0], grads[s][1], grads[s][2]);
    averaged.step();
    plain.step();
    const double d = std::min<double>(ema, (1.0 + s) / (10.0 + s));
    const std::vector<float> q = Q.values();
    for (int i = 0; i < 3; ++i) a[i] = d * a[i] + (1 - d) * q[i];
  }
  // Averaging does not change the steps themselves.
  EXPECT_EQ(P.values(), Q.values());
  // The average has the store's flat layout (parameters at their offsets).
  const int64_t at[3] = {P.store.entry(P.a).offset, P.store.entry(P.a).offset + 1, P.store.entry(P.b).offset};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(averaged.average().at(at[i]), a[i], 1e-6) << i;
  EXPECT_NE(averaged.average().at(at[0]), P.values()[0]);
  // The average is optimizer state: a checkpoint carries it.
  const std::vector<NamedTensor> st = averaged.state();
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[2].name, "weight_average");
  EXPECT_EQ(plain.state().size(), 2u);
  EXPECT_THROW(Adam(P.store, AdamOptions{.ema = 1.0f}), std::invalid_argument);
}

TEST(Optim, ExponentialLr) {
  EXPECT_EQ(exponential_lr(0.1f, 0.95f, 0), 0.1f);
  EXPECT_NEAR(exponential_lr(0.1f, 0.95f, 1), 0.095, 1e-8);
  EXPECT_NEAR(exponential_lr(0.1f, 0.95f, 10), 0.1 * std::pow(0.95, 10), 1e-7);
}

TEST(Optim, ClipGradNorm) {
  TwoParams P;
  P.set_grads(3.0f, 4.0f, 12.0f);  // norm 13
  EXPECT_NEAR(clip_grad_norm(P.store, 20.0f), 13.0f, 1e-5);
  EXPECT_EQ(P.store.grad(P.a).at(0), 3.0f);  // below the limit: untouched
  EXPECT_NEAR(clip_grad_norm(P.store, 6.5f), 13.0f, 1e-5);
  EXPECT_NEAR(P.store.grad(P.a).at(0), 1.5f, 1e-6);
  EXPECT_NEAR(P.store.grad(P.a).at(1), 2.0f, 1e-6);
  EXPECT_NEAR(P.store.grad(P.b).at(0), 6.0f, 1e-6);
  P.set_grads(0.0f, 0.0f, 0.0f);
  EXPECT_EQ(clip_grad_norm(P.store, 1.0f), 0.0f);
  EXPECT_EQ(P.store.grad(P.b).at(0), 0.0f);
}

// --- determinism ---

// Five steps of a small model with dropout, an LSTM, clipping and Adam, all
// from one seed; returns the final parameters.
Tensor train_steps(uint64_t seed) {
  ParamStore store;
  const Mlp mlp(store, "mlp", {6, 32, 32}, true);
  const Lstm lstm(store, "lstm", 32, 16, 2);
  const Linear head(store, "head", 16, 4);
  Rng rng(seed);
  mlp.init(store, rng);
  lstm.init(store, rng);
  head.init(store, rng);
  Adam adam(store, AdamOptions{});
  const int64_t T = 3, B = 40;
  for (int step = 0; step < 5; ++step) {
    const Tensor x = randn(Shape{T, B, 6}, rng);
    std::vector<int32_t> targets(T * B);
    for (int32_t& t : targets) t = static_cast<int32_t>(rng.below(4));
    store.zero_grad();
    Tape tape;
    const Binder p{&store, &tape};
    Lstm::State state = lstm.zero_state(B);
    Var h = dropout(mlp(p, Var(x)), 0.2f, true, rng);
    Var logits = head(p, reshape(lstm(p, h, state), Shape{T * B, 16}));
    tape.backward(cross_entropy(logits, targets));
    clip_grad_norm(store, 1.0f);
    adam.step();
  }
  return store.flat_values().clone();
}

TEST(Determinism, SameSeedGivesBitIdenticalParameters) {
  const Tensor a = train_steps(42), b = train_steps(42), c = train_steps(43);
  ASSERT_EQ(a.numel(), b.numel());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.numel() * sizeof(float)), 0);
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.numel() * sizeof(float)), 0);
}

}  // namespace
