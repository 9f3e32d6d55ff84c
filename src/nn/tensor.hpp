#pragma once
// Tensor: float32, contiguous, row-major, up to 4-D, 64-byte aligned storage
// from the caching allocator. A tensor is a cheap handle: copies share storage.
// Views (reshape, a range of leading rows) share storage too; every other
// operation writes a new tensor.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

namespace roctomap::nn {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatMap = Eigen::Map<RowMat, Eigen::Aligned16>;
using ConstMatMap = Eigen::Map<const RowMat, Eigen::Aligned16>;
using MatMapU = Eigen::Map<RowMat>;  // possibly unaligned (row views)
using ConstMatMapU = Eigen::Map<const RowMat>;
using VecMap = Eigen::Map<Eigen::VectorXf>;
using ConstVecMap = Eigen::Map<const Eigen::VectorXf>;

class Shape {
 public:
  static constexpr int kMaxDims = 4;
  Shape() = default;
  Shape(std::initializer_list<int64_t> dims);
  explicit Shape(const std::vector<int64_t>& dims);

  int ndim() const { return ndim_; }
  int64_t operator[](int i) const { return dims_[i]; }
  int64_t numel() const;
  // All dimensions but the last, multiplied; and the last. A 1-D shape is one row.
  int64_t rows() const;
  int64_t cols() const;
  std::vector<int64_t> vec() const { return {dims_.begin(), dims_.begin() + ndim_}; }
  bool operator==(const Shape& o) const;
  bool operator!=(const Shape& o) const { return !(*this == o); }
  std::string str() const;  // "[32, 1024]"

 private:
  std::array<int64_t, kMaxDims> dims_{};
  int ndim_ = 0;
};

struct Storage {
  float* data = nullptr;
  std::size_t bytes = 0;  // granted by the allocator
  explicit Storage(int64_t numel);
  ~Storage();
  Storage(const Storage&) = delete;
  Storage& operator=(const Storage&) = delete;
};

class Tensor {
 public:
  Tensor() = default;
  static Tensor empty(const Shape& shape);  // uninitialised
  static Tensor zeros(const Shape& shape);
  static Tensor full(const Shape& shape, float value);
  static Tensor from(const std::vector<float>& values, const Shape& shape);

  bool defined() const { return storage_ != nullptr; }
  const Shape& shape() const { return shape_; }
  int ndim() const { return shape_.ndim(); }
  int64_t dim(int i) const { return shape_[i]; }
  int64_t numel() const { return shape_.numel(); }
  int64_t rows() const { return shape_.rows(); }
  int64_t cols() const { return shape_.cols(); }

  float* data() { return storage_ ? storage_->data + offset_ : nullptr; }
  const float* data() const { return storage_ ? storage_->data + offset_ : nullptr; }
  float& at(int64_t i) { return data()[i]; }
  float at(int64_t i) const { return data()[i]; }

  // Eigen views as (rows x cols): all leading dimensions flattened.
  MatMapU mat() { return MatMapU(data(), rows(), cols()); }
  ConstMatMapU mat() const { return ConstMatMapU(data(), rows(), cols()); }
  VecMap vec() { return VecMap(data(), numel()); }
  ConstVecMap vec() const { return ConstVecMap(data(), numel()); }

  Tensor reshape(const Shape& shape) const;           // view, same numel
  Tensor rows_view(int64_t begin, int64_t end) const;  // view of dim-0 range
  Tensor clone() const;
  void fill(float value);
  void copy_from(const Tensor& src);  // same numel
  std::vector<float> to_vector() const;
  bool shares_storage(const Tensor& o) const { return storage_ == o.storage_; }
  // No other handle or view shares this storage.
  bool unique() const { return storage_ && storage_.use_count() == 1; }

 private:
  std::shared_ptr<Storage> storage_;
  int64_t offset_ = 0;  // in floats
  Shape shape_;
};

// Throws std::invalid_argument with the op name and both shapes.
void check_shape(const char* op, const Tensor& t, const Shape& want);
[[noreturn]] void shape_error(const char* op, const std::string& what);

}  // namespace roctomap::nn
