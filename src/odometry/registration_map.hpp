#pragma once
// The map every new day is registered against (one world frame for all days):
// the scans of the days mapped so far, downsampled, in a voxel hash map that
// never forgets (no distance limit), with each day's first pose. Points are
// only ever appended, in day order, so the map as it was after day k is the
// first day_end[k] points: a saved map can hold exactly the days its semantic
// map holds.
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

struct RegistrationDay {
  std::string name;
  Pose start = Pose::Identity();  // the day's first pose (sensor -> world)
  size_t end = 0;                 // points of the map after this day
};

class RegistrationMap {
 public:
  explicit RegistrationMap(double voxel_size = 1.0, int max_points_per_voxel = 20);

  void begin_day(const std::string& name, const Pose& start);
  // A scan (sensor frame) at its pose; downsampled at half the voxel size.
  void add_scan(std::span<const Eigen::Vector3d> points, const Pose& pose);
  // World points as they are (a loaded map), then the day they end.
  void add_world_points(std::span<const Eigen::Vector3d> points);
  void end_day();

  // The map as it was after the first k days.
  RegistrationMap first_days(size_t k) const;

  const VoxelHashMap& voxels() const { return map_; }
  const std::vector<Eigen::Vector3d>& points() const { return points_; }  // kept, in order
  const std::vector<RegistrationDay>& days() const { return days_; }
  bool empty() const { return days_.empty(); }
  double voxel_size() const { return map_.voxel_size(); }
  int max_points_per_voxel() const { return map_.max_points_per_voxel(); }

 private:
  VoxelHashMap map_;
  std::vector<Eigen::Vector3d> points_;  // those the voxels took, in order
  std::vector<RegistrationDay> days_;
  std::vector<Eigen::Vector3d> buffer_, world_;
};

}  // namespace roctomap::odometry
