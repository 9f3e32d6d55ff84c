#pragma once
// The end of an LSTM layer's backward pass, shared by the padded layer
// (ops_lstm.cpp) and the packed one (ops_lstm_packed.cpp): from the gate
// gradients of every step to the gradients of the initial state, the input and
// the weights. Rows are the layer's steps laid end to end (T*B padded, P packed).
#include <cstdint>

#include "nn/tape.hpp"
#include "nn/tensor.hpp"

namespace roctomap::nn {

// Tape ids of the layer's inputs (< 0: no gradient wanted).
struct LstmGradIds {
  int x = -1, h0 = -1, c0 = -1, w_ih = -1, w_hh = -1, b_ih = -1, b_hh = -1;
};

// dG [R, 4H] the pre-activation gate gradients; x [R, In] the input; h_prev
// [R, H] the hidden state entering each step; W_ih [4H, In]; dh0 / dc0 [B, H]
// the gradients reaching the initial state.
void accumulate_lstm_grads(Tape& tp, const LstmGradIds& ids, const Tensor& dG, const Tensor& x,
                           const Tensor& h_prev, const Tensor& W_ih, const Tensor& dh0, const Tensor& dc0);

}  // namespace roctomap::nn
