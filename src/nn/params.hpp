#pragma once
// ParamStore: every parameter of a model in one contiguous buffer, and every
// gradient in another, so the optimizer is one loop over floats and a
// checkpoint is one write. Parameters are named like a tree ("point_mlp/0/weight")
// and addressed by index.
#include <cstdint>
#include <string>
#include <vector>

#include "nn/tensor.hpp"

namespace roctomap::nn {

class ParamStore {
 public:
  struct Entry {
    std::string name;
    Shape shape;
    int64_t offset = 0;  // in floats, into the flat buffers
  };

  // Registers a parameter (zero-initialised). Only before the first access to
  // any value or gradient: the buffers are laid out then.
  int add(const std::string& name, const Shape& shape);

  int size() const { return static_cast<int>(entries_.size()); }
  const Entry& entry(int i) const { return entries_.at(i); }
  const std::vector<Entry>& entries() const { return entries_; }
  int find(const std::string& name) const;  // -1 if absent
  int64_t numel() const { return total_; }

  Tensor value(int i);  // views into the flat buffers
  Tensor grad(int i);
  Tensor flat_values();
  Tensor flat_grads();

  void zero_grad();
  // Copies values (not gradients) from a store with the same names and shapes.
  void copy_values_from(ParamStore& other);

 private:
  void layout();
  std::vector<Entry> entries_;
  int64_t total_ = 0;
  Tensor values_;
  Tensor grads_;
};

}  // namespace roctomap::nn
