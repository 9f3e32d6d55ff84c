#pragma once
// The cells of a saved semantic map (map.h5, semantic_map_file.cpp) without
// the map: centres, labels, class probabilities, occupancy (from the saved
// tree), last time and frame, observation count. No fusion LSTM is needed and
// the LSTM states (2 KiB a cell) are not read, so a map of a million cells
// opens in a fraction of the memory SemanticMap::load takes (the map viewer).
#include <string>
#include <vector>

#include "mapping/semantic_map.hpp"

namespace roctomap::mapping {

// Every cell with a payload, in key order (as SemanticMap::cells()). data::DataError
// naming the file for a file that is not a semantic map of this format
// version, a bad tree, or cell data out of range.
std::vector<CellView> read_map_cells(const std::string& path, double* resolution);

}  // namespace roctomap::mapping
