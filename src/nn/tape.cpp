#include "nn/tape.hpp"

#include <stdexcept>

#include "nn/params.hpp"

namespace roctomap::nn {
namespace {
thread_local bool g_grad_enabled = true;
}

NoGrad::NoGrad() : previous_(g_grad_enabled) { g_grad_enabled = false; }
NoGrad::~NoGrad() { g_grad_enabled = previous_; }
bool grad_enabled() { return g_grad_enabled; }

Var Tape::leaf(const Tensor& value) {
  nodes_.push_back(Node{value.shape(), Tensor(), nullptr});
  return Var(value, static_cast<int>(nodes_.size()) - 1, this);
}

Var Tape::param(ParamStore& store, int param) {
  // The node's gradient is a view of the store's gradient buffer, so every
  // accumulation lands there directly.
  nodes_.push_back(Node{store.value(param).shape(), store.grad(param), nullptr});
  return Var(store.value(param), static_cast<int>(nodes_.size()) - 1, this);
}

Var Tape::record(Tensor value, Backward backward) {
  nodes_.push_back(Node{value.shape(), Tensor(), std::move(backward)});
  return Var(std::move(value), static_cast<int>(nodes_.size()) - 1, this);
}

Tensor& Tape::grad(int id) {
  Node& n = nodes_.at(id);
  if (!n.grad.defined()) n.grad = Tensor::zeros(n.shape);
  return n.grad;
}

void Tape::accumulate(int id, Tensor g) {
  Node& n = nodes_.at(id);
  if (g.numel() != n.shape.numel())
    shape_error("Tape::accumulate", "gradient " + g.shape().str() + " for value " + n.shape.str());
  if (!n.grad.defined() && g.unique()) {
    n.grad = g.reshape(n.shape);  // a fresh buffer nobody else holds: adopt it
  } else if (!n.grad.defined()) {
    n.grad = g.reshape(n.shape).clone();
  } else {
    n.grad.vec() += g.vec();
  }
}

void Tape::backward(const Var& loss) {
  if (loss.tape != this || !loss.recorded())
    throw std::invalid_argument("Tape::backward: the loss is not recorded on this tape");
  if (loss.value.numel() != 1)
    throw std::invalid_argument("Tape::backward: the loss must be a scalar, got " + loss.shape().str());
  grad(loss.id).fill(1.0f);
  NoGrad no_grad;  // backward closures never record
  for (int i = loss.id; i >= 0; --i) {
    Node& n = nodes_[i];
    if (n.backward && n.grad.defined()) {
      Tensor g = n.grad;  // the closure may accumulate into other nodes
      n.backward(*this, g);
      // Free what this node saved and its gradient as soon as it has run.
      n.backward = nullptr;
      nodes_[i].grad = Tensor();
    }
  }
}

void Tape::clear() { nodes_.clear(); }

}  // namespace roctomap::nn
