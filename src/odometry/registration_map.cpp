#include "odometry/registration_map.hpp"

#include <limits>
#include <stdexcept>

#include "odometry/preprocess.hpp"

namespace roctomap::odometry {

RegistrationMap::RegistrationMap(double voxel_size, int max_points_per_voxel)
    : map_(voxel_size, std::numeric_limits<double>::max(), max_points_per_voxel) {}

void RegistrationMap::begin_day(const std::string& name, const Pose& start) {
  days_.push_back({name, start, points_.size()});
}

void RegistrationMap::add_world_points(std::span<const Eigen::Vector3d> points) {
  if (days_.empty()) throw std::logic_error("RegistrationMap: points before begin_day");
  // Keep exactly the points the voxels take, so that replaying them in order
  // rebuilds the same map.
  for (const Eigen::Vector3d& p : points) {
    const size_t before = map_.num_points();
    map_.add_points(std::span(&p, 1));
    if (map_.num_points() > before) points_.push_back(p);
  }
  days_.back().end = points_.size();
}

void RegistrationMap::add_scan(std::span<const Eigen::Vector3d> points, const Pose& pose) {
  voxel_downsample(points, 0.5 * voxel_size(), buffer_);
  world_.resize(buffer_.size());
  for (size_t i = 0; i < buffer_.size(); ++i) world_[i] = pose * buffer_[i];
  add_world_points(world_);
}

void RegistrationMap::end_day() {
  if (!days_.empty()) days_.back().end = points_.size();
}

RegistrationMap RegistrationMap::first_days(size_t k) const {
  RegistrationMap out(voxel_size(), max_points_per_voxel());
  size_t begin = 0;
  for (size_t d = 0; d < std::min(k, days_.size()); ++d) {
    out.begin_day(days_[d].name, days_[d].start);
    out.add_world_points(std::span(points_).subspan(begin, days_[d].end - begin));
    begin = days_[d].end;
  }
  return out;
}

}  // namespace roctomap::odometry
