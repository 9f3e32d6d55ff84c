// The experiment as a list of named stages; each stage's work is in
// experiment_stages.cpp, the report in experiment_report.cpp.
#include "pipeline/experiment.hpp"

#include <chrono>
#include <filesystem>

#include "core/hash.hpp"
#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "mapping/detector.hpp"
#include "mapping/occupancy.hpp"
#include "pipeline/experiment_report.hpp"
#include "pipeline/experiment_stages.hpp"
#include "pipeline/train_detector_job.hpp"
#include "train/synthetic_objects.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The dataset the test maps read, and its
// fingerprint: the data itself, or with estimate_poses the same scans on
// estimated poses (every available day, so that all share one world frame).
std::pair<std::string, json> estimated_poses(const ExperimentConfig& c, const std::string& root, const json& data_fp,
                                             const std::vector<std::string>& days, std::vector<StageTime>& times) {
  if (!c.estimate_poses) return {root, data_fp};
  const std::string dir = (fs::path(c.out_dir) / "data_estimated").string();
  const json fp = {{"data", data_fp}, {"days", days}, {"odometry", "plane refinement, re-anchored first day, warm-up on the own map"}};
  times.push_back(run_stage("estimate poses", dir, fp, [&](bool) { return estimated_poses_stage(root, days, dir); }));
  return {dir, fp};
}

}  // namespace

std::vector<StageTime> run_experiment(const ExperimentConfig& c) {
  std::vector<StageTime> times;
  fs::create_directories(c.out_dir);
  const auto sub = [&](const std::string& name) { return (fs::path(c.out_dir) / name).string(); };
  const double resolution = mapping::OccupancyConfig{}.resolution;

  // 1. Data: simulated into OUT/data unless given.
  std::string root = c.data_root;
  json data_fp;
  if (!root.empty()) {
    data_fp = {{"root", fs::absolute(root).string()}};
  } else {
    root = sub("data");
    const sim::SimConfig s = experiment_sim_config(c);
    data_fp = {{"preset", s.preset}, {"days", s.days}, {"seed", s.seed}, {"scans_per_day", s.scans_per_day},
               {"azimuth_steps", s.sensor.azimuth_steps}};
    times.push_back(run_stage("simulate", root, data_fp, [&](bool) {
      const sim::SimSummary sum = sim::simulate_dataset(s, root);
      return json{{"scans", sum.scans}, {"mean_points_per_scan", sum.mean_points_per_scan}};
    }));
  }
  const std::vector<std::string> available = data::list_sequences(root);
  const std::vector<std::string> train_days = data::parse_day_list(c.train_days, available);
  const std::vector<std::string> test_days = data::parse_day_list(c.test_days, available);
  // 1b. Poses withheld: the test days mapped on estimated poses.
  // (Named members, not a structured binding: clang before 16 does not let a
  // lambda capture one.)
  const std::pair<std::string, json> map_data = estimated_poses(c, root, data_fp, available, times);
  const std::string& map_root = map_data.first;
  const json& map_fp = map_data.second;

  // 2. Detector pretraining (KITTI or simulated objects)
  const std::string pre_dir = sub("detector_pretrain");
  const json pre_in = {{"kitti", c.kitti_dir}, {"kitti_frames", c.kitti_frames}, {"per_class", c.pretrain_per_class},
                       {"mix_sim", c.kitti_dir.empty() ? 0 : c.pretrain_mix_sim},
                       {"train", detector_train_json(c.pretrain)}, {"max_points", SyntheticObjectConfig{}.max_points},
                       {"band_merge", mapping::ClusterConfig{}.merge_across_bands},
                       {"ring_phases", c.kitti_dir.empty() ? 1 : TrainDetectorJob{}.kitti_ring_phases},
                       {"stored_points", c.kitti_dir.empty() ? 0 : kKittiStoredPoints},
                       {"z_from_ground", c.z_from_ground}};
  times.push_back(run_stage("pretrain detector", pre_dir, pre_in,
                            [&](bool resume) { return pretrain_detector_stage(c, pre_dir, resume); }));
  const std::string pre_weights = (fs::path(pre_dir) / "detector.h5").string();

  // 3. Fine-tuning on the training days
  const std::string det_dir = sub("detector");
  const json det_in = {{"pretrained", core::file_fingerprint(pre_weights)}, {"data", data_fp}, {"days", train_days},
                       {"scan_stride", c.finetune_scan_stride}, {"train", detector_train_json(c.finetune)},
                       {"max_points", SyntheticObjectConfig{}.max_points},
                       {"band_merge", mapping::ClusterConfig{}.merge_across_bands},
                       {"z_from_ground", c.z_from_ground}};
  times.push_back(run_stage("fine-tune detector", det_dir, det_in, [&](bool resume) {
    return finetune_detector_stage(c, root, pre_weights, det_dir, resume);
  }));
  const std::string det_weights = (fs::path(det_dir) / "detector.h5").string();

  // 4. Ground truth of every day used
  const std::string gt_dir = sub("groundtruth");
  std::vector<std::string> all_days = train_days;
  all_days.insert(all_days.end(), test_days.begin(), test_days.end());
  const json gt_in = {{"data", data_fp}, {"days", all_days}, {"resolution", resolution}};
  times.push_back(run_stage("ground truth", gt_dir, gt_in,
                            [&](bool) { return ground_truth_stage(root, all_days, gt_dir, resolution); }));

  // 5. Nap-LSTM training on the training days
  const std::string fusion_dir = sub("fusion");
  const json fusion_in = {{"detector", core::file_fingerprint(det_weights)}, {"data", data_fp}, {"days", train_days},
                          {"groundtruth", gt_in}, {"settings", experiment_settings_json(c)["fusion"]},
                          {"background_fraction", c.background_fraction}, {"seed", c.seed},
                          {"detector_max_points", mapping::DetectorConfig{}.max_points_per_cluster},
                          {"band_merge", mapping::ClusterConfig{}.merge_across_bands}};
  times.push_back(run_stage("train fusion", fusion_dir, fusion_in, [&](bool resume) {
    return train_fusion_stage(c, root, det_weights, gt_dir, fusion_dir, resume);
  }));
  const std::string fusion_weights = (fs::path(fusion_dir) / "fusion.h5").string();

  // 6. Mapping the test days with every method and the MNTD sweep, in one pass
  const std::string maps_dir = sub("maps");
  const json map_in = {{"detector", core::file_fingerprint(det_weights)},
                       {"fusion", core::file_fingerprint(fusion_weights)},
                       {"data", map_fp}, {"days", test_days}, {"stride", c.test_scan_stride}, {"mntd", c.mntd},
                       {"sweep", c.mntd_sweep}, {"state_precision", c.state_precision},
                       {"detector_max_points", mapping::DetectorConfig{}.max_points_per_cluster},
                       {"band_merge", mapping::ClusterConfig{}.merge_across_bands}};
  times.push_back(run_stage("map test days", maps_dir, map_in, [&](bool) {
    return map_test_days_stage(c, map_root, test_days, det_weights, fusion_weights, maps_dir, resolution);
  }));

  // 7. Evaluation and report (always run)
  const auto start = std::chrono::steady_clock::now();
  const json report = evaluate_stage(c, root, test_days, det_weights, maps_dir, gt_dir);
  write_experiment_figures(c, test_days, report, maps_dir, gt_dir, resolution);
  write_experiment_html(c, root, test_days, report, maps_dir, gt_dir, resolution);
  times.push_back({"evaluate and report",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), false});
  write_experiment_json(c, report, times);
  write_experiment_report(c, root, test_days, report, times, read_stage(fusion_dir).value("outputs", json::object()),
                          read_stage(det_dir).value("outputs", json::object()));
  return times;
}

}  // namespace roctomap::pipeline
