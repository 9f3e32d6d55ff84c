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
};

// [n] 1 for ground points of `scan`, 0 otherwise.
std::vector<uint8_t> ground_mask(const data::Scan& scan, const GroundConfig& config = {});

}  // namespace roctomap::mapping
