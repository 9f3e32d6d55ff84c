// The packed LSTM (lstm_layer_packed, FusionLstm::forward_packed) against the
// padded one it replaces in training: rows past their end nap in the padded
// batch and are absent from the packed one. Outputs, final states, the loss
// and every gradient agree up to float rounding.
#include <gtest/gtest.h>

#include <stdexcept>

#include "nn/models/fusion_lstm.hpp"
#include "nn/ops.hpp"
#include "random_tensor.hpp"

using namespace roctomap::nn;
using roctomap::nn::testing::randn;

namespace {

constexpr float kTol = 2e-5f;

struct Case {
  int64_t T = 7, In = 6;
  std::vector<int64_t> remaining{7, 5, 5, 2, 1, 0};  // per row, non-increasing; the last never steps
  int64_t B() const { return static_cast<int64_t>(remaining.size()); }
};

}  // namespace

TEST(LstmPacked, OffsetsAndBadBatchSizes) {
  EXPECT_EQ(packed_offsets(std::vector<int64_t>{3, 3, 1}), (std::vector<int64_t>{0, 3, 6, 7}));
  EXPECT_THROW(packed_offsets(std::vector<int64_t>{2, 3}), std::invalid_argument);
  EXPECT_THROW(packed_offsets(std::vector<int64_t>{2, -1}), std::invalid_argument);
}

TEST(LstmPacked, SameOutputsStatesAndGradientsAsPaddedNappingRows) {
  const Case k;
  const int64_t T = k.T, B = k.B(), In = k.In;
  ParamStore store;
  FusionLstm model(store, FusionLstmConfig{.input = In, .hidden = 8, .num_layers = 2, .num_classes = 4});
  Rng rng(3);
  model.init(rng);
  Lstm::State s0 = model.lstm().zero_state(B);
  for (auto* v : {&s0.h, &s0.c})
    for (Tensor& t : *v) t = randn(t.shape(), rng, 0.5f);

  // The padded batch: rows past their end nap (step 0), no target, x 0.
  Tensor xpad = Tensor::zeros(Shape{T, B, In});
  std::vector<uint8_t> step(T * B, 0), reset(T * B, 0);
  std::vector<int32_t> ypad(T * B, -100);
  std::vector<int64_t> sizes(T, 0);
  for (int64_t t = 0; t < T; ++t)
    for (int64_t b = 0; b < B; ++b)
      if (t < k.remaining[b]) {
        ++sizes[t];
        step[t * B + b] = 1;
        ypad[t * B + b] = static_cast<int32_t>(rng.below(4));
        for (int64_t i = 0; i < In; ++i) xpad.at((t * B + b) * In + i) = rng.uniform(-1.0f, 1.0f);
      }
  reset[3 * B + 0] = 1;  // row 0 resets at t = 3, row 2 at t = 1
  reset[1 * B + 2] = 1;
  // The packed batch: step t's running rows (a prefix), one step after the other.
  const std::vector<int64_t> off = packed_offsets(sizes);
  const int64_t P = off[T];
  Tensor xpk = Tensor::empty(Shape{P, In});
  std::vector<uint8_t> rpk(P);
  std::vector<int32_t> ypk(P);
  for (int64_t t = 0; t < T; ++t)
    for (int64_t b = 0; b < sizes[t]; ++b) {
      for (int64_t i = 0; i < In; ++i) xpk.at((off[t] + b) * In + i) = xpad.at((t * B + b) * In + i);
      rpk[off[t] + b] = reset[t * B + b];
      ypk[off[t] + b] = ypad[t * B + b];
    }

  auto run = [&](bool packed, Lstm::State& state, std::vector<float>& grads, std::vector<float>& dx) {
    Tape tape;
    store.zero_grad();
    const Var x = tape.leaf(packed ? xpk : xpad);
    Var logits;
    if (packed) {
      logits = model.forward_packed(&tape, x.value, sizes, state, rpk);
    } else {
      logits = model.forward(&tape, x.value, state, step, reset);
    }
    // x as a leaf: the first layer's input gradient through the module.
    const Binder p{&store, &tape};
    Lstm::State s2 = s0;
    const Var h = packed ? model.lstm().packed(p, x, sizes, s2, rpk) : model.lstm()(p, x, s2, step, reset);
    const Var loss = cross_entropy(logits, packed ? ypk : ypad);
    // The padded h of a napping row repeats its state: not part of the probe.
    Tensor mask = Tensor::full(h.shape(), 1.0f);
    if (!packed)
      for (int64_t r = 0; r < T * B; ++r)
        if (!step[r])
          for (int64_t i = 0; i < 8; ++i) mask.at(r * 8 + i) = 0.0f;
    const Var probe = add(loss, scale(sum(mul(h, Var(mask))), 0.01f));
    tape.backward(probe);
    grads = store.flat_grads().to_vector();
    dx = tape.grad(x.id).to_vector();
    return std::make_pair(logits.value.to_vector(), loss.value.at(0));
  };
  Lstm::State spad = s0, spk = s0;
  std::vector<float> gpad, gpk, dxpad, dxpk;
  const auto [lpad, loss_pad] = run(false, spad, gpad, dxpad);
  const auto [lpk, loss_pk] = run(true, spk, gpk, dxpk);

  EXPECT_NEAR(loss_pk, loss_pad, kTol);
  for (int64_t t = 0; t < T; ++t)
    for (int64_t b = 0; b < sizes[t]; ++b) {
      for (int64_t c = 0; c < 4; ++c)
        EXPECT_NEAR(lpk[(off[t] + b) * 4 + c], lpad[(t * B + b) * 4 + c], kTol) << "t " << t << " row " << b;
      for (int64_t i = 0; i < In; ++i)
        EXPECT_NEAR(dxpk[(off[t] + b) * In + i], dxpad[(t * B + b) * In + i], kTol) << "dx t " << t << " row " << b;
    }
  // Every row's state after its last step (row 5 never steps: its s0).
  for (size_t l = 0; l < spad.h.size(); ++l)
    for (int64_t i = 0; i < spad.h[l].numel(); ++i) {
      EXPECT_NEAR(spk.h[l].at(i), spad.h[l].at(i), kTol) << "layer " << l << " h " << i;
      EXPECT_NEAR(spk.c[l].at(i), spad.c[l].at(i), kTol) << "layer " << l << " c " << i;
    }
  for (int64_t i = (B - 1) * 8; i < B * 8; ++i) EXPECT_EQ(spk.h[0].at(i), s0.h[0].at(i));
  ASSERT_EQ(gpk.size(), gpad.size());
  float gmax = 0;
  for (float g : gpad) gmax = std::max(gmax, std::abs(g));
  EXPECT_GT(gmax, 1e-3f);
  for (size_t i = 0; i < gpad.size(); ++i) EXPECT_NEAR(gpk[i], gpad[i], kTol) << "parameter gradient " << i;
}

TEST(LstmPacked, RejectsInconsistentShapes) {
  ParamStore store;
  FusionLstm model(store, FusionLstmConfig{.input = 3, .hidden = 4, .num_layers = 1, .num_classes = 2});
  Rng rng(1);
  model.init(rng);
  Lstm::State s = model.lstm().zero_state(2);
  const std::vector<int64_t> sizes{2, 1};
  EXPECT_THROW(model.forward_packed(nullptr, Tensor::zeros(Shape{4, 3}), sizes, s), std::invalid_argument);
  const std::vector<int64_t> too_many{3};
  EXPECT_THROW(model.forward_packed(nullptr, Tensor::zeros(Shape{3, 3}), too_many, s), std::invalid_argument);
  EXPECT_NO_THROW(model.forward_packed(nullptr, Tensor::zeros(Shape{3, 3}), sizes, s));
}
