#include "nn/params.hpp"

#include <stdexcept>

namespace roctomap::nn {

int ParamStore::add(const std::string& name, const Shape& shape) {
  if (values_.defined())
    throw std::logic_error("ParamStore::add(" + name + "): the store is already laid out");
  if (find(name) >= 0) throw std::invalid_argument("ParamStore::add: duplicate parameter " + name);
  // Keep each parameter 64-byte aligned inside the flat buffer.
  entries_.push_back(Entry{name, shape, total_});
  total_ += (shape.numel() + 15) / 16 * 16;
  return static_cast<int>(entries_.size()) - 1;
}

int ParamStore::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (entries_[i].name == name) return i;
  return -1;
}

void ParamStore::layout() {
  if (values_.defined()) return;
  values_ = Tensor::zeros(Shape{total_});
  grads_ = Tensor::zeros(Shape{total_});
}

Tensor ParamStore::value(int i) {
  layout();
  const Entry& e = entries_.at(i);
  return values_.rows_view(e.offset, e.offset + e.shape.numel()).reshape(e.shape);
}

Tensor ParamStore::grad(int i) {
  layout();
  const Entry& e = entries_.at(i);
  return grads_.rows_view(e.offset, e.offset + e.shape.numel()).reshape(e.shape);
}

Tensor ParamStore::flat_values() {
  layout();
  return values_;
}

Tensor ParamStore::flat_grads() {
  layout();
  return grads_;
}

void ParamStore::zero_grad() {
  layout();
  grads_.fill(0.0f);
}

void ParamStore::copy_values_from(ParamStore& other) {
  if (other.size() != size()) throw std::invalid_argument("ParamStore::copy_values_from: different parameter count");
  for (int i = 0; i < size(); ++i) {
    if (other.entry(i).name != entry(i).name || other.entry(i).shape != entry(i).shape)
      throw std::invalid_argument("ParamStore::copy_values_from: parameter " + entry(i).name + " differs");
    value(i).copy_from(other.value(i));
  }
}

}  // namespace roctomap::nn
