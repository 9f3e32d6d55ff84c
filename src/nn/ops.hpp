#pragma once
// The differentiable ops of the engine. Each op computes its output at once and,
// when an input is recorded on a tape, records its backward rule (see tape.hpp).
// Every op here has a row in tests/nn/test_gradcheck.cpp.
//
// Shapes: "[N, C]" means a tensor whose leading dimensions flatten to N rows
// of C columns (Tensor::rows / Tensor::cols).
#include <cstdint>
#include <span>
#include <vector>

#include "nn/rng.hpp"
#include "nn/tape.hpp"

namespace roctomap::nn {

enum class Activation { None, Relu };

// --- ops_linear.cpp ---
// y[N, Out] = act(x[N, In] W[Out, In]^T + b[Out]); b may be an empty Var.
Var linear(const Var& x, const Var& W, const Var& b, Activation act = Activation::None);
// c[N, M] = a[N, K] b[K, M]
Var matmul(const Var& a, const Var& b);

// --- ops_elementwise.cpp ---
// a + b and a * b: same shape, or b a row vector [C] broadcast over the rows of a [N, C].
Var add(const Var& a, const Var& b);
Var sub(const Var& a, const Var& b);
Var mul(const Var& a, const Var& b);
Var scale(const Var& x, float s);
Var relu(const Var& x);
Var sigmoid(const Var& x);
Var tanh(const Var& x);
// Inverted dropout: zeroes with probability p and scales the rest by 1/(1-p);
// the identity when !training or p == 0.
Var dropout(const Var& x, float p, bool training, Rng& rng);

// --- ops_shape.cpp ---
Var reshape(const Var& x, const Shape& shape);
Var concat(const std::vector<Var>& xs, int axis);
Var slice(const Var& x, int axis, int64_t begin, int64_t end);
std::vector<Var> split(const Var& x, int axis, const std::vector<int64_t>& sizes);

// --- ops_reduce.cpp ---
Var sum(const Var& x);                 // scalar [1]
Var mean(const Var& x);                // scalar [1]
Var sum(const Var& x, int axis);       // the axis removed
Var mean(const Var& x, int axis);
Var softmax(const Var& x);             // over the last dimension
Var log_softmax(const Var& x);         // over the last dimension

// --- ops_loss.cpp ---
struct NllOptions {
  int ignore_index = -100;             // targets equal to this are skipped
  std::vector<float> class_weights;    // empty: all ones
};
// PyTorch's mean reduction: sum_i w[t_i] * -logp[i, t_i] / sum_i w[t_i] over the
// rows that are not ignored; 0 (with zero gradient) when every row is ignored.
Var nll_loss(const Var& logp, std::span<const int32_t> targets, const NllOptions& opt = {});
// nll_loss(log_softmax(logits)) fused.
Var cross_entropy(const Var& logits, std::span<const int32_t> targets, const NllOptions& opt = {});

// --- ops_segment.cpp ---
// Objectness pooling: y[s, c] = max over rows r with segment[r] == s of x[r, c].
// Empty segments give 0 and pass no gradient. Ties go to the lowest row index,
// which alone receives the gradient. Rows with a negative segment are skipped.
Var segment_max(const Var& x, std::span<const int32_t> segment, int64_t num_segments);

// --- ops_lstm.cpp ---
// An LSTM state: h, c [B, H].
struct LstmState {
  Var h;  // [B, H]
  Var c;  // [B, H]
};

// One LSTM layer over a whole sequence, as one op (the input projection of all
// steps is one matrix product, forward and backward). Gates in PyTorch's order
// (i, f, g, o): gates[B, 4H] = x_t W_ih^T + b_ih + h W_hh^T + b_hh,
//   c' = sigmoid(f) * c + sigmoid(i) * tanh(g),  h' = sigmoid(o) * tanh(c').
//   x [T, B, In]; s0.h, s0.c [B, H] (may be unrecorded constants); W_ih [4H, In];
//   W_hh [4H, H]; b_ih, b_hh [4H].
//   step [T*B] (empty: all 1): 1 = row b is observed at t and steps; 0 = it
//     naps: state and output keep their previous values (Nap-LSTM).
//   reset [T*B] (empty: all 0): 1 = row b's state is zeroed before step t.
// output [T, B, H] is h_t for every t (a napping row repeats its last h). The
// final state is returned detached: truncated BPTT carries it into the next
// segment without a gradient.
struct LstmSequence {
  Var output;
  Tensor h_last;  // [B, H]
  Tensor c_last;  // [B, H]
};
LstmSequence lstm_layer(const Var& x, const LstmState& s0, const Var& W_ih, const Var& W_hh,
                        const Var& b_ih, const Var& b_hh, std::span<const uint8_t> step = {},
                        std::span<const uint8_t> reset = {});

// --- ops_lstm_packed.cpp ---
// lstm_layer over a packed batch (PyTorch's PackedSequence): step t runs the
// first n_t = batch_sizes[t] rows of the batch (non-increasing in t), stored
// one step after the other: x [P, In] with P = sum n_t, step t's rows at
// [offset_t, offset_t + n_t) (packed_offsets). Rows past their end are not
// stored (in lstm_layer they would be napping padding). s0 [B, H] with
// B >= n_0; reset [P] (empty: all 0). output [P, H]; h_last, c_last [B, H]
// hold each row's state after its last step (s0's row for a row that never
// steps), detached.
LstmSequence lstm_layer_packed(const Var& x, std::span<const int64_t> batch_sizes, const LstmState& s0,
                               const Var& W_ih, const Var& W_hh, const Var& b_ih, const Var& b_hh,
                               std::span<const uint8_t> reset = {});
// [T + 1] offsets of each step's rows in a packed batch (the last is P).
std::vector<int64_t> packed_offsets(std::span<const int64_t> batch_sizes);

}  // namespace roctomap::nn
