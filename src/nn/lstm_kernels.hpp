#pragma once
// Raw kernels of the LSTM cell (gate order i, f, g, o as PyTorch), shared by the
// tape ops and by the map's batched inference step.
//   c = sigmoid(f) * c_prev + sigmoid(i) * tanh(g),  h = sigmoid(o) * tanh(c)
#include <cstdint>

namespace roctomap::nn {

// gates [B, 4H] holds pre-activations on entry and the activations
// (sigmoid i, sigmoid f, tanh g, sigmoid o) on return. Writes h, c [B, H] and,
// when not null, tanh_c [B, H] for the backward pass. c_prev may alias c.
void lstm_cell_forward(float* h, float* c, float* tanh_c, float* gates, const float* c_prev,
                       int64_t B, int64_t H);

// From dh and dc (gradients of h and c; dc may be null) to dgates [B, 4H]
// (pre-activation gradients, overwritten) and dc_prev [B, H] (overwritten,
// may be null).
void lstm_cell_backward(float* dgates, float* dc_prev, const float* dh, const float* dc,
                        const float* act, const float* c_prev, const float* tanh_c, int64_t B,
                        int64_t H);

}  // namespace roctomap::nn
