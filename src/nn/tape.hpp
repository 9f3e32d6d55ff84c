#pragma once
// Reverse-mode autodiff on a tape.
//
// An op computes its output at once and, when any input is recorded and
// recording is on, appends one node to the tape: the closure that turns the
// output's gradient into its inputs' gradients, next to the forward code of the
// same op. `backward(loss)` walks the nodes in reverse. Gradients of parameter
// leaves accumulate (+=) straight into the parameter store's gradient buffer.
//
// Under `NoGrad` (or with inputs that are not on a tape) nothing is recorded
// and nothing is kept: intermediate values are freed as soon as the caller
// drops them.
#include <functional>
#include <vector>

#include "nn/tensor.hpp"

namespace roctomap::nn {

class Tape;
class ParamStore;

// A value in a computation: the tensor, and where it sits on a tape (or -1).
struct Var {
  Tensor value;
  int id = -1;
  Tape* tape = nullptr;

  Var() = default;
  explicit Var(Tensor v) : value(std::move(v)) {}
  Var(Tensor v, int node, Tape* t) : value(std::move(v)), id(node), tape(t) {}
  bool recorded() const { return id >= 0; }
  const Shape& shape() const { return value.shape(); }
};

// Recording is off while a NoGrad is alive (per thread).
class NoGrad {
 public:
  NoGrad();
  ~NoGrad();
  NoGrad(const NoGrad&) = delete;
  NoGrad& operator=(const NoGrad&) = delete;

 private:
  bool previous_;
};
bool grad_enabled();

class Tape {
 public:
  using Backward = std::function<void(Tape&, const Tensor& grad_out)>;

  // A leaf whose gradient is kept on the tape (inputs under test, say).
  Var leaf(const Tensor& value);
  // A leaf whose gradient accumulates into the store's gradient of `param`.
  Var param(ParamStore& store, int param);

  // Appends a node for an op output; `backward` receives the output gradient.
  Var record(Tensor value, Backward backward);

  // Seeds d(loss)/d(loss) = 1 (loss must have one element) and runs every node.
  void backward(const Var& loss);

  // The gradient of a node, allocated as zeros on first use.
  Tensor& grad(int id);
  bool has_grad(int id) const { return nodes_[id].grad.defined(); }
  // Adds `g` into the gradient of `id` (adopts the buffer if there was none).
  void accumulate(int id, Tensor g);

  // Drops every node, saved tensor and gradient (parameter gradients stay in
  // their store).
  void clear();
  std::size_t size() const { return nodes_.size(); }

 private:
  struct Node {
    Shape shape;
    Tensor grad;
    Backward backward;
  };
  std::vector<Node> nodes_;
};

// Helpers for op implementations: whether an op with these inputs records,
// and on which tape.
inline bool any_recorded(std::initializer_list<const Var*> vars) {
  if (!grad_enabled()) return false;
  for (const Var* v : vars)
    if (v->recorded()) return true;
  return false;
}
inline Tape* tape_of(std::initializer_list<const Var*> vars) {
  for (const Var* v : vars)
    if (v->recorded()) return v->tape;
  return nullptr;
}

}  // namespace roctomap::nn
