#include "data/box.hpp"

#include <cmath>

namespace roctomap::data {

Eigen::Vector3d to_box_frame(const Box3& box, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - box.center;
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  // Rotation by -yaw about z.
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z()};
}

bool contains(const Box3& box, const Eigen::Vector3f& p, float margin) {
  const Eigen::Vector3d local = to_box_frame(box, p.cast<double>());
  const Eigen::Vector3d half = 0.5 * box.size.array() + static_cast<double>(margin);
  return std::abs(local.x()) <= half.x() && std::abs(local.y()) <= half.y() && std::abs(local.z()) <= half.z();
}

std::vector<int32_t> points_in_box(const Scan& scan, const Box3& box, float margin) {
  std::vector<int32_t> inside;
  // Cheap rejection by the radius of the grown box before the exact test.
  const Eigen::Vector3d half = 0.5 * box.size.array() + static_cast<double>(margin);
  if (!(half.minCoeff() >= 0.0)) return inside;  // empty (or NaN) box
  const double r2 = half.squaredNorm();
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f p = scan.point(i);
    if ((p.cast<double>() - box.center).squaredNorm() > r2) continue;
    if (contains(box, p, margin)) inside.push_back(static_cast<int32_t>(i));
  }
  return inside;
}

}  // namespace roctomap::data
