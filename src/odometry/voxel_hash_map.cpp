#include "odometry/voxel_hash_map.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace roctomap::odometry {

VoxelHashMap::VoxelHashMap(double voxel_size, double max_distance, int max_points_per_voxel)
    : voxel_size_(voxel_size), max_distance_(max_distance), max_points_(max_points_per_voxel) {
  if (!(voxel_size > 0) || !(max_distance > 0) || max_points_per_voxel < 1)
    throw std::invalid_argument("VoxelHashMap: voxel size, max distance and points per voxel must be positive");
}

void VoxelHashMap::add_points(std::span<const Eigen::Vector3d> points) {
  for (const Eigen::Vector3d& p : points) {
    std::vector<Eigen::Vector3d>& block = map_[voxel_of(p, voxel_size_)];
    if (block.empty()) block.reserve(static_cast<size_t>(max_points_));
    if (static_cast<int>(block.size()) < max_points_) {
      block.push_back(p);
      ++num_points_;
    }
  }
}

void VoxelHashMap::update(std::span<const Eigen::Vector3d> points, const Pose& pose) {
  transformed_.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) transformed_[i] = pose * points[i];
  add_points(transformed_);
  remove_far_from(pose.translation());
}

void VoxelHashMap::remove_far_from(const Eigen::Vector3d& origin) {
  const double max2 = max_distance_ * max_distance_;
  std::erase_if(map_, [&](const auto& kv) {
    const bool far = (kv.second.front() - origin).squaredNorm() > max2;
    if (far) num_points_ -= kv.second.size();
    return far;
  });
}

Neighbor VoxelHashMap::closest_neighbor(const Eigen::Vector3d& query) const {
  Neighbor best{Eigen::Vector3d::Zero(), std::numeric_limits<double>::infinity()};
  double best2 = best.distance;
  const Voxel c = voxel_of(query, voxel_size_);
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const auto it = map_.find(Voxel(c.x() + dx, c.y() + dy, c.z() + dz));
        if (it == map_.end()) continue;
        for (const Eigen::Vector3d& p : it->second) {
          const double d2 = (p - query).squaredNorm();
          if (d2 < best2) {
            best2 = d2;
            best.point = p;
          }
        }
      }
  if (best2 < std::numeric_limits<double>::infinity()) best.distance = std::sqrt(best2);
  return best;
}

std::vector<Eigen::Vector3d> VoxelHashMap::points() const {
  std::vector<Eigen::Vector3d> out;
  for (const auto& [v, block] : map_) out.insert(out.end(), block.begin(), block.end());
  return out;
}

}  // namespace roctomap::odometry
