#include "pipeline/experiment.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>

#include "data/day_list.hpp"
#include "data/point_cloud_io.hpp"
#include "data/semantickitti.hpp"
#include "mapping/detector.hpp"
#include "mapping/ground_truth.hpp"
#include "mapping/map_eval.hpp"
#include "mapping/map_export.hpp"
#include "mapping/mapping_run.hpp"
#include "core/atomic_file.hpp"
#include "core/hash.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/weights_io.hpp"
#include "pipeline/infer_run.hpp"
#include "pipeline/stage.hpp"
#include "sim/simulate.hpp"
#include "core/classes.hpp"
#include "train/detector_eval.hpp"
#include "core/image.hpp"
#include "train/kitti_samples.hpp"
#include "train/mapping_samples.hpp"
#include "train/observations.hpp"
#include "core/plot.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string sub(const ExperimentConfig& c, const std::string& name) { return (fs::path(c.out_dir) / name).string(); }

void write_text(const std::string& path, const std::string& text) {
  core::AtomicWrite w(path);
  {
    std::ofstream out(w.temp(), std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error(path + ": cannot write");
  }
  w.commit();
}

json train_config_json(const DetectorTrainConfig& t) {
  return {{"epochs", t.epochs}, {"lr", t.lr}, {"lr_decay", t.lr_decay}, {"batch", t.batch},
          {"clip", t.clip_grad_norm}, {"class_weights", t.class_weights}, {"random_yaw", t.random_yaw},
          {"seed", t.seed}};
}

// A stage: skipped when done with the same inputs, else run and stamped. The
// inputs are also written when the stage starts (stage.started.json), so a
// stage interrupted and rerun with the same inputs resumes its training
// checkpoints (fn(true)); with other inputs it starts over (fn(false)).
template <class Fn>
StageTime run_stage(const std::string& name, const std::string& dir, const json& inputs, Fn&& fn) {
  StageTime t{name, 0, false};
  if (stage_done(dir, inputs)) {
    t.reused = true;
    t.seconds = read_stage(dir).value("seconds", 0.0);
    spdlog::info("[{}] up to date, reused ({})", name, dir);
    return t;
  }
  const std::string started = (fs::path(dir) / "stage.started.json").string();
  bool resume = false;
  {
    std::ifstream in(started);
    if (in) {
      try {
        resume = json::parse(in) == inputs;
      } catch (const json::exception&) {
      }
    }
  }
  fs::create_directories(dir);
  fs::remove(fs::path(dir) / "stage.json");
  write_text(started, inputs.dump(2) + "\n");
  spdlog::info("[{}] {}", name, resume ? "resuming" : "running");
  const auto start = std::chrono::steady_clock::now();
  const json outputs = fn(resume);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  mark_stage_done(dir, inputs, t.seconds, outputs);
  spdlog::info("[{}] done in {:.1f} s", name, t.seconds);
  return t;
}

void shuffle(std::vector<ObjectSample>& v, uint64_t seed) {
  nn::Rng rng(seed);
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.below(i)]);
}

// ---- Stage: data -----------------------------------------------------------

sim::SimConfig sim_config(const ExperimentConfig& c) {
  sim::SimConfig s = sim::preset(c.preset);
  s.days = c.sim_days;
  s.seed = c.seed;
  if (c.sim_scans_per_day > 0) s.scans_per_day = c.sim_scans_per_day;
  if (c.sim_azimuth_steps > 0) s.sensor.azimuth_steps = c.sim_azimuth_steps;
  s.bev_days = {};
  s.force = true;
  return s;
}

// ---- Stage: detector pretraining ----------------------------------------------

json pretrain_detector(const ExperimentConfig& c, const std::string& dir, bool resume) {
  std::vector<ObjectSample> all;
  if (!c.kitti_dir.empty()) {
    KittiSampleConfig kc;
    KittiSampleStats st;
    all = kitti_object_samples(c.kitti_dir, kc, c.pretrain.seed, c.kitti_frames, &st);
    shuffle(all, c.pretrain.seed);
  } else {
    all = simulate_object_set(c.pretrain_per_class, SyntheticObjectConfig{}, c.pretrain.seed);
  }
  const size_t nval = all.size() / 5;
  const std::vector<ObjectSample> val(all.begin(), all.begin() + nval), train(all.begin() + nval, all.end());
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(c.pretrain.seed);
  model.init(rng);
  DetectorTrainConfig cfg = c.pretrain;
  cfg.out_dir = dir;
  cfg.progress = c.progress;
  cfg.resume = resume;
  train_detector(model, train, val, cfg);
  const ClusterEval ev = evaluate_clusters(model, val, cfg.batch);
  return {{"samples", all.size()}, {"val_accuracy", ev.accuracy}, {"val_mean_accuracy", ev.mean_accuracy}};
}

// ---- Stage: fine-tuning on the training days ----------------------------------

json finetune_detector(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& days,
                       const std::string& pretrained, const std::string& dir, bool resume) {
  MappingSampleConfig mc;
  mc.scan_stride = static_cast<int>(c.finetune_scan_stride);
  mc.seed = c.seed;
  MappingSampleStats st;
  std::vector<ObjectSample> all = mapping_cluster_samples(root, days, mc, &st);
  shuffle(all, c.seed);
  spdlog::info("fine-tuning on {} clusters of {} scans: {} background, {} car, {} pedestrian, {} cyclist",
               all.size(), st.scans, st.samples_per_class[0], st.samples_per_class[1], st.samples_per_class[2],
               st.samples_per_class[3]);
  const size_t nval = all.size() / 5;
  const std::vector<ObjectSample> val(all.begin(), all.begin() + nval), train(all.begin() + nval, all.end());
  mapping::Detector detector(pretrained);
  DetectorTrainConfig cfg = c.finetune;
  cfg.out_dir = dir;
  cfg.progress = c.progress;
  cfg.resume = resume;
  train_detector(detector.model(), train, val, cfg);
  const ClusterEval ev = evaluate_clusters(detector.model(), val, cfg.batch);
  return {{"samples", all.size()}, {"samples_per_class", st.samples_per_class}, {"val_accuracy", ev.accuracy},
          {"val_mean_accuracy", ev.mean_accuracy}};
}

// ---- Ground truth ---------------------------------------------------------------

std::string gt_path(const std::string& dir, const std::string& day) { return (fs::path(dir) / (day + ".ply")).string(); }

json build_ground_truths(const std::string& root, const std::vector<std::string>& days, const std::string& dir,
                         double resolution) {
  json counts = json::object();
  mapping::GroundTruthConfig gc;
  gc.resolution = resolution;
  for (const std::string& day : days) {
    const data::SemanticKittiSequence seq =
        data::SemanticKittiSequence::open(root, day, data::default_semantickitti_class_map());
    const std::string annotation = mapping::find_annotation(seq.dir());
    const mapping::GroundTruthMap gt =
        annotation.empty() ? mapping::build_ground_truth(seq, gc)
                           : mapping::ground_truth_from_annotation(data::read_point_cloud(annotation), gc);
    mapping::save_ground_truth(gt_path(dir, day), gt);
    counts[day] = gt.cells_per_label();
  }
  return counts;
}

// ---- Stage: fusion training -----------------------------------------------------

json train_fusion_stage(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& days,
                        const std::string& detector_path, const std::string& gt_dir, const std::string& dir,
                        bool resume, double resolution) {
  std::vector<mapping::GroundTruthMap> gts;
  for (const std::string& day : days) gts.push_back(mapping::load_ground_truth(gt_path(gt_dir, day), resolution));
  const mapping::Detector detector(detector_path);
  RecordObservationsConfig rc;
  rc.map.occupancy.resolution = resolution;
  rc.recorder.seed = c.seed;
  if (c.background_fraction >= 0) rc.recorder.background_fraction = c.background_fraction;
  rc.progress = c.progress;
  const std::string cache = (fs::path(dir) / "observations.h5").string();
  const std::string inputs = json{{"detector", core::file_fingerprint(detector_path)},
                                  {"root", fs::absolute(root).string()},
                                  {"days", days},
                                  {"resolution", resolution},
                                  {"background_fraction", rc.recorder.background_fraction},
                                  {"background_per_object", rc.recorder.background_per_object},
                                  {"seed", rc.recorder.seed}}
                                 .dump();
  std::optional<ObservationSet> set = load_observations(cache, inputs);
  if (set) {
    spdlog::info("observations cached in {} ({} sequences)", cache, set->size());
  } else {
    set = record_observations(root, days, detector, gts, rc);
    save_observations(cache, *set, inputs);
  }
  const ObservationStats os = observation_stats(*set);
  spdlog::info("{} sequences ({} with objects), {} observations, mean length {:.1f}", os.sequences,
               os.object_sequences, os.observations, os.mean_length);
  auto [train, val] = split_observations(*set, 0.1, c.seed);
  nn::ParamStore store;
  nn::FusionLstm lstm(store);
  nn::Rng rng(c.seed);
  lstm.init(rng);
  FusionTrainConfig f = c.fusion;
  f.out_dir = dir;
  f.resume = resume;
  f.progress = c.progress;
  f.seed = c.seed;
  const FusionTrainResult r = train_fusion(lstm, train, val, f);
  const FusionEpoch& best = r.history.at(static_cast<size_t>(std::max(1, r.best_epoch) - 1));
  return {{"sequences", os.sequences},
          {"object_sequences", os.object_sequences},
          {"observations", os.observations},
          {"targets", os.targets},
          {"epochs", r.history.size()},
          {"best_epoch", r.best_epoch},
          {"stopped_early", r.stopped_early},
          {"val_accuracy", best.val_accuracy},
          {"val_mean_accuracy", best.val_mean_accuracy}};
}

// ---- Stage: mapping the test days with every method -------------------------------

struct Method {
  std::string key, title;
};
const std::vector<Method>& methods() {
  static const std::vector<Method> m{{"nap", "Recurrent-OctoMap (Nap-LSTM)"},
                                     {"lstm", "Recurrent-OctoMap- (LSTM, no napping)"},
                                     {"bayes", "Bayesian update"}};
  return m;
}

std::string sweep_name(const std::string& mntd) { return "nap_mntd_" + mntd; }

std::vector<MapOutput> map_outputs(const ExperimentConfig& c, const std::string& maps_dir, double resolution) {
  std::vector<MapOutput> out;
  const auto add = [&](const std::string& name, mapping::FusionType type, const std::string& mntd, bool full) {
    MapOutput o;
    o.name = name;
    o.config.occupancy.resolution = resolution;
    o.config.fusion = type;
    o.config.mntd = mapping::Mntd::parse(mntd);
    o.out_dir = (fs::path(maps_dir) / name).string();
    o.save_map = full;
    o.write_exports = full;
    out.push_back(o);
  };
  add("nap", mapping::FusionType::kNap, c.mntd, true);
  add("lstm", mapping::FusionType::kLstm, c.mntd, true);
  add("bayes", mapping::FusionType::kBayes, c.mntd, true);
  for (const std::string& m : c.mntd_sweep)
    if (mapping::Mntd::parse(m).str() != mapping::Mntd::parse(c.mntd).str())
      add(sweep_name(m), mapping::FusionType::kNap, m, false);
  return out;
}

// The directory of a sweep entry's maps (the main nap map for the test MNTD).
std::string sweep_dir(const ExperimentConfig& c, const std::string& maps_dir, const std::string& mntd) {
  const bool main = mapping::Mntd::parse(mntd).str() == mapping::Mntd::parse(c.mntd).str();
  return (fs::path(maps_dir) / (main ? "nap" : sweep_name(mntd))).string();
}

// ---- Evaluation --------------------------------------------------------------------

json evaluate_method(const std::string& method_dir, const std::vector<std::string>& days, const std::string& gt_dir,
                     double resolution) {
  std::vector<std::pair<std::string, mapping::DayEval>> per_day;
  for (const std::string& day : days) {
    double res = 0;
    const std::vector<mapping::CellView> pred =
        mapping::read_cells_ply((fs::path(method_dir) / "days" / day / "cells.ply").string(), &res);
    const mapping::GroundTruthMap gt = mapping::load_ground_truth(gt_path(gt_dir, day), resolution);
    per_day.emplace_back(day, mapping::evaluate_day(pred, gt));
  }
  return mapping::evaluation_json(per_day);
}

std::string pct(const json& v) {
  if (!v.is_number()) return "-";
  char b[16];
  std::snprintf(b, sizeof b, "%.1f", 100.0 * v.get<double>());
  return b;
}

// Frames per MNTD for the sweep's x axis (time units at the sensor's 10 Hz).
double mntd_frames(const std::string& text) {
  const mapping::Mntd m = mapping::Mntd::parse(text);
  if (m.unit == mapping::Mntd::Unit::kFrames) return m.value;
  if (m.unit == mapping::Mntd::Unit::kSeconds) return m.value * 10.0;
  return NAN;
}

void write_report(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& train_days,
                  const std::vector<std::string>& test_days, const json& report, const std::vector<StageTime>& times,
                  const json& fusion_out, const json& finetune_out) {
  std::string md = "# Recurrent-OctoMap experiment\n\n";
  md += "Training days " + c.train_days + ", test days " + c.test_days + " of `" + root + "`";
  md += c.data_root.empty() ? " (simulated parking lot, preset `" + c.preset + "`, seed " + std::to_string(c.seed) + ")"
                            : "";
  md += ".\n\n## Semantic mapping (Table I)\n\n";
  std::vector<std::pair<std::string, json>> rows;
  for (const Method& m : methods()) rows.emplace_back(m.title, report["methods"][m.key]);
  md += mapping::table_markdown(rows);
  md += "\nNap-LSTM with MNTD " + c.mntd +
        " at test time. The paper's means on the ETH parking lot (overall accuracy / mean accuracy / mean IoU, %): "
        "Recurrent-OctoMap 92.2 / 81.7 / 73.0, Recurrent-OctoMap- 83.5 / 71.2 / 58.4, Bayesian update 76.3 / 70.0 / "
        "49.2.\n\n";
  md += "Cells scored per day (nap): ";
  for (const std::string& d : test_days) {
    const json& cells = report["methods"]["nap"]["per_day"][d]["cells"];
    md += d + ": " + std::to_string(cells.value("evaluated", 0)) + " scored, " +
          std::to_string(cells.value("do_not_care", 0)) + " do not care, " + std::to_string(cells.value("missing", 0)) +
          " not in the map; ";
  }
  md += "\n\n## Single-scan detector (clusters of the test days)\n\n";
  const json& det = report["detector"];
  md += "Overall accuracy " + pct(det["overall_accuracy"]) + " %, mean accuracy " + pct(det["mean_accuracy"]) +
        " % over " + std::to_string(det.value("clusters", 0)) + " clusters.\n\n| class | precision | recall | clusters |\n|---|---|---|---|\n";
  for (const std::string& name : class_names()) {
    const json& pc = det["per_class"][name];
    md += "| " + name + " | " + pct(pc["precision"]) + " | " + pct(pc["recall"]) + " | " +
          std::to_string(pc.value("support", 0)) + " |\n";
  }
  md += "\n## MNTD sweep (Fig. 7)\n\n| MNTD | overall accuracy | mean accuracy | mean IoU |\n|---|---|---|---|\n";
  for (const json& e : report["mntd_sweep"])
    md += "| " + e["mntd"].get<std::string>() + " | " + pct(e["overall_accuracy"]) + " | " + pct(e["mean_accuracy"]) +
          " | " + pct(e["mean_iou"]) + " |\n";
  md += "\n![MNTD sweep](mntd.png)\n\n## Training\n\n";
  md += "Detector fine-tuned on " + std::to_string(finetune_out.value("samples", 0)) +
        " clusters of days " + c.train_days + ": validation accuracy " + pct(finetune_out["val_accuracy"]) + " %.\n";
  md += "Nap-LSTM trained on " + std::to_string(fusion_out.value("sequences", 0)) + " cell sequences (" +
        std::to_string(fusion_out.value("observations", 0)) + " observations), best epoch " +
        std::to_string(fusion_out.value("best_epoch", 0)) + " of " + std::to_string(fusion_out.value("epochs", 0)) +
        ", validation accuracy " + pct(fusion_out["val_accuracy"]) + " %, mean accuracy " +
        pct(fusion_out["val_mean_accuracy"]) + " %.\n\n";
  md += "## Stages\n\n| stage | seconds | |\n|---|---|---|\n";
  double total = 0;
  for (const StageTime& t : times) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", t.seconds);
    md += "| " + t.stage + " | " + b + " | " + (t.reused ? "reused" : "") + " |\n";
    total += t.reused ? 0 : t.seconds;
  }
  char b[64];
  std::snprintf(b, sizeof b, "\nThis run: %.1f s.\n", total);
  md += b;
  md += "\n## Settings\n\n```json\n" + report["settings"].dump(2) + "\n```\n";
  (void)train_days;
  write_text(sub(c, "report.md"), md);
}

json settings_json(const ExperimentConfig& c) {
  return {{"preset", c.preset},
          {"data", c.data_root.empty() ? "simulated" : c.data_root},
          {"kitti", c.kitti_dir},
          {"train_days", c.train_days},
          {"test_days", c.test_days},
          {"seed", c.seed},
          {"pretrain", train_config_json(c.pretrain)},
          {"pretrain_per_class", c.pretrain_per_class},
          {"finetune", train_config_json(c.finetune)},
          {"finetune_scan_stride", c.finetune_scan_stride},
          {"fusion",
           {{"epochs", c.fusion.epochs},
            {"lr", c.fusion.lr},
            {"lr_decay", c.fusion.lr_decay},
            {"batch", c.fusion.batch},
            {"segment", c.fusion.segment},
            {"patience", c.fusion.patience},
            {"clip", c.fusion.clip_grad_norm},
            {"class_weights", c.fusion.class_weights}}},
          {"background_fraction", c.background_fraction},
          {"mntd", c.mntd},
          {"mntd_sweep", c.mntd_sweep},
          {"test_scan_stride", c.test_scan_stride}};
}

}  // namespace

ExperimentConfig experiment_preset(const std::string& name) {
  ExperimentConfig c;
  c.preset = name;
  c.finetune.epochs = 10;
  c.finetune.lr = 0.001f;
  if (name == "small") {
    c.fusion.epochs = 10;
  } else if (name == "paper") {
    c.pretrain_per_class = 2000;
    c.finetune_scan_stride = 8;
    c.fusion.epochs = 100;
  } else {
    throw std::invalid_argument("unknown experiment preset '" + name + "' (small, paper)");
  }
  return c;
}

std::vector<StageTime> run_experiment(const ExperimentConfig& c) {
  std::vector<StageTime> times;
  fs::create_directories(c.out_dir);
  const double resolution = mapping::OccupancyConfig{}.resolution;

  // 1. Data
  std::string root = c.data_root;
  json data_fp;
  if (root.empty()) {
    root = sub(c, "data");
    const sim::SimConfig s = sim_config(c);
    data_fp = {{"preset", s.preset}, {"days", s.days}, {"seed", s.seed}, {"scans_per_day", s.scans_per_day},
               {"azimuth_steps", s.sensor.azimuth_steps}};
    times.push_back(run_stage("simulate", root, data_fp, [&](bool) {
      const sim::SimSummary sum = sim::simulate_dataset(s, root);
      return json{{"scans", sum.scans}, {"mean_points_per_scan", sum.mean_points_per_scan}};
    }));
  } else {
    data_fp = {{"root", fs::absolute(root).string()}};
  }
  const std::vector<std::string> available = data::list_sequences(root);
  const std::vector<std::string> train_days = data::parse_day_list(c.train_days, available);
  const std::vector<std::string> test_days = data::parse_day_list(c.test_days, available);

  // 2. Detector pretraining (KITTI or simulated objects)
  const std::string pre_dir = sub(c, "detector_pretrain");
  const json pre_in = {{"kitti", c.kitti_dir}, {"kitti_frames", c.kitti_frames}, {"per_class", c.pretrain_per_class},
                       {"train", train_config_json(c.pretrain)}};
  times.push_back(run_stage("pretrain detector", pre_dir, pre_in, [&](bool resume) { return pretrain_detector(c, pre_dir, resume); }));
  const std::string pre_weights = (fs::path(pre_dir) / "detector.h5").string();

  // 3. Fine-tuning on the training days
  const std::string det_dir = sub(c, "detector");
  const json det_in = {{"pretrained", core::file_fingerprint(pre_weights)}, {"data", data_fp}, {"days", train_days},
                       {"scan_stride", c.finetune_scan_stride}, {"train", train_config_json(c.finetune)}};
  times.push_back(run_stage("fine-tune detector", det_dir, det_in, [&](bool resume) {
    return finetune_detector(c, root, train_days, pre_weights, det_dir, resume);
  }));
  const std::string det_weights = (fs::path(det_dir) / "detector.h5").string();

  // 4. Ground truth of every day used
  const std::string gt_dir = sub(c, "groundtruth");
  std::vector<std::string> all_days = train_days;
  all_days.insert(all_days.end(), test_days.begin(), test_days.end());
  const json gt_in = {{"data", data_fp}, {"days", all_days}, {"resolution", resolution}};
  times.push_back(run_stage("ground truth", gt_dir, gt_in, [&](bool) {
    return build_ground_truths(root, all_days, gt_dir, resolution);
  }));

  // 5. Nap-LSTM training on the training days
  const std::string fusion_dir = sub(c, "fusion");
  const json fusion_in = {{"detector", core::file_fingerprint(det_weights)}, {"data", data_fp}, {"days", train_days},
                          {"groundtruth", gt_in}, {"settings", settings_json(c)["fusion"]},
                          {"background_fraction", c.background_fraction}, {"seed", c.seed}};
  times.push_back(run_stage("train fusion", fusion_dir, fusion_in, [&](bool resume) {
    return train_fusion_stage(c, root, train_days, det_weights, gt_dir, fusion_dir, resume, resolution);
  }));
  const std::string fusion_weights = (fs::path(fusion_dir) / "fusion.h5").string();

  // 6. Mapping the test days with every method and the MNTD sweep, in one pass
  const std::string maps_dir = sub(c, "maps");
  const std::vector<MapOutput> outputs = map_outputs(c, maps_dir, resolution);
  json map_in = {{"detector", core::file_fingerprint(det_weights)}, {"fusion", core::file_fingerprint(fusion_weights)},
                 {"data", data_fp}, {"days", test_days}, {"stride", c.test_scan_stride}, {"mntd", c.mntd},
                 {"sweep", c.mntd_sweep}};
  times.push_back(run_stage("map test days", maps_dir, map_in, [&](bool) {
    const mapping::Detector detector(det_weights);
    nn::ParamStore store;
    nn::FusionLstm lstm(store);
    nn::load_weights(fusion_weights, store, lstm.architecture());
    InferConfig ic;
    ic.data_root = root;
    ic.days = test_days;
    ic.scan_stride = c.test_scan_stride;
    ic.progress = c.progress;
    const InferSummary s = run_infer(ic, detector, &lstm, outputs);
    return json{{"scans", s.scans},
                {"seconds", s.seconds},
                {"median_ms", {{"ground", s.median.ground_ms}, {"clustering", s.median.cluster_ms},
                               {"network", s.median.network_ms}, {"insertion", s.median.insert_ms},
                               {"pooling", s.median.pooling_ms}, {"fusion", s.median.fusion_ms},
                               {"total", s.median.total_ms}}},
                {"cells", s.map_cells[0]},
                {"bytes", s.map_bytes[0]}};
  }));

  // 7. Evaluation and report
  const auto start = std::chrono::steady_clock::now();
  json report = {{"methods", json::object()}, {"mntd_sweep", json::array()}, {"settings", settings_json(c)}};
  for (const Method& m : methods())
    report["methods"][m.key] = evaluate_method((fs::path(maps_dir) / m.key).string(), test_days, gt_dir, resolution);
  for (const std::string& mntd : c.mntd_sweep) {
    const json e = evaluate_method(sweep_dir(c, maps_dir, mntd), test_days, gt_dir, resolution);
    report["mntd_sweep"].push_back({{"mntd", mntd},
                                    {"overall_accuracy", e["mean"]["overall_accuracy"]},
                                    {"mean_accuracy", e["mean"]["mean_accuracy"]},
                                    {"mean_iou", e["mean"]["mean_iou"]}});
  }
  {
    const mapping::Detector detector(det_weights);
    MappingSampleConfig mc;
    mc.scan_stride = static_cast<int>(c.finetune_scan_stride);
    report["detector"] = detector_eval_json(evaluate_detector_on_days(detector, root, test_days, mc));
  }
  report["stages"] = json::array();
  // The MNTD curve (Fig. 7) and the first test day of each method beside the ground truth.
  {
    const std::vector<Rgb> palette = default_palette();
    std::vector<Series> series{{"overall accuracy", {}, {}, palette[0]},
                               {"mean accuracy", {}, {}, palette[1]},
                               {"mean IoU", {}, {}, palette[2]}};
    for (const json& e : report["mntd_sweep"]) {
      const double x = mntd_frames(e["mntd"]);
      const char* keys[] = {"overall_accuracy", "mean_accuracy", "mean_iou"};
      for (int k = 0; k < 3; ++k) {
        series[k].x.push_back(x);
        series[k].y.push_back(e[keys[k]].is_number() ? e[keys[k]].get<double>() : NAN);
      }
    }
    PlotOptions po;
    po.title = "Nap-LSTM against MNTD (frames at 10 Hz; 1 day = 864,000)";
    po.x_label = "MNTD (frames, log scale)";
    po.y_label = "fraction";
    po.log_x = true;
    po.y_min = 0.0;
    po.y_max = 1.0;
    save_line_plot(sub(c, "mntd.png"), series, po);
    const std::string day = test_days.front();
    const mapping::GroundTruthMap gt = mapping::load_ground_truth(gt_path(gt_dir, day), resolution);
    for (const Method& m : methods()) {
      double res = 0;
      const std::vector<mapping::CellView> pred =
          mapping::read_cells_ply((fs::path(maps_dir) / m.key / "days" / day / "cells.ply").string(), &res);
      write_png(mapping::render_prediction_vs_truth(pred, gt, mapping::MapBevView{}, m.title + ", day " + day),
                sub(c, "bev_day" + day + "_" + m.key + ".png"));
    }
  }
  times.push_back({"evaluate and report",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), false});
  for (const StageTime& t : times) report["stages"].push_back({{"stage", t.stage}, {"seconds", t.seconds}, {"reused", t.reused}});
  write_text(sub(c, "report.json"), report.dump(2) + "\n");
  write_report(c, root, train_days, test_days, report, times, read_stage(fusion_dir).value("outputs", json::object()),
               read_stage(det_dir).value("outputs", json::object()));
  return times;
}

}  // namespace roctomap::pipeline
