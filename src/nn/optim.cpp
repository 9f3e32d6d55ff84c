#include "nn/optim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roctomap::nn {
namespace {
constexpr int64_t kParallelMin = 1 << 16;
}

Sgd::Sgd(ParamStore& store, const SgdOptions& opt)
    : Optimizer(store, opt.lr), opt_(opt), velocity_(Tensor::zeros(Shape{store.numel()})) {}

void Sgd::step() {
  float* p = store_.flat_values().data();
  const float* g = store_.flat_grads().data();
  float* v = velocity_.data();
  const int64_t n = store_.numel();
  const float lr = lr_, mom = opt_.momentum, wd = opt_.weight_decay;
  const bool first = steps_ == 0;
#pragma omp parallel for simd if (n > kParallelMin) schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    const float d = g[i] + wd * p[i];
    // PyTorch starts the momentum buffer at the first gradient.
    v[i] = (mom != 0.0f && !first) ? mom * v[i] + d : d;
    p[i] -= lr * v[i];
  }
  ++steps_;
}

std::vector<NamedTensor> Sgd::state() { return {{"velocity", velocity_}}; }

Adam::Adam(ParamStore& store, const AdamOptions& opt)
    : Optimizer(store, opt.lr),
      opt_(opt),
      m_(Tensor::zeros(Shape{store.numel()})),
      v_(Tensor::zeros(Shape{store.numel()})) {
  if (opt.ema < 0.0f || opt.ema >= 1.0f) throw std::invalid_argument("Adam: ema must be in [0, 1)");
  if (opt.ema > 0.0f) average_ = store.flat_values().clone();
}

void Adam::step() {
  ++steps_;
  float* p = store_.flat_values().data();
  const float* g = store_.flat_grads().data();
  float* m = m_.data();
  float* v = v_.data();
  const int64_t n = store_.numel();
  const float b1 = opt_.beta1, b2 = opt_.beta2, eps = opt_.eps, wd = opt_.weight_decay;
  const double bc1 = 1.0 - std::pow(static_cast<double>(b1), static_cast<double>(steps_));
  const double bc2 = 1.0 - std::pow(static_cast<double>(b2), static_cast<double>(steps_));
  const float step_size = static_cast<float>(lr_ / bc1);
  const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bc2));
#pragma omp parallel for simd if (n > kParallelMin) schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    const float d = g[i] + wd * p[i];
    m[i] = b1 * m[i] + (1.0f - b1) * d;
    v[i] = b2 * v[i] + (1.0f - b2) * d * d;
    p[i] -= step_size * m[i] / (std::sqrt(v[i]) * inv_sqrt_bc2 + eps);
  }
  if (opt_.ema > 0.0f) {
    const float t = static_cast<float>(steps_ - 1);
    const float d = std::min(opt_.ema, (1.0f + t) / (10.0f + t));
    float* a = average_.data();
#pragma omp parallel for simd if (n > kParallelMin) schedule(static)
    for (int64_t i = 0; i < n; ++i) a[i] = d * a[i] + (1.0f - d) * p[i];
  }
}

std::vector<NamedTensor> Adam::state() {
  std::vector<NamedTensor> s{{"exp_avg", m_}, {"exp_avg_sq", v_}};
  if (opt_.ema > 0.0f) s.push_back({"weight_average", average_});
  return s;
}

float clip_grad_norm(ParamStore& store, float max_norm) {
  Tensor g = store.flat_grads();
  const float* gp = g.data();
  const int64_t n = g.numel();
  double sq = 0;  // in double, in a fixed order for every thread count (one thread)
#pragma omp simd reduction(+ : sq)
  for (int64_t i = 0; i < n; ++i) sq += static_cast<double>(gp[i]) * gp[i];
  const double norm = std::sqrt(sq);
  if (norm > max_norm && norm > 0) g.vec() *= static_cast<float>(max_norm / (norm + 1e-6));
  return static_cast<float>(norm);
}

}  // namespace roctomap::nn
