#include "pipeline/experiment_stages.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "mapping/detector.hpp"
#include "mapping/mntd.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/weights_io.hpp"
#include "pipeline/eval_maps_job.hpp"
#include "pipeline/ground_truth_job.hpp"
#include "pipeline/infer_run.hpp"
#include "pipeline/train_detector_job.hpp"
#include "pipeline/train_fusion_job.hpp"
#include "train/detector_eval.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string sweep_name(const std::string& mntd) { return "nap_mntd_" + mntd; }
bool is_test_mntd(const ExperimentConfig& c, const std::string& mntd) {
  return mapping::Mntd::parse(mntd).str() == mapping::Mntd::parse(c.mntd).str();
}

std::vector<MapOutput> map_outputs(const ExperimentConfig& c, const std::string& maps_dir, double resolution) {
  std::vector<MapOutput> out;
  const auto add = [&](const std::string& name, mapping::FusionType type, const std::string& mntd, bool full) {
    MapOutput o;
    o.name = name;
    o.config.occupancy.resolution = resolution;
    o.config.fusion = type;
    o.config.mntd = mapping::Mntd::parse(mntd);
    o.config.state_precision = mapping::parse_state_precision(c.state_precision);
    o.out_dir = (fs::path(maps_dir) / name).string();
    o.save_map = full;
    o.write_exports = full;
    out.push_back(o);
  };
  add("nap", mapping::FusionType::kNap, c.mntd, true);
  add("lstm", mapping::FusionType::kLstm, c.mntd, true);
  add("bayes", mapping::FusionType::kBayes, c.mntd, true);
  for (const std::string& m : c.mntd_sweep)
    if (!is_test_mntd(c, m)) add(sweep_name(m), mapping::FusionType::kNap, m, false);
  return out;
}

json evaluate_method(const ExperimentConfig& c, const std::string& method_dir, const std::string& gt_dir) {
  EvalMapsJob job;
  job.pred_dir = method_dir;
  job.days = c.test_days;
  job.ground_truth.dir = gt_dir;
  return run_eval_maps(job).scores;
}

}  // namespace

const std::vector<ExperimentMethod>& experiment_methods() {
  static const std::vector<ExperimentMethod> m{{"nap", "Recurrent-OctoMap (Nap-LSTM)"},
                                               {"lstm", "Recurrent-OctoMap- (LSTM, no napping)"},
                                               {"bayes", "Bayesian update"}};
  return m;
}

std::string sweep_dir(const ExperimentConfig& c, const std::string& maps_dir, const std::string& mntd) {
  return (fs::path(maps_dir) / (is_test_mntd(c, mntd) ? "nap" : sweep_name(mntd))).string();
}

sim::SimConfig experiment_sim_config(const ExperimentConfig& c) {
  sim::SimConfig s = sim::preset(c.preset);
  s.days = c.sim_days;
  s.seed = c.seed;
  if (c.sim_scans_per_day > 0) s.scans_per_day = c.sim_scans_per_day;
  if (c.sim_azimuth_steps > 0) s.sensor.azimuth_steps = c.sim_azimuth_steps;
  s.bev_days = {};
  s.force = true;
  return s;
}

json pretrain_detector_stage(const ExperimentConfig& c, const std::string& dir, bool resume) {
  TrainDetectorJob job;
  job.train = c.pretrain;
  job.train.out_dir = dir;
  job.train.progress = c.progress;
  job.train.resume = resume;
  job.kitti_dir = c.kitti_dir;
  job.kitti_frames = c.kitti_frames;
  job.mix_sim_per_class = c.kitti_dir.empty() ? 0 : c.pretrain_mix_sim;
  job.per_class = c.pretrain_per_class;
  job.mapping.detector.z_from_ground = c.z_from_ground;
  job.val_fraction = 0.2f;  // the first fifth of the clusters
  const TrainDetectorResult r = run_train_detector(job);
  return {{"samples", r.samples}, {"val_accuracy", r.val.accuracy}, {"val_mean_accuracy", r.val.mean_accuracy}};
}

json finetune_detector_stage(const ExperimentConfig& c, const std::string& root, const std::string& pretrained,
                             const std::string& dir, bool resume) {
  TrainDetectorJob job;
  job.train = c.finetune;
  job.train.out_dir = dir;
  job.train.progress = c.progress;
  job.train.resume = resume;
  job.init = pretrained;
  job.val_fraction = 0.2f;
  job.data_root = root;
  job.days = c.train_days;
  job.mapping.scan_stride = static_cast<int>(c.finetune_scan_stride);
  job.mapping.detector.z_from_ground = c.z_from_ground;
  const TrainDetectorResult r = run_train_detector(job);
  return {{"samples", r.samples}, {"samples_per_class", r.mapping.samples_per_class},
          {"val_accuracy", r.val.accuracy}, {"val_mean_accuracy", r.val.mean_accuracy}};
}

json ground_truth_stage(const std::string& root, const std::vector<std::string>& days, const std::string& dir,
                        double resolution) {
  json counts = json::object();
  GroundTruthSource source;
  source.data_root = root;
  for (const std::string& day : days) {
    const mapping::GroundTruthMap gt = day_ground_truth(source, day, resolution).map;
    mapping::save_ground_truth((fs::path(dir) / (day + ".ply")).string(), gt);
    counts[day] = gt.cells_per_label();
  }
  return counts;
}

json train_fusion_stage(const ExperimentConfig& c, const std::string& root, const std::string& detector,
                        const std::string& gt_dir, const std::string& dir, bool resume) {
  TrainFusionJob job;
  job.data_root = root;
  job.days = c.train_days;
  job.detector = detector;
  job.ground_truth.dir = gt_dir;
  job.recorder.seed = c.seed;
  if (c.background_fraction >= 0) job.recorder.background_fraction = c.background_fraction;
  job.val_fraction = 0.1;
  job.train = c.fusion;
  job.train.out_dir = dir;
  job.train.resume = resume;
  job.train.progress = c.progress;
  job.train.seed = c.seed;
  const TrainFusionResult r = run_train_fusion(job);
  const ObservationStats& os = r.observations;
  const FusionEpoch& best = r.train.history.at(static_cast<size_t>(std::max(1, r.train.best_epoch) - 1));
  return {{"sequences", os.sequences},
          {"object_sequences", os.object_sequences},
          {"observations", os.observations},
          {"targets", os.targets},
          {"epochs", r.train.history.size()},
          {"best_epoch", r.train.best_epoch},
          {"stopped_early", r.train.stopped_early},
          {"val_accuracy", best.val_accuracy},
          {"val_mean_accuracy", best.val_mean_accuracy}};
}

json map_test_days_stage(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& test_days,
                         const std::string& detector_path, const std::string& fusion_path, const std::string& maps_dir,
                         double resolution) {
  const mapping::Detector detector(detector_path);
  nn::ParamStore store;
  nn::FusionLstm lstm(store);
  nn::load_weights(fusion_path, store, lstm.architecture());
  InferConfig ic;
  ic.data_root = root;
  ic.days = test_days;
  ic.scan_stride = c.test_scan_stride;
  ic.progress = c.progress;
  const InferSummary s = run_infer(ic, detector, &lstm, map_outputs(c, maps_dir, resolution));
  return {{"scans", s.scans},
          {"seconds", s.seconds},
          {"median_ms", {{"ground", s.median.ground_ms}, {"clustering", s.median.cluster_ms},
                         {"network", s.median.network_ms}, {"insertion", s.median.insert_ms},
                         {"pooling", s.median.pooling_ms}, {"fusion", s.median.fusion_ms},
                         {"total", s.median.total_ms}}},
          {"cells", s.map_cells[0]},
          {"bytes", s.map_bytes[0]}};
}

json evaluate_stage(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& test_days,
                    const std::string& detector_path, const std::string& maps_dir, const std::string& gt_dir) {
  json report = {{"methods", json::object()}, {"mntd_sweep", json::array()}, {"settings", experiment_settings_json(c)}};
  for (const ExperimentMethod& m : experiment_methods())
    report["methods"][m.key] = evaluate_method(c, (fs::path(maps_dir) / m.key).string(), gt_dir);
  for (const std::string& mntd : c.mntd_sweep) {
    const json e = evaluate_method(c, sweep_dir(c, maps_dir, mntd), gt_dir);
    report["mntd_sweep"].push_back({{"mntd", mntd},
                                    {"overall_accuracy", e["mean"]["overall_accuracy"]},
                                    {"mean_accuracy", e["mean"]["mean_accuracy"]},
                                    {"mean_iou", e["mean"]["mean_iou"]}});
  }
  const mapping::Detector detector(detector_path);
  MappingSampleConfig mc;
  mc.scan_stride = static_cast<int>(c.finetune_scan_stride);
  report["detector"] = detector_eval_json(evaluate_detector_on_days(detector, root, test_days, mc));
  report["stages"] = json::array();
  return report;
}

}  // namespace roctomap::pipeline
