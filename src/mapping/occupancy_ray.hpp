#pragma once
// Private to the insertion (occupancy_insert.cpp) and its test: OctoMap's
// ray traversal, OcTreeBaseImpl::computeRayKeys (Amanatides & Woo's 3D DDA),
// written again with the same arithmetic in the same order and the same
// types, so that it visits exactly the cells computeRayKeys lists (a ray
// through a corner included), but hands each cell to a callback as it steps
// instead of filling a KeyRay that is read again afterwards: the insertion
// marks its bit grid directly (docs/DESIGN.md, "Occupancy").
// tests/mapping/test_occupancy_ray.cpp compares the two on random rays,
// axis-aligned rays and rays through cell corners.
#include <octomap/OcTree.h>

#include <cmath>
#include <limits>

namespace roctomap::mapping::detail {

// visit(key) for the origin's cell and each cell the ray passes before the
// end's cell (not the end's cell): computeRayKeys' list, in its order.
// False when the origin or the end lies outside the tree (nothing visited).
template <class Visit>
bool trace_ray(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::point3d& end,
               Visit&& visit) {
  octomap::OcTreeKey key_origin, key_end;
  if (!tree.coordToKeyChecked(origin, key_origin) || !tree.coordToKeyChecked(end, key_end)) return false;
  if (key_origin == key_end) return true;
  visit(key_origin);

  octomap::point3d direction = (end - origin);
  const float length = (float)direction.norm();
  direction /= length;
  const double resolution = tree.getResolution();
  int step[3];
  double tMax[3];
  double tDelta[3];
  octomap::OcTreeKey current_key = key_origin;
  for (unsigned int i = 0; i < 3; ++i) {
    if (direction(i) > 0.0)
      step[i] = 1;
    else if (direction(i) < 0.0)
      step[i] = -1;
    else
      step[i] = 0;
    if (step[i] != 0) {
      double voxelBorder = tree.keyToCoord(current_key[i]);
      voxelBorder += (float)(step[i] * resolution * 0.5);
      tMax[i] = (voxelBorder - origin(i)) / direction(i);
      tDelta[i] = resolution / fabs(direction(i));
    } else {
      tMax[i] = std::numeric_limits<double>::max();
      tDelta[i] = std::numeric_limits<double>::max();
    }
  }
  while (true) {
    // computeRayKeys' choice (the smallest tMax, ties to the higher axis as
    // its nested comparisons give) without branches: which axis comes next is
    // what the processor cannot predict along a ray.
    const unsigned int d01 = tMax[0] < tMax[1] ? 0u : 1u;
    const unsigned int dim = tMax[d01] < tMax[2] ? d01 : 2u;
    current_key[dim] += step[dim];
    tMax[dim] += tDelta[dim];
    if (current_key == key_end) break;
    // Rounding may step past the end's cell: stop where the ray's length is
    // passed, as computeRayKeys does.
    const double dist_from_origin = std::min(std::min(tMax[0], tMax[1]), tMax[2]);
    if (dist_from_origin > length) break;
    visit(current_key);
  }
  return true;
}

}  // namespace roctomap::mapping::detail
