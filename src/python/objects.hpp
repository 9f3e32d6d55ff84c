#pragma once
// The C++ objects behind the module's Python classes that several binding
// files use: the networks (a SemanticMap keeps its fusion network alive) and
// the map with its frame counter.
#include <cstdint>
#include <memory>

#include "mapping/detector.hpp"
#include "mapping/semantic_map.hpp"
#include "pipeline/mapping_models.hpp"

namespace roctomap::python {

using DetectorPtr = std::shared_ptr<mapping::Detector>;           // roctomap.Detector
using FusionPtr = std::shared_ptr<pipeline::FusionModel>;         // roctomap.FusionLstm
using DetectionPtr = std::shared_ptr<mapping::ScanDetection>;     // roctomap.Detection

// roctomap.SemanticMap: the map, the fusion network it uses, and the run
// frame of the next scan (frames count over the whole run).
struct PyMap {
  std::unique_ptr<mapping::SemanticMap> map;
  FusionPtr fusion;
  int64_t next_frame = 0;
};

}  // namespace roctomap::python
