// Reads the format of semantic_map_file.cpp (docs/DESIGN.md, "Semantic map"):
// the root attributes, /occupancy/* and /cells/* except /cells/state.
#include "mapping/semantic_map_cells.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/hdf5_io.hpp"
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
    const hsize_t n = core::dataset_length(f, "/cells/keys");
    std::vector<uint64_t> keys(n);
    std::vector<float> probs(n * kClasses);
    std::vector<double> last_time(n);
    std::vector<int64_t> last_frame(n), observations(n);
    core::read_dataset(f, "/cells/keys", {n}, keys.data());
    core::read_dataset(f, "/cells/probs", {n, kClasses}, probs.data());
    core::read_dataset(f, "/cells/last_time", {n}, last_time.data());
    core::read_dataset(f, "/cells/last_frame", {n}, last_frame.data());
    core::read_dataset(f, "/cells/observations", {n}, observations.data());
    std::vector<CellView> cells(n);
    const octomap::OcTree& t = occupancy.tree();
    for (size_t i = 0; i < n; ++i) {
      if (keys[i] >> 48) f.fail("cell key " + std::to_string(keys[i]) + " is not an OcTree key");
      if (!std::isfinite(last_time[i]) || observations[i] < 0)
        f.fail("cell " + std::to_string(i) + " has a non-finite time or a negative observation count");
      CellView& c = cells[i];
      c.key = OccupancyMap::unpack(keys[i]);
      const octomap::point3d p = t.keyToCoord(c.key);
      c.centre = Eigen::Vector3d(p.x(), p.y(), p.z());
      float best = -1;
      for (hsize_t k = 0; k < kClasses; ++k) {
        const float v = probs[i * kClasses + k];
        if (!(v >= 0.0f && v <= 1.0f))
          f.fail("the class probabilities of cell " + std::to_string(i) + " are not in [0, 1]");
        c.probs[k] = v;
        if (v > best) best = v, c.label = static_cast<int32_t>(k);
      }
      const octomap::OcTreeNode* node = t.search(c.key);
      c.occupancy = node ? static_cast<float>(node->getOccupancy()) : 0.0f;
      c.last_time = last_time[i];
      c.last_frame = last_frame[i];
      c.observations = observations[i];
    }
    std::sort(cells.begin(), cells.end(), [](const CellView& a, const CellView& b) {
      return OccupancyMap::pack(a.key) < OccupancyMap::pack(b.key);
    });
    *resolution = oc.resolution;
    return cells;
  });
}

}  // namespace roctomap::mapping
