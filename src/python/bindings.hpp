#pragma once
// The Python module's pieces, one per area (detector and weights, map, data
// readers, evaluation), and the numpy conversions they share. Arrays go out
// as views of the C++ object's memory where its layout is numpy's (the
// Python object that owns the memory is the array's base), or as arrays that
// take over a moved std::vector; they come in as C-contiguous arrays of the
// expected dtype (pybind11 converts others once) with their shape checked.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "data/types.hpp"
#include "nn/tensor.hpp"

namespace roctomap::python {
namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_data(py::module_& m);
void bind_models(py::module_& m);
void bind_map(py::module_& m);
void bind_eval(py::module_& m);

template <class T>
using CArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

// A numpy array over memory that `base` keeps alive.
template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, py::handle base) {
  return py::array_t<T>(std::move(shape), data, base);
}

// A numpy array that owns the vector's storage (moved, not copied).
template <class T>
py::array take(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owner = new std::vector<T>(std::move(v));
  py::capsule free_owner(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owner->data(), free_owner);
}
template <class T>
py::array take(std::vector<T>&& v) {
  const auto n = static_cast<py::ssize_t>(v.size());
  return take(std::move(v), {n});
}

// A [rows, cols] view of a 2-D tensor (its storage is shared with `base`'s).
py::array tensor_view(const nn::Tensor& t, py::handle base);

// A scan from an (N, 3) or (N, 4) array (x, y, z[, intensity]), converted
// to float32 once. std::invalid_argument naming `what` and the shape given
// for another shape.
data::Scan scan_from_points(const py::handle& points, const std::string& what);

// A rigid 4x4 sensor-to-world pose; ValueError for another shape, a
// non-finite entry, a last row other than (0, 0, 0, 1) or a rotation part
// that is not orthonormal.
data::Pose pose_from_array(const py::array& pose);
py::array pose_to_array(const data::Pose& pose);

}  // namespace roctomap::python
