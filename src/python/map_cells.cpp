// A map's cells as numpy arrays (SemanticMap.cells).
#include <octomap/OcTree.h>

#include "python/bindings.hpp"
#include "python/map_cells.hpp"

namespace roctomap::python {

std::vector<mapping::CellView> cells_since(const mapping::SemanticMap& map, std::optional<double> since) {
  std::vector<mapping::CellView> cells = map.cells();
  if (since) std::erase_if(cells, [&](const mapping::CellView& c) { return c.last_time < *since; });
  return cells;
}

py::dict cells_dict(const std::vector<mapping::CellView>& cells) {
  const size_t n = cells.size();
  std::vector<uint16_t> key(3 * n);
  std::vector<double> centre(3 * n), last_time(n);
  std::vector<int32_t> label(n);
  std::vector<float> probs(4 * n), occupancy(n);
  std::vector<int64_t> last_frame(n), observations(n);
  for (size_t i = 0; i < n; ++i) {
    const mapping::CellView& c = cells[i];
    for (size_t k = 0; k < 3; ++k) {
      key[3 * i + k] = c.key[static_cast<unsigned>(k)];
      centre[3 * i + k] = c.centre[static_cast<Eigen::Index>(k)];
    }
    for (size_t k = 0; k < 4; ++k) probs[4 * i + k] = c.probs[k];
    label[i] = c.label;
    occupancy[i] = c.occupancy;
    last_time[i] = c.last_time;
    last_frame[i] = c.last_frame;
    observations[i] = c.observations;
  }
  const auto m = static_cast<py::ssize_t>(n);
  py::dict d;
  d["key"] = take(std::move(key), {m, 3});
  d["centre"] = take(std::move(centre), {m, 3});
  d["label"] = take(std::move(label));
  d["probs"] = take(std::move(probs), {m, 4});
  d["occupancy"] = take(std::move(occupancy));
  d["last_time"] = take(std::move(last_time));
  d["last_frame"] = take(std::move(last_frame));
  d["observations"] = take(std::move(observations));
  return d;
}

}  // namespace roctomap::python
