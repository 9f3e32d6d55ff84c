#pragma once
// The networks a mapping run uses, from a deployment bundle or from the
// separate weight files: what `roctomap infer` loads and what the Python
// module's load_bundle / Detector / FusionLstm give.
#include <memory>
#include <string>

#include "mapping/bundle.hpp"
#include "mapping/detector.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"

namespace roctomap::pipeline {

struct FusionModel {
  std::unique_ptr<nn::ParamStore> store;  // owns the weights; `lstm` refers to it
  std::unique_ptr<nn::FusionLstm> lstm;
};

struct MappingModels {
  std::unique_ptr<mapping::Detector> detector;
  FusionModel fusion;  // lstm null: no fusion network (bayes only)
};

// The bundle's detector (with the bundle's detector config) and fusion
// network (none in a bayes-only bundle), copied out of `bundle`.
MappingModels models_from_bundle(const mapping::BundleContents& bundle);

// Detector weights (roctomap train detector) and fusion weights (roctomap
// train fusion); fusion_path "" or "none": no fusion network.
// nn::WeightsError naming the file for a missing file, another architecture,
// missing or misshapen parameters or a checksum mismatch.
std::unique_ptr<mapping::Detector> load_detector(const std::string& path,
                                                 const mapping::DetectorConfig& config = {});
FusionModel load_fusion(const std::string& path);

// The map settings a bundle carries (occupancy, fusion type, MNTD);
// std::invalid_argument for a fusion type or MNTD that does not parse.
mapping::SemanticMapConfig map_config_from(const mapping::PipelineConfig& config);

}  // namespace roctomap::pipeline
