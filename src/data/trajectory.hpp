#pragma once
// Poses over time from a robot's odometry: lookup between stamped poses, and
// rigid transforms from x, y, z, roll, pitch, yaw (ROS's convention).
#include <optional>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

struct StampedPose {
  double time = 0;  // s
  Pose pose = Pose::Identity();
};

// The pose at `time`: between the two neighbouring poses, the translation
// interpolated linearly and the rotation by slerp. std::nullopt before the
// first pose or after the last one (no extrapolation). `poses` sorted by time.
std::optional<Pose> interpolate_pose(const std::vector<StampedPose>& poses, double time);

// T = (x, y, z) * Rz(yaw) Ry(pitch) Rx(roll); metres, radians.
Pose pose_from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw);

}  // namespace roctomap::data
