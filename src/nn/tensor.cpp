#include "nn/tensor.hpp"

#include <algorithm>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "nn/allocator.hpp"

namespace roctomap::nn {

Shape::Shape(std::initializer_list<int64_t> dims) : Shape(std::vector<int64_t>(dims)) {}

Shape::Shape(const std::vector<int64_t>& dims) {
  if (dims.size() > kMaxDims) shape_error("Shape", "more than 4 dimensions");
  ndim_ = static_cast<int>(dims.size());
  for (int i = 0; i < ndim_; ++i) {
    if (dims[i] < 0) shape_error("Shape", "negative dimension");
    dims_[i] = dims[i];
  }
}

int64_t Shape::numel() const {
  int64_t n = 1;
  for (int i = 0; i < ndim_; ++i) n *= dims_[i];
  return n;
}

int64_t Shape::rows() const {
  int64_t n = 1;
  for (int i = 0; i + 1 < ndim_; ++i) n *= dims_[i];
  return n;
}

int64_t Shape::cols() const { return ndim_ == 0 ? 1 : dims_[ndim_ - 1]; }

bool Shape::operator==(const Shape& o) const {
  if (ndim_ != o.ndim_) return false;
  for (int i = 0; i < ndim_; ++i)
    if (dims_[i] != o.dims_[i]) return false;
  return true;
}

std::string Shape::str() const {
  std::ostringstream s;
  s << '[';
  for (int i = 0; i < ndim_; ++i) s << (i ? ", " : "") << dims_[i];
  s << ']';
  return s.str();
}

Storage::Storage(int64_t numel) {
  data = static_cast<float*>(pool_alloc(static_cast<std::size_t>(numel) * sizeof(float), &bytes));
}

Storage::~Storage() { pool_free(data, bytes); }

Tensor Tensor::empty(const Shape& shape) {
  Tensor t;
  t.storage_ = std::make_shared<Storage>(shape.numel());
  t.shape_ = shape;
  return t;
}

Tensor Tensor::zeros(const Shape& shape) { return full(shape, 0.0f); }

Tensor Tensor::full(const Shape& shape, float value) {
  Tensor t = empty(shape);
  t.fill(value);
  return t;
}

Tensor Tensor::from(const std::vector<float>& values, const Shape& shape) {
  if (static_cast<int64_t>(values.size()) != shape.numel())
    shape_error("Tensor::from", std::to_string(values.size()) + " values for shape " + shape.str());
  Tensor t = empty(shape);
  std::copy(values.begin(), values.end(), t.data());
  return t;
}

Tensor Tensor::reshape(const Shape& shape) const {
  if (shape.numel() != numel())
    shape_error("reshape", "cannot view " + shape_.str() + " as " + shape.str());
  Tensor t = *this;
  t.shape_ = shape;
  return t;
}

Tensor Tensor::rows_view(int64_t begin, int64_t end) const {
  if (ndim() == 0 || begin < 0 || end < begin || end > dim(0))
    shape_error("rows_view", "range [" + std::to_string(begin) + ", " + std::to_string(end) +
                                 ") of " + shape_.str());
  std::vector<int64_t> dims = shape_.vec();
  const int64_t stride = dims[0] == 0 ? 0 : numel() / dims[0];
  dims[0] = end - begin;
  Tensor t = *this;
  t.offset_ = offset_ + begin * stride;
  t.shape_ = Shape(dims);
  return t;
}

Tensor Tensor::clone() const {
  Tensor t = empty(shape_);
  if (numel() > 0) std::memcpy(t.data(), data(), numel() * sizeof(float));
  return t;
}

void Tensor::fill(float value) { std::fill_n(data(), numel(), value); }

void Tensor::copy_from(const Tensor& src) {
  if (src.numel() != numel())
    shape_error("copy_from", "copy " + src.shape_.str() + " into " + shape_.str());
  if (numel() > 0) std::memmove(data(), src.data(), numel() * sizeof(float));
}

std::vector<float> Tensor::to_vector() const { return {data(), data() + numel()}; }

void check_shape(const char* op, const Tensor& t, const Shape& want) {
  if (t.shape() != want) shape_error(op, "expected shape " + want.str() + ", got " + t.shape().str());
}

void shape_error(const char* op, const std::string& what) {
  throw std::invalid_argument(std::string(op) + ": " + what);
}

}  // namespace roctomap::nn
