#pragma once
// Surface normals of a scan's points from their neighbourhood (PCA of the
// points within `radius`), for the point-to-plane warm-up of the odometry.
#include <Eigen/Core>
#include <span>
#include <vector>

namespace roctomap::odometry {

// normals[i]: the unit normal at queries[i] where the points of `cloud`
// within `radius` of it (at least 6) lie on a plane: the middle eigenvalue of
// their covariance at least `min_planarity` times the largest one (not a line:
// a single scan line of the ground far from the sensor is refused, its normal
// is undefined) and the smallest at most a tenth of the middle one. Zero
// elsewhere. `radius` also sets the search grid (the 27 cells around a query).
void estimate_normals(std::span<const Eigen::Vector3d> cloud, std::span<const Eigen::Vector3d> queries, double radius,
                      std::vector<Eigen::Vector3d>& normals, double min_planarity = 0.1);

}  // namespace roctomap::odometry
