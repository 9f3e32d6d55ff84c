// Occupancy of the Recurrent-OctoMap (Sec. III-C): OctoMap's log-odds update
// with ray casting. With retention 0 the tree is bit for bit the one
// OcTree::insertPointCloud(cloud, origin, max_range, false, false) gives; the
// work is organised differently (docs/DESIGN.md, "Occupancy"):
//   1. Rays: OctoMap's own DDA (computeRayKeys' arithmetic, occupancy_ray.hpp)
//      runs in parallel and marks cells in a dense bit grid of 16^3-cell
//      blocks as it steps, instead of two unordered_sets; the grid removes
//      the duplicates.
//   2. Occupied wins over free within a scan (insertPointCloud's rule);
//      retention clears the free bit of cells occupied less than retention_s
//      ago.
//   3. Updates: a block is a depth-12 subtree of the octree. The block nodes
//      and their ancestors are made serially, as updateNode would make them;
//      then the blocks are updated in parallel, one depth-first walk per
//      block doing what updateNode does per cell (4 levels, not 16, and each
//      node pruned or re-maxed once, not once per cell), each thread counting
//      nodes into its own Updater; then the ancestors are pruned or given
//      their children's maximum, bottom up (occupancy_tree_update.cpp).
//   4. Retention: the scan's time for every cell updated as occupied.
// A scan the grid cannot take goes the general way (occupancy_general.cpp).
#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "core/timing.hpp"
#include "mapping/occupancy.hpp"
#include "mapping/occupancy_detail.hpp"
#include "mapping/occupancy_ray.hpp"
#include "mapping/occupancy_workspace.hpp"

namespace roctomap::mapping {
namespace {

using octomap::OcTreeKey;
using octomap::point3d;
using core::ms_since;
using detail::kBlockBits;
using detail::kBlockWords;
using detail::kMaxVal;
using detail::kWords;
using detail::Retention;
using detail::Workspace;
using detail::classify;
using detail::start_insertion;
using detail::make_block_nodes;  // steps 3a-3c: occupancy_tree_update.cpp
using detail::update_blocks;
using detail::prune_ancestors;

// Each point's ray end and kind (classify), and the grid's extent: two cells
// wider than the rays' end cells on every side (the DDA may step past an end
// cell by rounding; a cell outside sends the scan to the general path).
// Returns the grid's number of blocks.
size_t classify_points(const octomap::OcTree& tree, double max_range, const point3d& origin,
                       const OcTreeKey& key_origin, const float* points_world, size_t n, int threads, Workspace& w,
                       ScanInsertion& ins) {
  w.ends.resize(n);
  w.kind.resize(n);
  int lo[3] = {key_origin[0], key_origin[1], key_origin[2]}, hi[3] = {lo[0], lo[1], lo[2]};
#pragma omp parallel for num_threads(threads) schedule(static) reduction(min : lo[:3]) reduction(max : hi[:3])
  for (size_t i = 0; i < n; ++i) {
    w.kind[i] = classify(tree, origin, max_range, points_world + 3 * i, w.ends[i], ins.point_key[i],
                         ins.point_valid[i]);
    OcTreeKey k;
    if (w.kind[i] && key_checked(tree, w.ends[i], k))
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min<int>(lo[a], k[a]);
        hi[a] = std::max<int>(hi[a], k[a]);
      }
  }
  size_t blocks = 1;
  for (int a = 0; a < 3; ++a) {
    w.b0[a] = std::max(0, lo[a] - 2) >> kBlockBits;
    w.nb[a] = (std::min(2 * kMaxVal - 1, hi[a] + 2) >> kBlockBits) - w.b0[a] + 1;
    blocks *= size_t(w.nb[a]);
  }
  return blocks;
}

// 1. The free cells of every ray and the occupied endpoints, marked in a
// fresh grid of `blocks` blocks. False when a cell falls outside the grid.
bool mark_rays(const octomap::OcTree& tree, const point3d& origin, size_t n, size_t blocks, int threads,
               Workspace& w, const ScanInsertion& ins) {
  // A grid left all zero by the last scan (it clears the blocks it touched)
  // is not cleared again: only grown.
  if (!w.grid_zero) w.grid.assign(w.grid.size(), 0);
  if (w.grid.size() < blocks * kBlockWords) w.grid.resize(blocks * kBlockWords, 0);
  w.grid_zero = false;
  w.blocks = blocks;
  std::atomic<bool> outside{false};
  uint64_t* grid = w.grid.data();
  const auto b0 = w.b0, nb = w.nb;
  const bool shared = threads > 1;
  auto mark = [&](const OcTreeKey& k, int occupied) {
    const unsigned bx = (k[0] >> kBlockBits) - b0[0], by = (k[1] >> kBlockBits) - b0[1],
                   bz = (k[2] >> kBlockBits) - b0[2];
    if (bx >= unsigned(nb[0]) || by >= unsigned(nb[1]) || bz >= unsigned(nb[2])) {
      outside.store(true, std::memory_order_relaxed);
      return;
    }
    const uint32_t c = detail::cell_index(k);
    uint64_t& word = grid[((size_t(bz) * nb[1] + by) * nb[0] + bx) * kBlockWords + occupied * kWords + (c >> 6)];
    const uint64_t bit = uint64_t{1} << (c & 63);
    std::atomic_ref<uint64_t> a(word);
    if (a.load(std::memory_order_relaxed) & bit) return;  // most cells near the sensor: already marked
    if (shared)
      a.fetch_or(bit, std::memory_order_relaxed);
    else
      a.store(a.load(std::memory_order_relaxed) | bit, std::memory_order_relaxed);
  };
#pragma omp parallel for num_threads(threads) schedule(dynamic, 512)
  for (size_t i = 0; i < n; ++i) {
    if (!w.kind[i]) continue;
    // OctoMap's own DDA arithmetic: its rounding decides which cell a ray
    // through a corner visits.
    detail::trace_ray(tree, origin, w.ends[i], [&](const OcTreeKey& k) { mark(k, 0); });
    if (w.kind[i] == 2) mark(ins.point_key[i], 1);
  }
  return !outside.load();
}

// 2. Occupied wins over free; retention clears the free bit of cells occupied
// less than retention_s before `time`. Lists the blocks with updates in
// w.touched, by id, and counts the updates into ins.
void select_updates(const Retention& retention_times, double retention, double time, int threads, Workspace& w,
                    ScanInsertion& ins) {
  const size_t blocks = w.blocks;
  uint64_t* grid = w.grid.data();
  const auto b0 = w.b0, nb = w.nb;
  w.touched_by.resize(threads);
  for (auto& v : w.touched_by) v.clear();
  int64_t occupied_count = 0, free_count = 0, retained = 0;
#pragma omp parallel num_threads(threads) reduction(+ : occupied_count, free_count, retained)
  {
    auto& mine = w.touched_by[omp_get_thread_num()];
#pragma omp for schedule(static)
    for (size_t b = 0; b < blocks; ++b) {
      uint64_t* fw = grid + b * kBlockWords;
      const uint64_t* ow = fw + kWords;
      uint64_t any = 0;
      for (int i = 0; i < kBlockWords; ++i) any |= fw[i];
      if (!any) continue;
      const uint32_t bx = uint32_t(b % nb[0]) + b0[0], by = uint32_t(b / nb[0] % nb[1]) + b0[1],
                     bz = uint32_t(b / nb[0] / nb[1]) + b0[2];
      const uint64_t id = detail::block_id(bx, by, bz);
      const Retention::Block* rb = nullptr;
      if (retention > 0) {
        auto it = retention_times.blocks.find(id);
        if (it != retention_times.blocks.end()) rb = &it->second;
      }
      size_t rank = 0;
      for (int i = 0; i < kWords; ++i) {
        fw[i] &= ~ow[i];
        if (rb) {
          for (uint64_t m = fw[i] & rb->has[i]; m; m &= m - 1) {
            const uint64_t bit = m & (~m + 1);
            const double t_occ = rb->times[rank + std::popcount(rb->has[i] & (bit - 1))];
            if (time < t_occ + retention) {
              fw[i] &= ~bit;
              ++retained;
            }
          }
          rank += std::popcount(rb->has[i]);
        }
        occupied_count += std::popcount(ow[i]);
        free_count += std::popcount(fw[i]);
      }
      mine.push_back({id, uint32_t(b)});
    }
  }
  ins.occupied_updates = occupied_count;
  ins.free_updates = free_count;
  ins.retained = retained;
  auto& touched = w.touched;
  touched.clear();
  for (auto& v : w.touched_by) touched.insert(touched.end(), v.begin(), v.end());
  std::sort(touched.begin(), touched.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
}

// 4. The time of this scan for every cell updated as occupied.
void record_occupied_times(Retention& retention, double time, int threads, Workspace& w) {
  const uint64_t* grid = w.grid.data();
  const auto& touched = w.touched;
  auto& rblocks = w.retention_blocks;
  rblocks.assign(touched.size(), nullptr);
  for (size_t i = 0; i < touched.size(); ++i) {
    const uint64_t* ow = grid + size_t(touched[i].index) * kBlockWords + kWords;
    if (std::any_of(ow, ow + kWords, [](uint64_t x) { return x != 0; })) rblocks[i] = &retention.blocks[touched[i].id];
  }
  size_t added = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 8) reduction(+ : added)
  for (size_t i = 0; i < touched.size(); ++i) {
    if (!rblocks[i]) continue;
    const size_t before = rblocks[i]->times.size();
    rblocks[i]->merge(grid + size_t(touched[i].index) * kBlockWords + kWords, time);
    added += rblocks[i]->times.size() - before;
  }
  retention.cells += added;
}

// 5. The grid back to zero for the next scan: only the blocks with any bit
// (the touched blocks) were written.
void clear_touched(int threads, Workspace& w) {
  uint64_t* grid = w.grid.data();
  const auto& touched = w.touched;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (size_t i = 0; i < touched.size(); ++i)
    std::fill_n(grid + size_t(touched[i].index) * kBlockWords, kBlockWords, uint64_t{0});
  w.grid_zero = true;
}

}  // namespace

void OccupancyMap::insert(const float* points_world, size_t n, const Eigen::Vector3d& origin_d, double time,
                          ScanInsertion* out) {
  ScanInsertion local;
  ScanInsertion& ins = start_insertion(out, local, n);
  const auto t_start = std::chrono::steady_clock::now();
  const point3d origin(float(origin_d.x()), float(origin_d.y()), float(origin_d.z()));
  OcTreeKey key_origin;
  if (!key_checked(*tree_, origin, key_origin)) return insert_general(points_world, n, origin_d, time, out);
  const int threads = omp_in_parallel() ? 1 : std::max(1, omp_get_max_threads());
  Workspace& w = *work_;

  // 1. Rays, marked in a grid around them (a scan too large for the grid, or
  // a ray that leaves it, takes the general path).
  const size_t blocks =
      classify_points(*tree_, config_.max_range, origin, key_origin, points_world, n, threads, w, ins);
  if (blocks > config_.max_grid_blocks) return insert_general(points_world, n, origin_d, time, out);
  if (!mark_rays(*tree_, origin, n, blocks, threads, w, ins))
    return insert_general(points_world, n, origin_d, time, out);
  ins.raycast_ms = ms_since(t_start);
  const auto t_update = std::chrono::steady_clock::now();

  // 2. Occupied wins over free; retention keeps recently occupied cells from
  // being updated as free.
  select_updates(*retention_, config_.retention_s, time, threads, w, ins);
  // 3. The tree: block nodes serially, blocks in parallel, ancestors bottom up.
  make_block_nodes(*tree_, w);
  update_blocks(*tree_, config_, threads, w);
  prune_ancestors(*tree_, w);
  // 4. Retention.
  record_occupied_times(*retention_, time, threads, w);
  clear_touched(threads, w);
  ins.update_ms = ms_since(t_update);
}

}  // namespace roctomap::mapping
