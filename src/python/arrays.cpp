// The numpy conversions of bindings.hpp.
#include <cmath>
#include <stdexcept>

#include "python/bindings.hpp"

namespace roctomap::python {

py::array tensor_view(const nn::Tensor& t, py::handle base) {
  return view(t.data(), {static_cast<py::ssize_t>(t.rows()), static_cast<py::ssize_t>(t.cols())}, base);
}

data::Scan scan_from_points(const py::handle& points, const std::string& what) {
  const auto a = CArray<float>::ensure(points);
  if (!a || a.ndim() != 2 || (a.shape(1) != 3 && a.shape(1) != 4)) {
    const py::array any = py::array::ensure(points);
    std::string shape = "(";
    for (py::ssize_t d = 0; any && d < any.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(any.shape(d));
    shape += any && any.ndim() == 1 ? ",)" : ")";
    throw std::invalid_argument(what + ": expected an (N, 4) float32 array of x, y, z, intensity (or (N, 3)), got " +
                                (any ? "shape " + shape : std::string(py::str(py::type::of(points).attr("__name__")))));
  }
  const size_t n = static_cast<size_t>(a.shape(0));
  const size_t cols = static_cast<size_t>(a.shape(1));
  const float* p = a.data();
  data::Scan scan;
  scan.xyz.resize(3 * n);
  if (cols == 4) scan.intensity.resize(n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < 3; ++k) scan.xyz[3 * i + k] = p[cols * i + k];
    if (cols == 4) scan.intensity[i] = p[4 * i + 3];
  }
  return scan;
}

data::Pose pose_from_array(const py::array& pose) {
  const auto a = CArray<double>::ensure(pose);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw std::invalid_argument("pose: expected a 4 x 4 sensor-to-world matrix");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = a.at(r, c);
  if (!m.allFinite()) throw std::invalid_argument("pose: has a non-finite entry");
  if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) throw std::invalid_argument("pose: the last row is not (0, 0, 0, 1)");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  // The tolerance of the poses.txt reader (data/kitti_calib.cpp).
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || r.determinant() < 0)
    throw std::invalid_argument("pose: the rotation part is not a rotation (orthonormal, determinant 1)");
  data::Pose p;
  p.matrix() = m;
  return p;
}

py::array pose_to_array(const data::Pose& pose) {
  std::vector<double> v(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[4 * r + c] = pose.matrix()(r, c);
  return take(std::move(v), {4, 4});
}

}  // namespace roctomap::python
