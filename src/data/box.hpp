#pragma once
// Oriented 3D boxes in the lidar frame (ground-truth objects) and the points
// that fall inside them.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

// A box that can only turn about the lidar's z axis.
struct Box3 {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // lidar frame, metres
  Eigen::Vector3d size = Eigen::Vector3d::Zero();    // length (x), width (y), height (z) in the box frame
  double yaw = 0.0;                                  // radians about the lidar z axis: box x = (cos yaw, sin yaw, 0)
};

// `p` (lidar frame) expressed in the box frame: origin at the centre, x along
// the box's length.
Eigen::Vector3d to_box_frame(const Box3& box, const Eigen::Vector3d& p);

// Whether `p` lies inside the box grown by `margin` metres on every side (a
// negative margin shrinks it).
bool contains(const Box3& box, const Eigen::Vector3f& p, float margin = 0.0f);

// Indices of the scan's points inside the box grown by `margin`, ascending.
std::vector<int32_t> points_in_box(const Scan& scan, const Box3& box, float margin = 0.0f);

}  // namespace roctomap::data
