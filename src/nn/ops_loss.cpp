// Negative log likelihood and cross-entropy (Eq. 5), PyTorch's mean reduction.
#include <cmath>

#include "nn/ops.hpp"
#include "nn/ops_softmax_row.hpp"

namespace roctomap::nn {
namespace {

// Validates the targets and returns per-row weights (0 for ignored rows) and
// their sum.
std::vector<float> row_weights(const char* op, int64_t R, int64_t C, std::span<const int32_t> targets,
                               const NllOptions& opt, double* total) {
  if (static_cast<int64_t>(targets.size()) != R)
    shape_error(op, std::to_string(targets.size()) + " targets for " + std::to_string(R) + " rows");
  if (!opt.class_weights.empty() && static_cast<int64_t>(opt.class_weights.size()) != C)
    shape_error(op, std::to_string(opt.class_weights.size()) + " class weights for " +
                        std::to_string(C) + " classes");
  std::vector<float> w(R, 0.0f);
  *total = 0;
  for (int64_t r = 0; r < R; ++r) {
    const int32_t y = targets[r];
    if (y == opt.ignore_index) continue;
    if (y < 0 || y >= C)
      shape_error(op, "target " + std::to_string(y) + " at row " + std::to_string(r) +
                          " outside [0, " + std::to_string(C) + ")");
    w[r] = opt.class_weights.empty() ? 1.0f : opt.class_weights[y];
    *total += w[r];
  }
  return w;
}

}  // namespace

Var nll_loss(const Var& logp, std::span<const int32_t> targets, const NllOptions& opt) {
  const int64_t R = logp.value.rows(), C = logp.value.cols();
  double total = 0;
  std::vector<float> w = row_weights("nll_loss", R, C, targets, opt, &total);
  double loss = 0;
  for (int64_t r = 0; r < R; ++r)
    if (w[r] != 0.0f) loss -= w[r] * logp.value.data()[r * C + targets[r]];
  Tensor y = Tensor::full(Shape{1}, total > 0 ? static_cast<float>(loss / total) : 0.0f);
  if (!any_recorded({&logp})) return Var(y);
  const int id = logp.id;
  std::vector<int32_t> tg(targets.begin(), targets.end());
  return logp.tape->record(y, [=](Tape& t, const Tensor& g) {
    if (total <= 0) return;
    float* d = t.grad(id).data();
    const float k = static_cast<float>(g.at(0) / total);
    for (int64_t r = 0; r < R; ++r)
      if (w[r] != 0.0f) d[r * C + tg[r]] -= k * w[r];
  });
}

Var cross_entropy(const Var& logits, std::span<const int32_t> targets, const NllOptions& opt) {
  const int64_t R = logits.value.rows(), C = logits.value.cols();
  if (C == 0) shape_error("cross_entropy", "no classes");
  double total = 0;
  std::vector<float> w = row_weights("cross_entropy", R, C, targets, opt, &total);
  // softmax rows are kept for the backward pass: d logits = w (p - onehot) / total
  Tensor p = Tensor::empty(logits.shape());
  double loss = 0;
  for (int64_t r = 0; r < R; ++r) {
    const float* x = logits.value.data() + r * C;
    const auto [mx, z] = softmax_row(x, p.data() + r * C, C);
    if (w[r] != 0.0f) loss -= w[r] * (x[targets[r]] - mx - std::log(z));
  }
  Tensor y = Tensor::full(Shape{1}, total > 0 ? static_cast<float>(loss / total) : 0.0f);
  if (!any_recorded({&logits})) return Var(y);
  const int id = logits.id;
  std::vector<int32_t> tg(targets.begin(), targets.end());
  return logits.tape->record(y, [=](Tape& t, const Tensor& g) {
    if (total <= 0) return;
    float* d = t.grad(id).data();
    const float k = static_cast<float>(g.at(0) / total);
    for (int64_t r = 0; r < R; ++r) {
      if (w[r] == 0.0f) continue;
      const float kw = k * w[r];
      for (int64_t c = 0; c < C; ++c) d[r * C + c] += kw * p.data()[r * C + c];
      d[r * C + tg[r]] -= kw;
    }
  });
}

}  // namespace roctomap::nn
