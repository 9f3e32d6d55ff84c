// The LSTM op (Sec. III-D): a whole layer over a sequence with per-row napping
// and reset (Nap-LSTM). Forward and backward side by side.
#include <cstring>

#include "nn/gemm.hpp"
#include "nn/lstm_grads.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/ops.hpp"

namespace roctomap::nn {

LstmSequence lstm_layer(const Var& x, const LstmState& s0, const Var& W_ih, const Var& W_hh,
                        const Var& b_ih, const Var& b_hh, std::span<const uint8_t> step,
                        std::span<const uint8_t> reset) {
  if (x.value.ndim() != 3) shape_error("lstm_layer", "input must be [T, B, In], got " + x.shape().str());
  const int64_t T = x.value.dim(0), B = x.value.dim(1), In = x.value.dim(2);
  if (W_hh.value.ndim() != 2) shape_error("lstm_layer", "W_hh " + W_hh.shape().str());
  const int64_t H = W_hh.value.dim(1), H4 = 4 * H;
  check_shape("lstm_layer (W_ih)", W_ih.value, Shape{H4, In});
  check_shape("lstm_layer (W_hh)", W_hh.value, Shape{H4, H});
  check_shape("lstm_layer (b_ih)", b_ih.value, Shape{H4});
  check_shape("lstm_layer (b_hh)", b_hh.value, Shape{H4});
  check_shape("lstm_layer (h0)", s0.h.value, Shape{B, H});
  check_shape("lstm_layer (c0)", s0.c.value, Shape{B, H});
  if (!step.empty() && static_cast<int64_t>(step.size()) != T * B)
    shape_error("lstm_layer", "step mask of " + std::to_string(step.size()) + " for T*B = " + std::to_string(T * B));
  if (!reset.empty() && static_cast<int64_t>(reset.size()) != T * B)
    shape_error("lstm_layer", "reset mask of " + std::to_string(reset.size()) + " for T*B = " + std::to_string(T * B));
  auto steps = [&](int64_t t, int64_t b) { return step.empty() || step[t * B + b] != 0; };
  auto resets = [&](int64_t t, int64_t b) { return !reset.empty() && reset[t * B + b] != 0; };

  // Input projection of every step at once: act[T*B, 4H] = x W_ih^T + b_ih + b_hh.
  Tensor act = Tensor::empty(Shape{T, B, H4});
  for (int64_t r = 0; r < T * B; ++r) {
    float* row = act.data() + r * H4;
    for (int64_t k = 0; k < H4; ++k) row[k] = b_ih.value.data()[k] + b_hh.value.data()[k];
  }
  gemm(false, true, T * B, H4, In, 1.0f, x.value.data(), In, W_ih.value.data(), In, 1.0f, act.data(), H4);

  Tensor out = Tensor::empty(Shape{T, B, H});
  Tensor hp_all = Tensor::empty(Shape{T, B, H});  // h entering step t (after reset)
  Tensor cp_all = Tensor::empty(Shape{T, B, H});  // c entering step t (after reset)
  Tensor c_all = Tensor::empty(Shape{T, B, H});
  Tensor tc_all = Tensor::empty(Shape{T, B, H});
  Tensor h_new = Tensor::empty(Shape{B, H});
  const float* h_prev = s0.h.value.data();
  const float* c_prev = s0.c.value.data();
  const size_t row_bytes = H * sizeof(float);
  for (int64_t t = 0; t < T; ++t) {
    float* hp = hp_all.data() + t * B * H;
    float* cp = cp_all.data() + t * B * H;
    for (int64_t b = 0; b < B; ++b) {
      if (resets(t, b)) {
        std::memset(hp + b * H, 0, row_bytes);
        std::memset(cp + b * H, 0, row_bytes);
      } else {
        std::memcpy(hp + b * H, h_prev + b * H, row_bytes);
        std::memcpy(cp + b * H, c_prev + b * H, row_bytes);
      }
    }
    float* g = act.data() + t * B * H4;
    gemm(false, true, B, H4, H, 1.0f, hp, H, W_hh.value.data(), H, 1.0f, g, H4);
    float* ct = c_all.data() + t * B * H;
    float* ht = out.data() + t * B * H;
    lstm_cell_forward(ht, ct, tc_all.data() + t * B * H, g, cp, B, H);
    for (int64_t b = 0; b < B; ++b)
      if (!steps(t, b)) {  // napping: keep the state entering this step
        std::memcpy(ht + b * H, hp + b * H, row_bytes);
        std::memcpy(ct + b * H, cp + b * H, row_bytes);
      }
    h_prev = ht;
    c_prev = ct;
  }
  LstmSequence res;
  res.h_last = T > 0 ? out.rows_view(T - 1, T).reshape(Shape{B, H}).clone() : s0.h.value.clone();
  res.c_last = T > 0 ? c_all.rows_view(T - 1, T).reshape(Shape{B, H}).clone() : s0.c.value.clone();
  if (!any_recorded({&x, &s0.h, &s0.c, &W_ih, &W_hh, &b_ih, &b_hh})) {
    res.output = Var(out);
    return res;
  }
  Tape* tape = tape_of({&x, &s0.h, &s0.c, &W_ih, &W_hh, &b_ih, &b_hh});
  const Tensor xv = x.value, Wih = W_ih.value, Whh = W_hh.value;
  const LstmGradIds ids{x.id, s0.h.id, s0.c.id, W_ih.id, W_hh.id, b_ih.id, b_hh.id};
  std::vector<uint8_t> stepv(step.begin(), step.end()), resetv(reset.begin(), reset.end());
  res.output = tape->record(out, [=](Tape& tp, const Tensor& gout) {
    auto steps_b = [&](int64_t t, int64_t b) { return stepv.empty() || stepv[t * B + b] != 0; };
    auto resets_b = [&](int64_t t, int64_t b) { return !resetv.empty() && resetv[t * B + b] != 0; };
    Tensor dG = Tensor::empty(Shape{T, B, H4});
    Tensor dh_next = Tensor::zeros(Shape{B, H}), dc_next = Tensor::zeros(Shape{B, H});
    Tensor dh = Tensor::empty(Shape{B, H}), dcp = Tensor::empty(Shape{B, H});
    Tensor dhp = Tensor::empty(Shape{B, H});
    for (int64_t t = T - 1; t >= 0; --t) {
      const float* go = gout.data() + t * B * H;
      for (int64_t i = 0; i < B * H; ++i) dh.data()[i] = go[i] + dh_next.data()[i];
      float* dg = dG.data() + t * B * H4;
      lstm_cell_backward(dg, dcp.data(), dh.data(), dc_next.data(), act.data() + t * B * H4,
                         cp_all.data() + t * B * H, tc_all.data() + t * B * H, B, H);
      for (int64_t b = 0; b < B; ++b)
        if (!steps_b(t, b)) {  // a napping row passes its gradient straight through
          std::memset(dg + b * H4, 0, H4 * sizeof(float));
          std::memcpy(dcp.data() + b * H, dc_next.data() + b * H, row_bytes);
        }
      // dhp[B, H] = dG_t W_hh, plus the pass-through of napping rows.
      gemm(false, false, B, H, H4, 1.0f, dg, H4, Whh.data(), H, 0.0f, dhp.data(), H);
      for (int64_t b = 0; b < B; ++b) {
        if (!steps_b(t, b)) std::memcpy(dhp.data() + b * H, dh.data() + b * H, row_bytes);
        if (resets_b(t, b)) {  // the state was zeroed: nothing flows to step t-1
          std::memset(dhp.data() + b * H, 0, row_bytes);
          std::memset(dcp.data() + b * H, 0, row_bytes);
        }
      }
      std::swap(dh_next, dhp);
      dc_next.copy_from(dcp);
    }
    accumulate_lstm_grads(tp, ids, dG, xv, hp_all, Wih, dh_next, dc_next);
  });
  return res;
}

void accumulate_lstm_grads(Tape& tp, const LstmGradIds& ids, const Tensor& dG, const Tensor& x,
                           const Tensor& h_prev, const Tensor& W_ih, const Tensor& dh0, const Tensor& dc0) {
  const int64_t H4 = W_ih.dim(0), In = W_ih.dim(1), H = H4 / 4, R = dG.numel() / H4;
  if (ids.h0 >= 0) tp.accumulate(ids.h0, dh0);
  if (ids.c0 >= 0) tp.accumulate(ids.c0, dc0);
  if (ids.x >= 0) {  // dx[R, In] = dG W_ih
    Tensor dx = Tensor::empty(x.shape());
    gemm(false, false, R, In, H4, 1.0f, dG.data(), H4, W_ih.data(), In, 0.0f, dx.data(), In);
    tp.accumulate(ids.x, std::move(dx));
  }
  if (ids.w_ih >= 0)  // dW_ih += dG^T x
    gemm(true, false, H4, In, R, 1.0f, dG.data(), H4, x.data(), In, 1.0f, tp.grad(ids.w_ih).data(), In);
  if (ids.w_hh >= 0)  // dW_hh += dG^T h_prev
    gemm(true, false, H4, H, R, 1.0f, dG.data(), H4, h_prev.data(), H, 1.0f, tp.grad(ids.w_hh).data(), H);
  if (ids.b_ih >= 0 || ids.b_hh >= 0) {
    const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> g(dG.data(), R, H4);
    const Eigen::VectorXf db = g.colwise().sum().transpose();
    if (ids.b_ih >= 0) tp.grad(ids.b_ih).vec() += db;
    if (ids.b_hh >= 0) tp.grad(ids.b_hh).vec() += db;
  }
}

}  // namespace roctomap::nn
