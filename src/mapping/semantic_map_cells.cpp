// Reads the format of semantic_map_file.cpp (docs/DESIGN.md, "Semantic map"):
// the root attributes, /occupancy/* and /cells/* except /cells/state.
#include "mapping/semantic_map_cells.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/hdf5_io.hpp"
#include "mapping/semantic_map_file.hpp"
#include "data/types.hpp"

namespace roctomap::mapping {

std::vector<CellView> read_map_cells(const std::string& path, double* resolution) {
  core::QuietHdf5 quiet;
  return core::rethrow_as<data::DataError>([&] {
    const core::Hdf5File f = core::open_file(path);
    if (!core::has_attr(f, "/", "format") || core::read_attr_string(f, "/", "format") != "roctomap-semantic-map")
      f.fail("not a semantic map (no attribute format = 'roctomap-semantic-map')");
    if (const int64_t v = core::read_attr_int(f, "/", "format_version"); v != 1)
      f.fail("format version " + std::to_string(v) + ", this build reads version 1");
    OccupancyConfig oc;
    oc.resolution = core::read_attr_f64(f, "/", "resolution");
    if (!(oc.resolution > 0 && std::isfinite(oc.resolution))) f.fail("the resolution is not positive");

    // Occupancy: the tree stream (retention times do not matter here).
    const hsize_t tree_bytes = core::dataset_length(f, "/occupancy/tree");
    std::string tree(tree_bytes, '\0');
    core::read_dataset(f, "/occupancy/tree", {tree_bytes}, reinterpret_cast<uint8_t*>(tree.data()));
    OccupancyMap occupancy(oc);
    try {
      std::istringstream in(tree);
      occupancy.read(in, {}, {});
    } catch (const std::exception& e) {
      f.fail(std::string("bad occupancy tree: ") + e.what());
    }
    if (occupancy.tree().getResolution() != oc.resolution) f.fail("the tree's resolution differs from the map's");

    constexpr hsize_t kClasses = std::tuple_size_v<decltype(CellView::probs)>;
    const map_file::CellColumns columns = map_file::read_cell_columns(f);
    const size_t n = columns.size();
    std::vector<CellView> cells(n);
    const octomap::OcTree& t = occupancy.tree();
    for (size_t i = 0; i < n; ++i) {
      CellView& c = cells[i];
      c.key = OccupancyMap::unpack(columns.keys[i]);
      const octomap::point3d p = t.keyToCoord(c.key);
      c.centre = Eigen::Vector3d(p.x(), p.y(), p.z());
      float best = -1;
      for (hsize_t k = 0; k < kClasses; ++k) {
        const float v = columns.probs[i * kClasses + k];
        c.probs[k] = v;
        if (v > best) best = v, c.label = static_cast<int32_t>(k);
      }
      const octomap::OcTreeNode* node = t.search(c.key);
      c.occupancy = node ? static_cast<float>(node->getOccupancy()) : 0.0f;
      c.last_time = columns.last_time[i];
      c.last_frame = columns.last_frame[i];
      c.observations = columns.observations[i];
    }
    std::sort(cells.begin(), cells.end(), [](const CellView& a, const CellView& b) {
      return OccupancyMap::pack(a.key) < OccupancyMap::pack(b.key);
    });
    *resolution = oc.resolution;
    return cells;
  });
}

}  // namespace roctomap::mapping
