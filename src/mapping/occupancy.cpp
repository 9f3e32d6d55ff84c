// Occupancy of the Recurrent-OctoMap (Sec. III-C): the map's tree, its
// retention times and the questions asked of them. The insertion is in
// occupancy_insert.cpp, the file I/O in occupancy_file.cpp; what they share
// in occupancy_detail.hpp and occupancy_workspace.hpp.
#include "mapping/occupancy.hpp"

#include <limits>
#include <memory>

#include "mapping/occupancy_detail.hpp"
#include "mapping/occupancy_workspace.hpp"

namespace roctomap::mapping {

OccupancyMap::OccupancyMap(const OccupancyConfig& config)
    : config_(config),
      tree_(std::make_unique<octomap::OcTree>(config.resolution)),
      retention_(std::make_unique<detail::Retention>()),
      work_(std::make_unique<detail::Workspace>()) {
  detail::set_parameters(*tree_, config_);
}

OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

bool OccupancyMap::occupied(const octomap::OcTreeKey& key) const {
  const octomap::OcTreeNode* node = tree_->search(key);
  return node && tree_->isNodeOccupied(node);
}

double OccupancyMap::last_occupied(const octomap::OcTreeKey& key) const {
  const double* t = retention_->find(key);
  return t ? *t : -std::numeric_limits<double>::infinity();
}

size_t OccupancyMap::memory_bytes() const {
  size_t bytes = tree_->memoryUsage() + retention_->blocks.bucket_count() * sizeof(void*);
  for (const auto& [id, b] : retention_->blocks)
    bytes += sizeof(id) + sizeof(b) + 2 * sizeof(void*) + b.times.capacity() * sizeof(double);
  return bytes;
}

}  // namespace roctomap::mapping
