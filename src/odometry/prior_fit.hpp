#pragma once
// How well a scan at its registered pose agrees with a prior map (the earlier
// days'): the check that catches a day misaligned or drifting inside that map.
// The ground is left out: a scan shifted metres along a flat lot still lies on
// the old ground, while walls, posts, kerbs and cars move with it. Of the
// scan's points above the ground, those the prior map covers are counted (a
// map point within a few metres: among the 27 voxels of `coverage`, a copy of
// the map in coarse voxels, so that a scan misplaced by metres is still
// covered, while one beyond the old map's edge is not), and the fraction of
// those within `inlier_distance` of the map is the fit. Measured (0.3 m):
// 0.88-0.98 at the registered poses of simulated days against a map of scans
// 3.2 m apart (0.60-0.86 when they are 25.6 m apart), at least 0.86 on a real
// KITTI drive, at most 0.55 at the wrong fits ICP finds from guesses 1-6.5 m
// off (docs/DESIGN.md, "Drift inside the prior map").
#include <Eigen/Core>
#include <span>
#include <vector>

#include "odometry/se3.hpp"
#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

struct PriorFitConfig {
  double inlier_distance = 0.3;   // m
  double ground_clearance = 0.3;  // m: points at most this far above the scan's ground are ground
  double normal_radius = 0.75;    // m: the ground is where the normals (PCA within this radius) are vertical
  double coverage_voxel = 2.0;    // m: a point is covered with a map point among the 27 such voxels around it
};

struct PriorFit {
  size_t points = 0;     // the scan's points
  size_t structure = 0;  // above the ground
  size_t covered = 0;    // of those, with a prior-map point nearby (among the 27 coverage voxels around them)
  size_t inliers = 0;    // of those, within inlier_distance
  double ground_z = 0;   // the ground's height in the sensor frame (median z of the points with vertical normals)
  double fit() const { return covered ? double(inliers) / double(covered) : 1.0; }
  double coverage() const { return structure ? double(covered) / double(structure) : 0.0; }
};

// The prior map's points in voxels of PriorFitConfig::coverage_voxel, one point each.
VoxelHashMap coverage_map(std::span<const Eigen::Vector3d> prior_points, double voxel_size);

// `points`: the scan's points to judge, in the sensor frame (the registration
// source); their normals are estimated from `cloud` (the denser frame) into
// the buffer `normals`. In a scan without any vertical normal every point
// counts as structure.
PriorFit prior_fit(std::span<const Eigen::Vector3d> cloud, std::span<const Eigen::Vector3d> points, const Pose& pose,
                   const VoxelHashMap& prior,
                   const VoxelHashMap& coverage, const PriorFitConfig& config, std::vector<Eigen::Vector3d>& normals);

}  // namespace roctomap::odometry
