#pragma once
// The paper's experiment (Sec. IV) end to end, as `roctomap experiment` runs
// it: simulate (unless a dataset is given) -> pretrain the detector (KITTI if
// given, else simulated objects) -> fine-tune it on the training days -> train
// the Nap-LSTM on the training days -> map the test days with every method
// (Nap-LSTM at MNTD one day, the LSTM without napping, the Bayesian update,
// and the MNTD sweep of Fig. 7) -> evaluate against the ground truth -> report.
//
// Each stage calls the job its command runs (pipeline/*_job.hpp) with the
// experiment's settings. Every stage writes its outputs into its own folder under OUT with a
// stage.json holding the fingerprint of its inputs (settings and the
// fingerprints of the stages it reads); a stage whose stage.json matches is
// skipped, so an interrupted run resumes where it stopped and a changed
// setting reruns exactly the stages that depend on it.
//
//   OUT/data/                 the simulated dataset (unless --data)
//   OUT/data_estimated/       with --estimate-poses: the dataset on estimated poses
//   OUT/detector_pretrain/    detector.h5, metrics.csv, loss.png, accuracy.png, summary.json
//   OUT/detector/             the fine-tuned detector (the same files)
//   OUT/fusion/               fusion.h5, observations.h5 (cache), curves, summary.json
//   OUT/groundtruth/SS.ply    the test days' ground-truth maps
//   OUT/maps/METHOD/          days/SS/cells.ply, bev.png, map.h5, map.ot, timing.csv
//   OUT/report.md, report.json, mntd.png, bev_daySS.png (methods beside the ground truth)
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mapping/semantic_map.hpp"
#include "pipeline/stage.hpp"
#include "train/detector_training.hpp"
#include "train/fusion_training.hpp"

namespace roctomap::pipeline {

struct ExperimentConfig {
  std::string out_dir;
  std::string preset = "small";  // simulator preset and the stage sizes that go with it
  std::string data_root;         // a SemanticKITTI-layout dataset; empty: simulate into OUT/data
  // Pretraining: KITTI object frames (kitti_dir; the command line's default is
  // the shipped sample), with pretrain_mix_sim simulated clusters per class
  // added when > 0; simulated objects alone when kitti_dir is empty.
  std::string kitti_dir;
  int pretrain_mix_sim = 0;
  // The detector's input frame (mapping::DetectorConfig::z_from_ground) in
  // pretraining and fine-tuning: z above the ground under each cluster, as
  // `train detector` and the runtime default to (docs/DESIGN.md, "The ground
  // around the object"); off: centred, the frame of the detectors before it.
  bool z_from_ground = true;
  std::string train_days = "01-07", test_days = "08-14";
  uint64_t seed = 1;
  // Simulation (when data_root is empty): 0 keeps the preset's value.
  int sim_days = 14, sim_scans_per_day = 0, sim_azimuth_steps = 0;
  // Detector: pretraining (paper: 20 epochs, lr 0.005, decay 0.95) and
  // fine-tuning on the training days (paper: 10 epochs, lr 0.001).
  DetectorTrainConfig pretrain;
  int pretrain_per_class = 300;  // simulated clusters per class (without kitti_dir)
  int kitti_frames = 0;          // 0: all
  DetectorTrainConfig finetune;
  size_t finetune_scan_stride = 4;
  // Fusion training (paper: 100 epochs, lr 0.001, decay 0.95, batch 32).
  FusionTrainConfig fusion;
  double background_fraction = 0.1;  // of the background-only cells recorded for training
  // Test
  std::string mntd = "1d";
  // The test maps' cell states (mapping/state_precision.hpp): fp32, fp16, bf16.
  std::string state_precision = mapping::state_precision_name(mapping::SemanticMapConfig{}.state_precision);
  std::vector<std::string> mntd_sweep{"1f", "10f", "100f", "200f", "500f", "1000f", "1d"};
  size_t test_scan_stride = 1;
  // The poses withheld where the robot runs: every day's poses estimated by
  // lidar odometry into OUT/data_estimated (scans linked), on which the test
  // days are mapped. The detector, the Nap-LSTM (trained against the ground
  // truth, itself made from the dataset's poses) and the ground truth stay on
  // the dataset, so a run beside one on true poses differs in the poses only.
  bool estimate_poses = false;
  bool progress = true;
};

// The preset's configuration ("small": minutes on 2 cores; "paper": the
// simulator's paper preset and the paper's epochs). std::invalid_argument
// for another name.
ExperimentConfig experiment_preset(const std::string& name);

// The settings as JSON (report.json and the stages' fingerprints).
nlohmann::json experiment_settings_json(const ExperimentConfig& config);
nlohmann::json detector_train_json(const DetectorTrainConfig& train);

// Runs (or resumes) the experiment; returns the time of each stage.
std::vector<StageTime> run_experiment(const ExperimentConfig& config);

}  // namespace roctomap::pipeline
