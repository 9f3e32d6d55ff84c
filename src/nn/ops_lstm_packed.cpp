// The LSTM op over a packed batch (PyTorch's PackedSequence layout): only the
// rows still running at a step are stored and computed, so a batch of
// sequences of different lengths costs its observed steps, not B times its
// longest one. Forward and backward side by side; the same equations as
// lstm_layer (ops_lstm.cpp).
#include <algorithm>
#include <cstring>

#include "nn/gemm.hpp"
#include "nn/gemm_packed_rhs.hpp"
#include "nn/lstm_grads.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/ops.hpp"

namespace roctomap::nn {

std::vector<int64_t> packed_offsets(std::span<const int64_t> batch_sizes) {
  std::vector<int64_t> off(batch_sizes.size() + 1, 0);
  for (size_t t = 0; t < batch_sizes.size(); ++t) {
    if (batch_sizes[t] < 0 || (t > 0 && batch_sizes[t] > batch_sizes[t - 1]))
      shape_error("lstm_layer_packed", "batch sizes must be non-negative and non-increasing");
    off[t + 1] = off[t] + batch_sizes[t];
  }
  return off;
}

LstmSequence lstm_layer_packed(const Var& x, std::span<const int64_t> batch_sizes, const LstmState& s0,
                               const Var& W_ih, const Var& W_hh, const Var& b_ih, const Var& b_hh,
                               std::span<const uint8_t> reset) {
  const std::vector<int64_t> off = packed_offsets(batch_sizes);
  const int64_t T = static_cast<int64_t>(batch_sizes.size()), P = off[T];
  if (x.value.ndim() != 2 || x.value.dim(0) != P)
    shape_error("lstm_layer_packed", "input must be [" + std::to_string(P) + ", In] (the sum of the batch sizes), got " +
                                         x.shape().str());
  const int64_t In = x.value.dim(1);
  if (W_hh.value.ndim() != 2) shape_error("lstm_layer_packed", "W_hh " + W_hh.shape().str());
  const int64_t H = W_hh.value.dim(1), H4 = 4 * H;
  if (s0.h.value.ndim() != 2) shape_error("lstm_layer_packed", "h0 " + s0.h.shape().str());
  const int64_t B = s0.h.value.dim(0);
  check_shape("lstm_layer_packed (W_ih)", W_ih.value, Shape{H4, In});
  check_shape("lstm_layer_packed (W_hh)", W_hh.value, Shape{H4, H});
  check_shape("lstm_layer_packed (b_ih)", b_ih.value, Shape{H4});
  check_shape("lstm_layer_packed (b_hh)", b_hh.value, Shape{H4});
  check_shape("lstm_layer_packed (h0)", s0.h.value, Shape{B, H});
  check_shape("lstm_layer_packed (c0)", s0.c.value, Shape{B, H});
  if (T > 0 && batch_sizes[0] > B)
    shape_error("lstm_layer_packed", "batch size " + std::to_string(batch_sizes[0]) + " above the state's " +
                                         std::to_string(B) + " rows");
  if (!reset.empty() && static_cast<int64_t>(reset.size()) != P)
    shape_error("lstm_layer_packed", "reset mask of " + std::to_string(reset.size()) + " for " + std::to_string(P) +
                                         " packed rows");
  const size_t row_bytes = H * sizeof(float);

  // Input projection of every packed row at once: act[P, 4H] = x W_ih^T + b_ih + b_hh.
  Tensor act = Tensor::empty(Shape{P, H4});
  for (int64_t r = 0; r < P; ++r) {
    float* row = act.data() + r * H4;
    for (int64_t k = 0; k < H4; ++k) row[k] = b_ih.value.data()[k] + b_hh.value.data()[k];
  }
  gemm(false, true, P, H4, In, 1.0f, x.value.data(), In, W_ih.value.data(), In, 1.0f, act.data(), H4);

  Tensor out = Tensor::empty(Shape{P, H});     // h after each packed row's step
  Tensor hp_all = Tensor::empty(Shape{P, H});  // h entering the step (after reset)
  Tensor cp_all = Tensor::empty(Shape{P, H});  // c entering the step (after reset)
  Tensor c_all = Tensor::empty(Shape{P, H});
  Tensor tc_all = Tensor::empty(Shape{P, H});
  // W_hh^T packed once for the segment's per-step products (a buffer per
  // thread, reused: the layers run one after the other).
  static thread_local PackedRhs whh_t;
  pack_rhs(whh_t, true, H, H4, W_hh.value.data(), H);
  LstmSequence res;
  res.h_last = s0.h.value.clone();
  res.c_last = s0.c.value.clone();
  for (int64_t t = 0; t < T; ++t) {
    const int64_t n = batch_sizes[t];
    // Step t's rows are the first n rows of step t-1 (or of the state).
    const float* h_prev = t == 0 ? s0.h.value.data() : out.data() + off[t - 1] * H;
    const float* c_prev = t == 0 ? s0.c.value.data() : c_all.data() + off[t - 1] * H;
    float* hp = hp_all.data() + off[t] * H;
    float* cp = cp_all.data() + off[t] * H;
    std::memcpy(hp, h_prev, n * row_bytes);
    std::memcpy(cp, c_prev, n * row_bytes);
    if (!reset.empty())
      for (int64_t b = 0; b < n; ++b)
        if (reset[off[t] + b]) {
          std::memset(hp + b * H, 0, row_bytes);
          std::memset(cp + b * H, 0, row_bytes);
        }
    float* g = act.data() + off[t] * H4;
    gemm_packed_rhs(n, hp, H, whh_t, 1.0f, g, H4);  // g += hp W_hh^T
    lstm_cell_forward(out.data() + off[t] * H, c_all.data() + off[t] * H, tc_all.data() + off[t] * H, g, cp, n, H);
    // Rows [n_{t+1}, n_t) end here: their final state.
    const int64_t n_next = t + 1 < T ? batch_sizes[t + 1] : 0;
    std::memcpy(res.h_last.data() + n_next * H, out.data() + (off[t] + n_next) * H, (n - n_next) * row_bytes);
    std::memcpy(res.c_last.data() + n_next * H, c_all.data() + (off[t] + n_next) * H, (n - n_next) * row_bytes);
  }
  if (!any_recorded({&x, &s0.h, &s0.c, &W_ih, &W_hh, &b_ih, &b_hh})) {
    res.output = Var(out);
    return res;
  }
  Tape* tape = tape_of({&x, &s0.h, &s0.c, &W_ih, &W_hh, &b_ih, &b_hh});
  const Tensor xv = x.value, Wih = W_ih.value, Whh = W_hh.value;
  const LstmGradIds ids{x.id, s0.h.id, s0.c.id, W_ih.id, W_hh.id, b_ih.id, b_hh.id};
  std::vector<int64_t> sizes(batch_sizes.begin(), batch_sizes.end());
  std::vector<uint8_t> resetv(reset.begin(), reset.end());
  res.output = tape->record(out, [=](Tape& tp, const Tensor& gout) {
    Tensor dG = Tensor::empty(Shape{P, H4});
    // Gradients of the state leaving step t, [B, H]: rows that end at step t
    // get none from later steps (the final state is detached), so the rows
    // beyond n_{t+1} stay zero until a row joins going backwards.
    Tensor dh_next = Tensor::zeros(Shape{B, H}), dc_next = Tensor::zeros(Shape{B, H});
    Tensor dh = Tensor::empty(Shape{B, H}), dcp = Tensor::empty(Shape{B, H}), dhp = Tensor::empty(Shape{B, H});
    static thread_local PackedRhs whh;
    pack_rhs(whh, false, H4, H, Whh.data(), H);
    for (int64_t t = T - 1; t >= 0; --t) {
      const int64_t n = sizes[t];
      const float* go = gout.data() + off[t] * H;
      for (int64_t i = 0; i < n * H; ++i) dh.data()[i] = go[i] + dh_next.data()[i];
      float* dg = dG.data() + off[t] * H4;
      lstm_cell_backward(dg, dcp.data(), dh.data(), dc_next.data(), act.data() + off[t] * H4,
                         cp_all.data() + off[t] * H, tc_all.data() + off[t] * H, n, H);
      // dhp[n, H] = dG_t W_hh
      gemm_packed_rhs(n, dg, H4, whh, 0.0f, dhp.data(), H);
      if (!resetv.empty())
        for (int64_t b = 0; b < n; ++b)
          if (resetv[off[t] + b]) {  // the state was zeroed: nothing flows to step t-1
            std::memset(dhp.data() + b * H, 0, row_bytes);
            std::memset(dcp.data() + b * H, 0, row_bytes);
          }
      std::memcpy(dh_next.data(), dhp.data(), n * row_bytes);
      std::memcpy(dc_next.data(), dcp.data(), n * row_bytes);
    }
    accumulate_lstm_grads(tp, ids, dG, xv, hp_all, Wih, dh_next, dc_next);
  });
  return res;
}

}  // namespace roctomap::nn
