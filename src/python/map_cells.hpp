#pragma once
// Cells of a map (mapping::CellView) as a dict of numpy arrays, one row per cell.
#include <optional>
#include <vector>

#include "mapping/semantic_map.hpp"
#include "python/bindings.hpp"

namespace roctomap::python {

// The map's cells in key order; with `since`, only those last observed at or
// after it: a day's predicted map is its cells observed since the day's
// start (pipeline/infer_run.cpp's rule).
std::vector<mapping::CellView> cells_since(const mapping::SemanticMap& map, std::optional<double> since);

// key (M, 3) uint16, centre (M, 3) float64, label (M,) int32, probs (M, 4)
// float32, occupancy (M,) float32, last_time (M,) float64, last_frame (M,)
// int64, observations (M,) int64.
py::dict cells_dict(const std::vector<mapping::CellView>& cells);

}  // namespace roctomap::python
