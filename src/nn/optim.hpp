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
};
// PyTorch's Adam (bias-corrected moments).
class Adam : public Optimizer {
 public:
  Adam(ParamStore& store, const AdamOptions& opt);
  void step() override;
  std::vector<NamedTensor> state() override;

 private:
  AdamOptions opt_;
  Tensor m_, v_;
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
