#pragma once
// Optimizers over a ParamStore's flat buffers: one loop over all floats.
#include <cstdint>
#include <string>
#include <vector>

#include "nn/params.hpp"

namespace roctomap::nn {

// A named tensor of optimizer state, for checkpoints.
struct NamedTensor {
  std::string name;
  Tensor tensor;
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  // Applies the store's current gradients (does not zero them).
  virtual void step() = 0;
  float lr() const { return lr_; }
  void set_lr(float lr) { lr_ = lr; }
  int64_t steps() const { return steps_; }
  void set_steps(int64_t s) { steps_ = s; }
  // The state to checkpoint: views, so loading into them restores the optimizer.
  virtual std::vector<NamedTensor> state() = 0;

 protected:
  explicit Optimizer(ParamStore& store, float lr) : store_(store), lr_(lr) {}
  ParamStore& store_;
  float lr_;
  int64_t steps_ = 0;
};

struct SgdOptions {
  float lr = 0.01f;
  float momentum = 0.0f;
  float weight_decay = 0.0f;
};
// PyTorch's SGD: v = momentum * v + (g + wd * p); p -= lr * v.
class Sgd : public Optimizer {
 public:
  Sgd(ParamStore& store, const SgdOptions& opt);
  void step() override;
  std::vector<NamedTensor> state() override;

 private:
  SgdOptions opt_;
  Tensor velocity_;
};

struct AdamOptions {
  float lr = 0.001f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
  float weight_decay = 0.0f;  // L2 added to the gradient, as torch.optim.Adam
  // > 0: an exponential moving average of the parameters after every step
  // (Keras' use_ema / ema_momentum), with the warm-up of TensorFlow's
  // ExponentialMovingAverage(num_updates): decay_t = min(ema, (1 + t) / (10 + t)),
  // so the first steps do not average towards the initialisation.
  float ema = 0.0f;
};
// PyTorch's Adam (bias-corrected moments), optionally keeping the average.
class Adam : public Optimizer {
 public:
  Adam(ParamStore& store, const AdamOptions& opt);
  void step() override;
  // exp_avg, exp_avg_sq and, with ema, weight_average.
  std::vector<NamedTensor> state() override;
  // The averaged parameters [numel] in the store's flat layout (ema > 0; the
  // initial parameters before the first step).
  Tensor& average() { return average_; }
  bool averaging() const { return opt_.ema > 0.0f; }

 private:
  AdamOptions opt_;
  Tensor m_, v_;
  Tensor average_;
};

// lr(epoch) = lr0 * decay^epoch (the paper: decay 0.95 per epoch).
inline float exponential_lr(float lr0, float decay, int epoch) {
  float lr = lr0;
  for (int e = 0; e < epoch; ++e) lr *= decay;
  return lr;
}

// Scales every gradient so that their global L2 norm is at most max_norm.
// Returns the norm before clipping.
float clip_grad_norm(ParamStore& store, float max_norm);

}  // namespace roctomap::nn
