// roctomap export: the deployment bundle (mapping/bundle.hpp): detector and
// fusion weights, classes and colours, the class map and every preprocessing
// and map parameter in one HDF5 file.
#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>

#include "data/class_map.hpp"
#include "infer/commands.hpp"
#include "mapping/bundle.hpp"
#include "mapping/detector.hpp"
#include "mapping/mntd.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/weights_io.hpp"
#include "core/classes.hpp"

namespace roctomap::cli {
namespace {

struct ExportOptions {
  std::string detector, fusion, out, class_map;
  mapping::PipelineConfig config;
};

// The built-in SemanticKITTI class map written as YAML (the same table as
// config/class_map_semantickitti.yaml), so a bundle always carries one.
std::string class_map_yaml(const data::ClassMap& cm) {
  auto name = [](int32_t c) { return c == kIgnoreLabel ? std::string("ignore") : class_names().at(c); };
  std::string s = "# the paper's classes from SemanticKITTI ids (learning_map style)\nlearning_map:\n";
  for (const auto& [id, c] : cm.map) s += "  " + std::to_string(id) + ": " + name(c) + "\n";
  return s + "default: " + name(cm.default_class) + "\n";
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw data::DataError(path, "cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void run_export(const ExportOptions& o) {
  // Checked here, where the text is parsed for the runtime.
  const mapping::FusionType fusion = mapping::parse_fusion_type(o.config.fusion);
  mapping::Mntd::parse(o.config.mntd);
  if (fusion != mapping::FusionType::kBayes && o.fusion.empty())
    throw std::invalid_argument("export: --fusion-type " + o.config.fusion + " needs --fusion weights");

  mapping::BundleContents b = mapping::BundleContents::with_default_models(!o.fusion.empty());
  const nn::WeightsMeta detector_meta = nn::load_weights(o.detector, *b.detector_store, b.detector->architecture());
  if (b.fusion) nn::load_weights(o.fusion, *b.fusion_store, b.fusion->architecture());
  if (o.class_map.empty()) {
    b.class_map_yaml = class_map_yaml(data::default_semantickitti_class_map());
  } else {
    data::load_class_map(o.class_map);  // refuses a malformed map now rather than at deployment
    b.class_map_yaml = read_text(o.class_map);
  }
  b.config = o.config;
  // The detector's input frame is the one it was trained with.
  if (const std::optional<bool> frame = mapping::detector_input_of(detector_meta, o.detector))
    b.config.detector.z_from_ground = *frame;
  mapping::write_bundle(o.out, b);
  spdlog::info("wrote {}: detector {}{}, fusion '{}', MNTD {}, cells of {} m", o.out, b.detector->architecture(),
               b.fusion ? ", fusion " + b.fusion->architecture() : std::string(" (no fusion network)"), o.config.fusion,
               o.config.mntd, o.config.occupancy.resolution);
}

}  // namespace

void add_export(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Pack a deployment bundle (HDF5): detector and fusion weights, class names and colours, the\n"
      "class map, every preprocessing and map parameter (JSON) and the architectures, under one\n"
      "bundle format version. tools/load_bundle.py loads it into PyTorch.");
  cmd->add_option("--detector", o->detector, "Detector weights (train detector)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--fusion", o->fusion, "Fusion LSTM weights (train fusion); leave out for a bayes-only bundle")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Bundle file (.h5)")->required();
  cmd->add_option("--class-map", o->class_map, "YAML class map (default: the built-in SemanticKITTI map)")
      ->check(CLI::ExistingFile);
  mapping::PipelineConfig& c = o->config;
  cmd->add_option("--fusion-type", c.fusion, "nap | lstm | bayes")->capture_default_str();
  cmd->add_option("--mntd", c.mntd, "Maximum napping time: 100f, 30s, 5m, 2h, 1d or inf")->capture_default_str();
  cmd->add_option("--resolution", c.occupancy.resolution, "Cell size (m)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-range", c.occupancy.max_range, "Max range of the map's rays (m)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--retention", c.occupancy.retention_s, "Seconds an occupied cell resists clearing")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-points-per-cluster", c.detector.max_points_per_cluster, "Detector input per cluster (0: all)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_flag("!--no-band-merge", c.detector.cluster.merge_across_bands,
                "Cluster each range band alone (the published scheme), as a detector trained with it");
  cmd->add_option("--background-prob", c.detector.unclustered_background_prob,
                  "Background probability of the observation of unclustered points")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->callback([o] { run_export(*o); });
}

}  // namespace roctomap::cli
