#pragma once
// Scan preprocessing of KISS-ICP: the range crop, voxel downsampling (the
// first point of each voxel stands for it) and deskewing.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "odometry/se3.hpp"

namespace roctomap::odometry {

// Points with min_range <= |p| <= max_range, into out (cleared first).
void crop_range(std::span<const Eigen::Vector3d> points, double min_range, double max_range,
                std::vector<Eigen::Vector3d>& out);

// One point per voxel of the given size (the first one met), into out.
void voxel_downsample(std::span<const Eigen::Vector3d> points, double voxel_size, std::vector<Eigen::Vector3d>& out);

// Motion compensation with a constant velocity: `delta` is the motion over one
// scan (the previous scan's pose to this one), `times` each point's time
// normalised to [0, 1] over the sweep. Every point is moved to the frame of
// the sweep's middle (t = 0.5): p' = Exp((t - 0.5) Log(delta)) p.
void deskew(std::span<const Eigen::Vector3d> points, std::span<const double> times, const Pose& delta,
            std::vector<Eigen::Vector3d>& out);

// The vertical-angle correction of the KITTI Velodyne scans (their intrinsic
// calibration puts every beam about 0.205 degrees too low, so the ground comes
// out as a shallow bowl around the sensor; IMLS-SLAM, CT-ICP and KISS-ICP
// correct it the same way): every point is turned up by `angle_rad` about the
// horizontal axis p x z. In place.
void correct_vertical_angle(std::vector<Eigen::Vector3d>& points, double angle_rad);

}  // namespace roctomap::odometry
