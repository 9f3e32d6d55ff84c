#pragma once
// Smooth 2D paths for the robot and the movers: a polyline whose corners are
// rounded (quadratic Bezier arcs), sampled densely and parameterised by arc
// length.
#include <Eigen/Core>
#include <vector>

namespace roctomap::sim {

class Path2 {
 public:
  Path2() = default;
  // Through `waypoints`; each corner is cut back by up to `corner_radius`
  // metres along both of its segments (at most half a segment).
  explicit Path2(const std::vector<Eigen::Vector2d>& waypoints, double corner_radius = 0.0);

  bool empty() const { return pts_.empty(); }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  // Position at arc length s (clamped to the path) and the heading there (rad).
  Eigen::Vector2d at(double s, double* heading = nullptr) const;

 private:
  std::vector<Eigen::Vector2d> pts_;
  std::vector<double> s_;  // arc length at each point
};

// The polyline moved `offset` metres to the right of its direction of travel
// (mitred corners): the lane of a centre line.
std::vector<Eigen::Vector2d> offset_right(const std::vector<Eigen::Vector2d>& pts, double offset);

}  // namespace roctomap::sim
