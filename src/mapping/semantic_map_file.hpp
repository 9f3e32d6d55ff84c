#pragma once
// Private to SemanticMap: the map's HDF5 file (semantic_map_file.cpp), kept
// apart from the runtime (semantic_map.cpp). SemanticMap::save and load hand
// over the parts of the map the file holds beyond its public accessors.
#include <memory>
#include <string>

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

}  // namespace roctomap::mapping::map_file
