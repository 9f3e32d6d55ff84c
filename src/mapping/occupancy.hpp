#pragma once
// Occupancy of the Recurrent-OctoMap (Sec. III-C): OctoMap's log-odds update
// with ray casting, on an octomap::OcTree. The insertion path is ours and
// faster than OcTree::insertPointCloud (see occupancy_insert.cpp and
// docs/DESIGN.md): with retention_s = 0 it gives exactly the tree that
// insertPointCloud(cloud, origin, max_range, lazy_eval=false, discretize=false)
// gives (tested).
//
// Retention (Sec. III-C: "a minimum time period for objects to remain in the
// map"): a cell observed occupied at time t is not updated as free by rays that
// pass through it before t + retention_s, so a pedestrian who walked by stays
// in the map for five minutes.
#include <octomap/OcTree.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace roctomap::mapping {

namespace detail {
struct Retention;  // last-occupied times by 16^3-cell block (occupancy_detail.hpp)
struct Workspace;  // the scan grid and the per-thread tree updaters (occupancy_workspace.hpp)
}  // namespace detail

struct OccupancyConfig {
  double resolution = 0.4;  // m (the paper's)
  double max_range = 60.0;  // m; a longer ray clears up to here and marks nothing (OctoMap's rule)
  // OctoMap's defaults (OcTree's constructor): hit 0.7, miss 0.4, clamping 0.1192 / 0.971.
  double prob_hit = 0.7, prob_miss = 0.4;
  double clamp_min = 0.1192, clamp_max = 0.971;
  double retention_s = 300.0;  // seconds; 0: plain OctoMap behaviour
  // A scan is marked in a dense bit grid of 16^3-cell blocks around its rays
  // (occupancy_insert.cpp); a scan that needs more blocks than this takes the general,
  // slower path (same result).
  size_t max_grid_blocks = 32768;  // 1 KiB each
};

// What one scan did to the map.
struct ScanInsertion {
  // [n] the endpoint cell of each point, and whether the point was inserted as
  // an endpoint (finite and within max_range of the origin).
  std::vector<octomap::OcTreeKey> point_key;
  std::vector<uint8_t> point_valid;
  int64_t occupied_updates = 0;  // distinct cells updated as occupied
  int64_t free_updates = 0;      // distinct cells updated as free
  int64_t retained = 0;          // free updates skipped by retention
  double raycast_ms = 0, update_ms = 0;
};

// OcTree::coordToKeyChecked without its undefined behaviour: OctoMap casts
// resolution_factor * coordinate to int before the range check, which is
// undefined for NaN and for coordinates far outside the tree (a corrupt
// file's 1e30). The same key and answer as OctoMap's for every coordinate
// it handles; false for the others.
inline bool key_checked(const octomap::OcTree& tree, double x, double y, double z, octomap::OcTreeKey& key) {
  const double limit = tree.getResolution() * 32768.0;  // half the tree's extent (16-bit keys)
  if (!(std::abs(x) < limit && std::abs(y) < limit && std::abs(z) < limit)) return false;
  return tree.coordToKeyChecked(x, y, z, key);
}
inline bool key_checked(const octomap::OcTree& tree, const octomap::point3d& p, octomap::OcTreeKey& key) {
  return key_checked(tree, p.x(), p.y(), p.z(), key);  // coordToKeyChecked(point3d) widens to double too
}

// Checks that bytes are one whole OcTree .ot stream (OctoMap's header, id
// OcTree, then exactly the header's number of nodes, none below depth 16,
// finite log-odds, nothing after the last node) before libOctomap parses it:
// its reader recurses on an uninitialised byte at the end of a truncated
// stream. std::runtime_error saying what is wrong.
void check_tree_stream(const std::string& bytes);

class OccupancyMap {
 public:
  explicit OccupancyMap(const OccupancyConfig& config = {});
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  // Inserts one scan: points_world [n, 3] in the world frame, the sensor origin
  // in the world frame, the scan's time (for retention). Non-finite points are
  // skipped (point_valid = 0). Parallel with OpenMP.
  void insert(const float* points_world, size_t n, const Eigen::Vector3d& origin, double time,
              ScanInsertion* out);

  const OccupancyConfig& config() const { return config_; }
  octomap::OcTree& tree() { return *tree_; }
  const octomap::OcTree& tree() const { return *tree_; }
  bool occupied(const octomap::OcTreeKey& key) const;  // a node exists and is occupied
  // Time the cell was last updated as occupied, or -inf.
  double last_occupied(const octomap::OcTreeKey& key) const;
  size_t memory_bytes() const;  // tree plus retention bookkeeping

  // Serialisation (occupancy_file.cpp): the tree as OctoMap's full .ot stream (float log-odds,
  // lossless; writeBinary would keep only free/occupied bits) and the
  // retention times as packed keys and times.
  void write(std::ostream& tree_stream, std::vector<uint64_t>* keys, std::vector<double>* times) const;
  // read() checks the stream with check_tree_stream() first.
  void read(std::istream& tree_stream, const std::vector<uint64_t>& keys, const std::vector<double>& times);

  static uint64_t pack(const octomap::OcTreeKey& k) {
    return uint64_t{k[0]} | uint64_t{k[1]} << 16 | uint64_t{k[2]} << 32;
  }
  static octomap::OcTreeKey unpack(uint64_t v) {
    return octomap::OcTreeKey(static_cast<uint16_t>(v), static_cast<uint16_t>(v >> 16),
                              static_cast<uint16_t>(v >> 32));
  }

 private:
  // The same result without the scan grid: OctoMap's key sets, then
  // updateNode per key (occupancy_general.cpp).
  void insert_general(const float* points_world, size_t n, const Eigen::Vector3d& origin, double time,
                      ScanInsertion* out);

  OccupancyConfig config_;
  std::unique_ptr<octomap::OcTree> tree_;
  std::unique_ptr<detail::Retention> retention_;
  std::unique_ptr<detail::Workspace> work_;
};

}  // namespace roctomap::mapping
