#include "odometry/preprocess.hpp"

#include <Eigen/Geometry>
#include <stdexcept>
#include <unordered_set>

#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

void crop_range(std::span<const Eigen::Vector3d> points, double min_range, double max_range,
                std::vector<Eigen::Vector3d>& out) {
  out.clear();
  const double lo2 = min_range * min_range, hi2 = max_range * max_range;
  for (const Eigen::Vector3d& p : points) {
    const double r2 = p.squaredNorm();
    if (r2 >= lo2 && r2 <= hi2) out.push_back(p);
  }
}

void voxel_downsample(std::span<const Eigen::Vector3d> points, double voxel_size, std::vector<Eigen::Vector3d>& out) {
  out.clear();
  std::unordered_set<Voxel, VoxelHash> seen;
  seen.reserve(points.size());
  for (const Eigen::Vector3d& p : points)
    if (seen.insert(voxel_of(p, voxel_size)).second) out.push_back(p);
}

void deskew(std::span<const Eigen::Vector3d> points, std::span<const double> times, const Pose& delta,
            std::vector<Eigen::Vector3d>& out) {
  if (times.size() != points.size()) throw std::invalid_argument("deskew: one time per point expected");
  const Vector6d omega = se3_log(delta);
  out.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) out[i] = se3_exp((times[i] - 0.5) * omega) * points[i];
}

void correct_vertical_angle(std::vector<Eigen::Vector3d>& points, double angle_rad) {
  if (angle_rad == 0) return;
  for (Eigen::Vector3d& p : points) {
    const Eigen::Vector3d axis = p.cross(Eigen::Vector3d::UnitZ());
    const double n = axis.norm();
    if (n > 1e-9) p = Eigen::AngleAxisd(angle_rad, axis / n) * p;
  }
}

}  // namespace roctomap::odometry
