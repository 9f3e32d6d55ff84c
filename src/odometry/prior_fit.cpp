#include "odometry/prior_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "odometry/normals.hpp"
#include "odometry/parallel.hpp"

namespace roctomap::odometry {

VoxelHashMap coverage_map(std::span<const Eigen::Vector3d> prior_points, double voxel_size) {
  VoxelHashMap coverage(voxel_size, std::numeric_limits<double>::max(), 1);
  coverage.add_points(prior_points);
  return coverage;
}

PriorFit prior_fit(std::span<const Eigen::Vector3d> cloud, std::span<const Eigen::Vector3d> points, const Pose& pose,
                   const VoxelHashMap& prior,
                   const VoxelHashMap& coverage, const PriorFitConfig& config, std::vector<Eigen::Vector3d>& normals) {
  PriorFit fit;
  fit.points = points.size();
  if (points.empty()) return fit;
  // The ground: the median height (sensor frame) of the points whose normal is vertical in the world.
  estimate_normals(cloud, points, config.normal_radius, normals);
  std::vector<double> heights;
  for (size_t i = 0; i < points.size(); ++i)
    if (std::abs((pose.linear() * normals[i]).z()) > 0.95) heights.push_back(points[i].z());
  fit.ground_z = -std::numeric_limits<double>::infinity();  // no ground seen: every point counts
  if (!heights.empty()) {
    std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
    fit.ground_z = heights[heights.size() / 2];
  }
  const double above = fit.ground_z + config.ground_clearance;
  size_t structure = 0, covered = 0, inliers = 0;
  const auto n = static_cast<int64_t>(points.size());
  // Parallel: one nearest-neighbour query per point.
#pragma omp parallel for reduction(+ : structure, covered, inliers) schedule(static) if (n >= kParallelMinPoints)
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = points[static_cast<size_t>(i)];
    if (!(p.z() > above)) continue;
    ++structure;
    const Eigen::Vector3d q = pose * p;
    if (!std::isfinite(coverage.closest_neighbor(q).distance)) continue;
    ++covered;
    inliers += prior.closest_neighbor(q).distance <= config.inlier_distance;
  }
  fit.structure = structure;
  fit.covered = covered;
  fit.inliers = inliers;
  return fit;
}

}  // namespace roctomap::odometry
