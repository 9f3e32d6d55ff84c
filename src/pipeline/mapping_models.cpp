#include "pipeline/mapping_models.hpp"

#include "nn/weights_io.hpp"

namespace roctomap::pipeline {

MappingModels models_from_bundle(const mapping::BundleContents& bundle) {
  MappingModels m;
  m.detector = std::make_unique<mapping::Detector>(bundle.config.detector);
  m.detector->store().copy_values_from(*bundle.detector_store);
  if (bundle.fusion) {
    m.fusion.store = std::make_unique<nn::ParamStore>();
    m.fusion.lstm = std::make_unique<nn::FusionLstm>(*m.fusion.store);
    m.fusion.store->copy_values_from(*bundle.fusion_store);
  }
  return m;
}

std::unique_ptr<mapping::Detector> load_detector(const std::string& path, const mapping::DetectorConfig& config) {
  return std::make_unique<mapping::Detector>(path, config);
}

FusionModel load_fusion(const std::string& path) {
  FusionModel f;
  if (path.empty() || path == "none") return f;
  f.store = std::make_unique<nn::ParamStore>();
  f.lstm = std::make_unique<nn::FusionLstm>(*f.store);
  nn::load_weights(path, *f.store, f.lstm->architecture());
  return f;
}

mapping::SemanticMapConfig map_config_from(const mapping::PipelineConfig& config) {
  mapping::SemanticMapConfig map;
  map.occupancy = config.occupancy;
  map.fusion = mapping::parse_fusion_type(config.fusion);
  map.mntd = mapping::Mntd::parse(config.mntd);
  return map;
}

}  // namespace roctomap::pipeline
