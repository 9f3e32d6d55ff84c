// roctomap infer ...: the semantic map of a sequence of days.
#include <spdlog/spdlog.h>

#include <memory>

#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "infer/commands.hpp"
#include "mapping/bundle.hpp"
#include "pipeline/infer_run.hpp"
#include "pipeline/mapping_models.hpp"

namespace roctomap::cli {
namespace {

struct InferOptions {
  std::string data, days = "all", out, model, detector, fusion, fusion_type = "nap", mntd = "1d", load_map;
  double resolution = 0.4, max_range = 60.0, retention = 300.0;
  size_t scan_stride = 1;
  bool exports = true, progress = true, resume = false;
  bool set_resolution = false, set_max_range = false, set_retention = false, set_fusion_type = false, set_mntd = false;
};

void run_infer_command(const InferOptions& o) {
  mapping::SemanticMapConfig map;
  map.fusion = mapping::parse_fusion_type(o.fusion_type);
  map.mntd = mapping::Mntd::parse(o.mntd);
  map.occupancy.resolution = o.resolution;
  map.occupancy.max_range = o.max_range;
  map.occupancy.retention_s = o.retention;

  pipeline::MappingModels models;
  if (!o.model.empty()) {
    if (!o.detector.empty() || !o.fusion.empty())
      throw CLI::ValidationError("--model", "give either a bundle (--model) or --detector/--fusion, not both");
    const mapping::BundleContents bundle = mapping::read_bundle(o.model);
    models = pipeline::models_from_bundle(bundle);
    // The bundle's settings, unless given on the command line.
    const mapping::SemanticMapConfig given = map;
    map = pipeline::map_config_from(bundle.config);
    if (o.set_resolution) map.occupancy.resolution = given.occupancy.resolution;
    if (o.set_max_range) map.occupancy.max_range = given.occupancy.max_range;
    if (o.set_retention) map.occupancy.retention_s = given.occupancy.retention_s;
    if (o.set_fusion_type) map.fusion = given.fusion;
    if (o.set_mntd) map.mntd = given.mntd;
    spdlog::info("bundle {}: detector{}, {} fusion, MNTD {}", o.model, models.fusion.lstm ? " and fusion LSTM" : "",
                 mapping::fusion_type_name(map.fusion), map.mntd.str());
  } else {
    if (o.detector.empty()) throw CLI::ValidationError("--detector", "a detector weight file (or --model BUNDLE) is required");
    models.detector = pipeline::load_detector(o.detector);
    models.fusion = pipeline::load_fusion(o.fusion);
  }
  pipeline::InferConfig cfg;
  cfg.data_root = o.data;
  cfg.days = data::parse_day_list(o.days, data::list_sequences(o.data));
  cfg.scan_stride = o.scan_stride;
  cfg.load_map = o.load_map;
  cfg.progress = o.progress;
  cfg.resume = o.resume;
  pipeline::MapOutput out{mapping::fusion_type_name(map.fusion), map, o.out, true, o.exports};
  spdlog::info("mapping {} day(s) of {} with {} fusion (MNTD {}) into {}", cfg.days.size(), o.data,
               out.name, map.mntd.str(), o.out);
  const pipeline::InferSummary s = pipeline::run_infer(cfg, *models.detector, models.fusion.lstm.get(), {out});
  spdlog::info("{} scans in {:.1f} s; median per scan {:.1f} ms (ground {:.1f}, clustering {:.1f}, network {:.1f}, "
               "insertion {:.1f}, pooling {:.1f}, fusion {:.1f}); {} cells, {:.1f} MiB",
               s.scans, s.seconds, s.median.total_ms, s.median.ground_ms, s.median.cluster_ms, s.median.network_ms,
               s.median.insert_ms, s.median.pooling_ms, s.median.fusion_ms, s.map_cells[0], s.map_bytes[0] / 1048576.0);
}

}  // namespace

void add_infer(CLI::App& app) {
  auto o = std::make_shared<InferOptions>();
  CLI::App* cmd = app.add_subcommand(
      "infer",
      "Build the semantic map of the listed days in order: detection, occupancy, per-cell pooling and\n"
      "fusion (Nap-LSTM, LSTM without napping, or Bayesian update). Writes per day OUT/days/SS/cells.ply\n"
      "and bev.png and the map so far, map.h5 (load it with --load-map to continue with later days, or\n"
      "--resume an interrupted run), and at the end map.ot (octovis), map.ply and timing.csv");
  cmd->add_option("--data", o->data, "SemanticKITTI-layout dataset root")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--days", o->days, "Days (sequences) in order: 08-14, 01,03, all")->capture_default_str();
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--model", o->model, "Deployment bundle (roctomap export): detector, fusion and settings");
  cmd->add_option("--detector", o->detector, "Detector weights (roctomap train detector)");
  cmd->add_option("--fusion", o->fusion, "Fusion weights (roctomap train fusion), or none for bayes");
  cmd->add_option("--fusion-type", o->fusion_type, "nap | lstm | bayes")
      ->capture_default_str()->check(CLI::IsMember({"nap", "lstm", "bayes"}));
  cmd->add_option("--mntd", o->mntd, "Maximum napping time: 100f (frames), 30s, 2h, 1d, inf")->capture_default_str();
  cmd->add_option("--load-map", o->load_map, "Continue from a saved map (map.h5)")->check(CLI::ExistingFile);
  cmd->add_option("--resolution", o->resolution, "Cell size (m)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-range", o->max_range, "Ray length limit (m)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--retention", o->retention, "Seconds an occupied cell stays when rays pass through it")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--scan-stride", o->scan_stride, "Map every k-th scan")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag("!--no-exports", o->exports, "Write only the per-day cells and map.h5 (no PNG, .ot, map.ply)");
  cmd->add_flag("--resume", o->resume,
                "Continue an interrupted run from OUT/map.h5 and OUT/progress.json (saved after every day)");
  cmd->add_flag("!--quiet", o->progress, "No progress bar");
  cmd->callback([o, cmd] {
    o->set_resolution = cmd->count("--resolution") > 0;
    o->set_max_range = cmd->count("--max-range") > 0;
    o->set_retention = cmd->count("--retention") > 0;
    o->set_fusion_type = cmd->count("--fusion-type") > 0;
    o->set_mntd = cmd->count("--mntd") > 0;
    try {
      run_infer_command(*o);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError(e.what());
    }
  });
}

}  // namespace roctomap::cli
