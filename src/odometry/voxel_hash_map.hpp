#pragma once
// The local map of KISS-ICP: points kept in a hash map of voxels, at most
// max_points_per_voxel per voxel (a voxel full of points takes no more), and
// voxels farther than max_distance from the sensor dropped after each update.
// The nearest neighbour of a query is searched in its voxel and the 26 around
// it, so it is exact within one voxel size.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "odometry/se3.hpp"

namespace roctomap::odometry {

using Voxel = Eigen::Vector3i;

struct VoxelHash {
  size_t operator()(const Voxel& v) const {
    // The spatial hash of Teschner et al. (2003), as in KISS-ICP.
    const auto x = static_cast<uint32_t>(v.x()), y = static_cast<uint32_t>(v.y()), z = static_cast<uint32_t>(v.z());
    return static_cast<size_t>((x * 73856093u) ^ (y * 19349669u) ^ (z * 83492791u));
  }
};

inline Voxel voxel_of(const Eigen::Vector3d& p, double voxel_size) {
  return (p / voxel_size).array().floor().cast<int>();
}

struct Neighbor {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double distance = 0;  // +inf when there is none within one voxel
};

class VoxelHashMap {
 public:
  VoxelHashMap(double voxel_size, double max_distance, int max_points_per_voxel);

  // Points in the map frame.
  void add_points(std::span<const Eigen::Vector3d> points);
  // Points in the sensor frame at `pose`: transformed, added, and voxels
  // farther than max_distance from the sensor dropped.
  void update(std::span<const Eigen::Vector3d> points, const Pose& pose);
  void remove_far_from(const Eigen::Vector3d& origin);
  Neighbor closest_neighbor(const Eigen::Vector3d& query) const;

  std::vector<Eigen::Vector3d> points() const;
  size_t num_voxels() const { return map_.size(); }
  size_t num_points() const { return num_points_; }
  bool empty() const { return map_.empty(); }
  void clear() {
    map_.clear();
    num_points_ = 0;
  }
  double voxel_size() const { return voxel_size_; }
  double max_distance() const { return max_distance_; }
  int max_points_per_voxel() const { return max_points_; }

 private:
  double voxel_size_, max_distance_;
  int max_points_;
  size_t num_points_ = 0;
  std::unordered_map<Voxel, std::vector<Eigen::Vector3d>, VoxelHash> map_;
  std::vector<Eigen::Vector3d> transformed_;  // update()'s buffer
};

}  // namespace roctomap::odometry
