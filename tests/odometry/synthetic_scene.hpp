#pragma once
// A tiny ray-cast world for the odometry tests: the inside of a walled yard
// (ground, four walls) with a few boxes in it, seen by a 32-beam spinning
// lidar. Enough structure to constrain all six degrees of freedom.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace roctomap::testing {

struct Box {
  Eigen::Vector3d lo, hi;
};

inline std::vector<Box> yard_boxes() {
  return {{{4, 3, -2}, {6, 5, 1}},      {{-8, -6, -2}, {-5, -4, 0.5}}, {{10, -7, -2}, {11, 2, 2}},
          {{-3, 6, -2}, {-1, 8, 3}},    {{15, 5, -2}, {17, 6, 0}},     {{-15, 1, -2}, {-13, 3, 1.5}}};
}

// Distance along a unit ray to the slab box: entry (from outside) or, with
// inside = true, exit (the yard seen from within); +inf for none.
inline double ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Box& b, bool inside) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (b.lo[k] - o[k]) / d[k], c = (b.hi[k] - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  if (t0 > t1) return std::numeric_limits<double>::infinity();
  const double t = inside ? t1 : t0;
  return t > 0 ? t : std::numeric_limits<double>::infinity();
}

// The yard's surfaces sampled on a grid of `spacing` metres (world frame):
// a map as dense as a survey.
inline std::vector<Eigen::Vector3d> yard_surfaces(double spacing) {
  std::vector<Box> all = yard_boxes();
  all.push_back({{-25, -15, -2}, {25, 15, 8}});
  std::vector<Eigen::Vector3d> out;
  for (const Box& b : all)
    for (int k = 0; k < 3; ++k)  // the two faces normal to axis k
      for (const double side : {b.lo[k], b.hi[k]}) {
        const int u = (k + 1) % 3, v = (k + 2) % 3;
        for (double a = b.lo[u]; a <= b.hi[u]; a += spacing)
          for (double c = b.lo[v]; c <= b.hi[v]; c += spacing) {
            Eigen::Vector3d p;
            p[k] = side;
            p[u] = a;
            p[v] = c;
            out.push_back(p);
          }
      }
  return out;
}

// The scan, in the sensor frame, of a 32-beam lidar (-25 to +6 degrees) at
// `pose` (sensor -> world).
inline std::vector<Eigen::Vector3d> yard_scan(const Eigen::Isometry3d& pose, int azimuth_steps = 720) {
  const Box yard{{-25, -15, -2}, {25, 15, 30}};
  const std::vector<Box> boxes = yard_boxes();
  std::vector<Eigen::Vector3d> out;
  for (int b = 0; b < 32; ++b) {
    const double el = (-25.0 + 1.0 * b) * std::numbers::pi / 180.0;
    for (int a = 0; a < azimuth_steps; ++a) {
      const double az = 2.0 * std::numbers::pi * a / azimuth_steps;
      const Eigen::Vector3d dir_s(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d o = pose.translation(), d = pose.linear() * dir_s;
      double t = ray_box(o, d, yard, true);
      for (const Box& box : boxes) t = std::min(t, ray_box(o, d, box, false));
      if (t < 80.0) out.push_back(t * dir_s);
    }
  }
  return out;
}

// A smooth drive through the yard: pose k of n.
inline Eigen::Isometry3d yard_pose(int k) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double s = 0.5 * k;  // m along the path
  T.translation() = Eigen::Vector3d(-10 + s, 2.0 * std::sin(s / 6.0), 0.02 * std::sin(s));
  T.linear() = Eigen::AngleAxisd(std::atan(2.0 / 6.0 * std::cos(s / 6.0)), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

}  // namespace roctomap::testing
