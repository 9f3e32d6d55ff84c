#pragma once
// Ground removal before clustering (Sec. III-B): the ground is a grid of
// local planes, so sloped roads and curbs stay ground while anything
// standing on them does not.
//
// Per cell of a Cartesian grid around the sensor:
//   1. seeds: the points less than `seed_height` above the cell's lowest
//      point representative (LPR, the mean z of its `lpr_count` lowest points);
//   2. a least-squares plane through the seeds, refitted `fit_iterations`
//      times to the points within `distance_threshold` of the last plane;
//   3. the plane is rejected when it is steeper than `max_slope_deg` (a wall
//      or a vehicle's side) or more than `max_step` above what its
//      neighbours' planes predict at the cell's centre (a car roof);
//   4. cells without a plane (too few points, rejected) take the plane of the
//      nearest cell that has one.
// A point is ground when it lies less than `distance_threshold` above its
// cell's plane (points below it are ground too: road noise, reflections).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "data/types.hpp"

namespace roctomap::mapping {

struct GroundConfig {
  // Grid
  float cell_size = 4.0f;   // metres: a 5-degree slope rises 0.35 m over a cell, a plane follows it
  float grid_radius = 80.0f;  // metres: cells cover [-r, r]^2; points beyond use the border cell
  int min_cell_points = 10;   // fewer points: the cell inherits a neighbour's plane
  // Seeds and fit
  int lpr_count = 20;          // lowest points averaged into the LPR
  float seed_height = 0.3f;    // metres above the LPR
  int fit_iterations = 3;
  float distance_threshold = 0.2f;  // metres: above the plane by less is ground; a 15 cm curb stays ground
  // Plausibility
  float max_slope_deg = 15.0f;  // steeper planes are not ground
  float max_step = 0.4f;        // metres above the neighbours' prediction (median) rejects the plane
  // The ground level under an object (ground_level): from the ground points
  // within `level_radius` of its centroid, when there are `level_min_points`.
  float level_radius = 5.0f;  // metres
  int level_min_points = 10;
};

// What ground_mask found: the planes it fitted, one per grid cell (a cell
// without a plane of its own has its nearest neighbour's), and the ground
// points by cell, from which ground_level finds the ground under an object
// (what the detector measures a cluster's height from: detector.hpp,
// `z_from_ground`).
struct GroundPlanes {
  float grid_radius = 0, cell_size = 1;
  int side = 0;
  std::vector<Eigen::Vector4f> planes;  // [side * side] n.x, n.y, n.z, d (n . p + d = 0); n.z = 0: none
  // The scan's ground points by cell: those of cell c are
  // ground_points[ground_begin[c] .. ground_begin[c + 1]) (scan indices).
  std::vector<int32_t> ground_begin, ground_points;
  // GroundConfig's, for ground_level (max_slope_deg as its tangent).
  float level_radius = 0;
  int level_min_points = 1;
  float level_max_slope = 0;
  // z of the plane under (x, y) (the border cell's beyond the grid); NaN
  // where there is none (no cell of the scan has a plane).
  float z_at(float x, float y) const;
};

// [n] 1 for ground points of `scan`, 0 otherwise; with `planes`, also the
// planes that decided it.
std::vector<uint8_t> ground_mask(const data::Scan& scan, const GroundConfig& config = {},
                                 GroundPlanes* planes = nullptr);

// The ground level under the points `indices` of `scan` (an object's),
// from the ground points around it: those within `level_radius` of the
// points' centroid (in x, y) and outside their footprint (their x-y bounding
// box and 0.15 m: the object's own lowest points, which the mask calls
// ground). A plane z = a + b x + c y through those near their median, then
// through those near that plane, gives the level at the centroid, so a slope
// is followed; where the points do not spread 0.5 m (standard deviation)
// every way (far away, one ring's arc, about which a plane tilts freely) or
// the plane is steeper than max_slope_deg, their median. The ground around
// an object is mostly the road even where a cell's plane was fitted through
// the object's underside. With fewer than `level_min_points` such points
// (an object whose surroundings are occluded), the cells' planes: the mean
// of their z under the points, lowered by the depth of the deepest point
// below its plane; where there is no plane (a scan without ground), the
// points' lowest z, as if the object stood on its lowest point. NaN for no
// points.
float ground_level(const data::Scan& scan, const GroundPlanes& planes, const std::vector<int32_t>& indices);

}  // namespace roctomap::mapping
