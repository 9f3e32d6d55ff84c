#pragma once
// A wide initial guess for a scan the constant-velocity prediction got badly
// wrong (sparse scans at a corner: the small simulated preset turns up to 50
// degrees between two scans, beyond the reach of the 27-voxel search): the
// prediction turned about the sensor's z axis over a grid of yaw offsets, each
// scored by the fraction of the scan with a map point within `inlier_distance`.
#include <span>
#include <vector>

#include "odometry/se3.hpp"
#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

struct YawGuess {
  Pose pose = Pose::Identity();  // the prediction turned by the best offset
  double yaw = 0;                // rad
  double inlier_fraction = 0;
};

// Offsets -max_yaw..max_yaw in steps of `step` (rad); the best one, the
// smallest |offset| among equals.
YawGuess search_yaw(std::span<const Eigen::Vector3d> source, std::span<const VoxelHashMap* const> maps,
                    const Pose& prediction, double max_yaw, double step, double inlier_distance);

}  // namespace roctomap::odometry
