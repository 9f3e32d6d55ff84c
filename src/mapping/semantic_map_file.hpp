#pragma once
// Private to SemanticMap: the map's HDF5 file (semantic_map_file.cpp), kept
// apart from the runtime (semantic_map.cpp). SemanticMap::save and load hand
// over the parts of the map the file holds beyond its public accessors.
#include <memory>
#include <string>

#include <cstdint>
#include <vector>

#include "core/hdf5_io.hpp"
#include "mapping/cell_store.hpp"
#include "mapping/semantic_map.hpp"

namespace roctomap::mapping::map_file {

// A map's occupancy and payload store, which load() fills.
struct MapParts {
  OccupancyMap& occupancy;
  CellStore& store;
};
using PartsOf = MapParts (*)(SemanticMap& map);

void save(const std::string& path, const SemanticMap& map, const nn::FusionLstm* lstm, const CellStore& store);
std::unique_ptr<SemanticMap> load(const std::string& path, const nn::FusionLstm* lstm, PartsOf parts_of);

// The /cells columns but the LSTM states, checked cell by cell (an OcTree
// key, probabilities in [0, 1], a finite time, a non-negative count): shared
// with read_map_cells (semantic_map_cells.cpp), which reads maps without an LSTM.
struct CellColumns {
  std::vector<uint64_t> keys;          // [n] packed OcTree keys
  std::vector<float> probs;            // [n, kNumClasses]
  std::vector<double> last_time;       // [n]
  std::vector<int64_t> last_frame, observations;  // [n]
  size_t size() const { return keys.size(); }
};
CellColumns read_cell_columns(const core::Hdf5File& f);

}  // namespace roctomap::mapping::map_file
