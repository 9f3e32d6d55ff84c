#pragma once
// Robust point-to-point ICP on SE(3) (KISS-ICP, Sec. III-D): each iteration
// pairs every source point with its nearest map point within
// max_correspondence, weights the pair with the Geman-McClure kernel
// w = k^2 / (k + r^2)^2, and takes one Gauss-Newton step
//   (sum w J^T J) dx = -(sum w J^T r),  J = [I, -[p]x],  r = p - q,
// applied on the left: T <- Exp(dx) T. It stops when |dx| < convergence.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "odometry/se3.hpp"
#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

struct IcpSettings {
  double max_correspondence = 3.0;  // m
  double kernel = 1.0;              // Geman-McClure scale k, m
  int max_iterations = 500;
  double convergence = 1e-4;        // |dx|
};

struct IcpResult {
  Pose pose = Pose::Identity();
  int iterations = 0;
  bool converged = false;
  size_t correspondences = 0;  // in the last iteration
  double rms = 0;              // RMS distance of those pairs, m
  double last_step = 0;        // |dx| of the last step taken
};

// Source points in the sensor frame; the maps' points in the world frame.
// Neighbours are searched in every map and the nearest one taken. `buffer`
// holds the transformed source between calls (reused). With `normals` (one
// per source point, sensor frame, zero where none) the residual is point to
// plane, e = n^T (p - q), and points without a normal take no part.
IcpResult align_points_to_map(std::span<const Eigen::Vector3d> source, std::span<const VoxelHashMap* const> maps,
                              const Pose& initial_guess, const IcpSettings& settings,
                              std::vector<Eigen::Vector3d>& buffer, std::span<const Eigen::Vector3d> normals = {});

// The nearest of several maps' neighbours.
Neighbor closest_in(std::span<const VoxelHashMap* const> maps, const Eigen::Vector3d& query);

}  // namespace roctomap::odometry
