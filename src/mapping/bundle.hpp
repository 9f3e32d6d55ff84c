#pragma once
// The deployment bundle: everything the mapper needs in one HDF5 file: the
// detector's and the fusion network's weights, the classes with their
// colours, the class map (YAML text), every preprocessing and map parameter
// (JSON text) and the architectures, under one bundle format version. The
// layout is in docs/DESIGN.md ("Deployment bundle"); tools/
// load_bundle.py reads it into PyTorch.
//
//   /                 @format = "roctomap bundle", @bundle_version (int32),
//                     @class_names (string[K]), @class_map_yaml, @config (JSON)
//   /class_colours    uint8 [K, 3]
//   /detector         @architecture, @checksum (uint64, as in weight files)
//     /params/<name>  float32, the weight file's /params datasets
//   /fusion           (absent in a bayes-only bundle) same as /detector
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mapping/detector.hpp"
#include "mapping/occupancy.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/params.hpp"
#include "core/image.hpp"

namespace roctomap::mapping {

// Bumped when the layout changes so that an older reader would misread it.
inline constexpr int kBundleFormatVersion = 1;

// Every parameter of the pipeline besides the weights. Fusion type and MNTD
// are kept as their command-line text ("nap" | "lstm" | "bayes", Mntd::parse's
// syntax) and parsed at the edge.
struct PipelineConfig {
  DetectorConfig detector;
  OccupancyConfig occupancy;  // resolution, max range, retention, hit/miss, clamps
  std::string fusion = "nap";
  std::string mntd = "1d";  // the paper's test setting
};

// The configs as JSON, every field by name; from_json fills a default config
// from an object and throws std::invalid_argument naming the first missing
// or mistyped field.
nlohmann::json pipeline_config_json(const PipelineConfig& c);
PipelineConfig pipeline_config_from_json(const nlohmann::json& j);

struct BundleContents {
  // Models of the default architectures: the stores own the weights. The
  // fusion network is null in a bayes-only bundle.
  std::unique_ptr<nn::ParamStore> detector_store;
  std::unique_ptr<nn::PointNet> detector;
  std::unique_ptr<nn::ParamStore> fusion_store;
  std::unique_ptr<nn::FusionLstm> fusion;

  std::vector<std::string> class_names;  // in output order
  std::vector<Rgb> class_colours;        // one per class
  std::string class_map_yaml;            // the class map file's text
  PipelineConfig config;

  // Zero-initialised models of the default architectures (fusion only when
  // with_fusion), the project's classes and colours (class_colour) and a
  // default config. Fill the stores (load_weights, copy_values_from) next.
  static BundleContents with_default_models(bool with_fusion);
};

// Atomic. std::invalid_argument for contents without a detector, or class
// names and colours of different lengths.
void write_bundle(const std::string& path, const BundleContents& contents);

// Builds the models of the default architectures and fills their stores;
// data::DataError naming the file for an unreadable or foreign file, another
// bundle version, an architecture other than the runtime's, missing or
// misshapen parameters, a checksum mismatch, or an invalid config.
BundleContents read_bundle(const std::string& path);

}  // namespace roctomap::mapping
