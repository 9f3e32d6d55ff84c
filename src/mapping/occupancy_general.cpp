// OccupancyMap's general insertion: the same result as the fast path
// (occupancy_insert.cpp) without its grid, for a scan too large for the grid
// or an origin outside the tree: OcTree::computeUpdate's key sets, then
// updateNode per key.
#include <chrono>

#include "core/timing.hpp"
#include "mapping/occupancy.hpp"
#include "mapping/occupancy_detail.hpp"

namespace roctomap::mapping {

using core::ms_since;
using detail::classify;
using octomap::OcTreeKey;
using octomap::point3d;

void OccupancyMap::insert_general(const float* points_world, size_t n, const Eigen::Vector3d& origin_d, double time,
                                  ScanInsertion* out) {
  ScanInsertion local;
  ScanInsertion& ins = detail::start_insertion(out, local, n);
  auto t0 = std::chrono::steady_clock::now();
  const point3d origin(float(origin_d.x()), float(origin_d.y()), float(origin_d.z()));
  octomap::KeySet free_cells, occupied_cells;
  octomap::KeyRay ray;
  OcTreeKey origin_key;
  const bool rays = key_checked(*tree_, origin, origin_key);  // else computeRayKeys refuses every ray
  for (size_t i = 0; i < n; ++i) {
    point3d end;
    const uint8_t kind = classify(*tree_, origin, config_.max_range, points_world + 3 * i, end, ins.point_key[i],
                                  ins.point_valid[i]);
    if (kind && rays && tree_->computeRayKeys(origin, end, ray)) free_cells.insert(ray.begin(), ray.end());
    if (kind == 2) occupied_cells.insert(ins.point_key[i]);
  }
  ins.raycast_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  for (const auto& k : free_cells) {
    if (occupied_cells.count(k)) continue;
    if (config_.retention_s > 0) {
      const double* t_occ = retention_->find(k);
      if (t_occ && time < *t_occ + config_.retention_s) {
        ++ins.retained;
        continue;
      }
    }
    tree_->updateNode(k, false, false);
    ++ins.free_updates;
  }
  for (const auto& k : occupied_cells) {
    tree_->updateNode(k, true, false);
    retention_->set(k, time);
    ++ins.occupied_updates;
  }
  ins.update_ms = ms_since(t0);
}

}  // namespace roctomap::mapping
