// Truncated BPTT: running a sequence in segments with the carried state gives
// the same outputs as one pass, and no gradient crosses a segment boundary.
#include <gtest/gtest.h>

#include "nn/models/fusion_lstm.hpp"

using namespace roctomap::nn;

namespace {
Tensor random_tensor(const Shape& s, Rng& rng) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = rng.uniform(-1, 1);
  return t;
}
}  // namespace

TEST(TruncatedBptt, SegmentsWithCarriedStateEqualOnePass) {
  const int64_t T = 12, B = 5;
  ParamStore store;
  FusionLstm model(store, FusionLstmConfig{.input = 16, .hidden = 8, .num_layers = 2, .num_classes = 4});
  Rng rng(1);
  model.init(rng);
  const Tensor x = random_tensor(Shape{T, B, 16}, rng);
  // Some rows nap at some steps, one resets, as in the map's sequences.
  std::vector<uint8_t> step(T * B, 1), reset(T * B, 0);
  for (int64_t t = 0; t < T; ++t) step[t * B + (t % B)] = 0;
  reset[7 * B + 2] = 1;

  Lstm::State whole = model.lstm().zero_state(B);
  const Tensor full = model.forward(nullptr, x, whole, step, reset).value;  // [T*B, 4]

  Lstm::State carried = model.lstm().zero_state(B);
  std::vector<float> pieces;
  for (int64_t t0 = 0; t0 < T; t0 += 5) {
    const int64_t t1 = std::min(T, t0 + 5);
    const Tensor seg = x.rows_view(t0, t1).clone();
    std::span<const uint8_t> st(step.data() + t0 * B, (t1 - t0) * B), rs(reset.data() + t0 * B, (t1 - t0) * B);
    const std::vector<float> out = model.forward(nullptr, seg, carried, st, rs).value.to_vector();
    pieces.insert(pieces.end(), out.begin(), out.end());
  }
  const std::vector<float> ref = full.to_vector();
  ASSERT_EQ(pieces.size(), ref.size());
  for (size_t i = 0; i < ref.size(); ++i) EXPECT_NEAR(pieces[i], ref[i], 1e-6f) << "output " << i;
  for (size_t l = 0; l < whole.h.size(); ++l)
    for (int64_t i = 0; i < whole.h[l].numel(); ++i) {
      EXPECT_NEAR(carried.h[l].at(i), whole.h[l].at(i), 1e-6f);
      EXPECT_NEAR(carried.c[l].at(i), whole.c[l].at(i), 1e-6f);
    }
}

TEST(TruncatedBptt, NoGradientFlowsIntoThePreviousSegment) {
  // The loss of segment 2 depends on segment 1's input only through the
  // carried state, which is detached: segment 1's input gets no gradient.
  ParamStore store;
  FusionLstm model(store, FusionLstmConfig{.input = 6, .hidden = 4, .num_layers = 2, .num_classes = 3});
  Rng rng(2);
  model.init(rng);
  Tape tape;
  Var x1 = tape.leaf(random_tensor(Shape{3, 2, 6}, rng));
  Lstm::State s = model.lstm().zero_state(2);
  Binder p{&store, &tape};
  model.lstm()(p, x1, s);  // segment 1: its outputs are not used in the loss
  Var x2 = tape.leaf(random_tensor(Shape{3, 2, 6}, rng));
  Var logits = model.forward(&tape, x2.value, s);
  std::vector<int32_t> targets(6, 1);
  tape.backward(cross_entropy(logits, targets));
  EXPECT_FALSE(tape.has_grad(x1.id)) << "gradient crossed the segment boundary";
  // And the parameters did receive gradient from segment 2.
  EXPECT_GT(store.flat_grads().vec().cwiseAbs().sum(), 0.0f);
}
