#pragma once
// The experiment's stages (experiment.cpp lists them): each calls the job a
// command would run, with the experiment's settings, and returns what
// stage.json records of it. Internal to the pipeline.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/experiment.hpp"
#include "sim/simulate.hpp"

namespace roctomap::pipeline {

// The methods of Table I: folder name under OUT/maps and title.
struct ExperimentMethod {
  std::string key, title;
};
const std::vector<ExperimentMethod>& experiment_methods();
// The folder of the Nap-LSTM's maps at this MNTD (the main nap map at the test MNTD).
std::string sweep_dir(const ExperimentConfig& c, const std::string& maps_dir, const std::string& mntd);

sim::SimConfig experiment_sim_config(const ExperimentConfig& c);
nlohmann::json pretrain_detector_stage(const ExperimentConfig& c, const std::string& dir, bool resume);
nlohmann::json finetune_detector_stage(const ExperimentConfig& c, const std::string& root,
                                       const std::string& pretrained, const std::string& dir, bool resume);
// The dataset with its poses withheld (ExperimentConfig::estimate_poses):
// DIR/sequences/SS for each of `days` in order, scans and labels linked to
// ROOT's, calib.txt, times.txt and day.yaml copied, and poses.txt estimated
// by lidar odometry, every day aligned to the days before it
// (pipeline/day_odometry.hpp); day one starts at its true first pose, which
// fixes the world frame to the ground truth's. Returns each day's ATE against
// the withheld poses (experiment_poses.cpp).
nlohmann::json estimated_poses_stage(const std::string& root, const std::vector<std::string>& days,
                                     const std::string& dir);
// DIR/SS.ply for every day.
nlohmann::json ground_truth_stage(const std::string& root, const std::vector<std::string>& days,
                                  const std::string& dir, double resolution);
nlohmann::json train_fusion_stage(const ExperimentConfig& c, const std::string& root, const std::string& detector,
                                  const std::string& gt_dir, const std::string& dir, bool resume);
// Every method and the MNTD sweep in one pass over the test days.
nlohmann::json map_test_days_stage(const ExperimentConfig& c, const std::string& root,
                                   const std::vector<std::string>& test_days, const std::string& detector,
                                   const std::string& fusion, const std::string& maps_dir, double resolution);
// Table I, the MNTD sweep and the single-scan detector on the test days
// (report.json without its stages).
nlohmann::json evaluate_stage(const ExperimentConfig& c, const std::string& root,
                              const std::vector<std::string>& test_days, const std::string& detector,
                              const std::string& maps_dir, const std::string& gt_dir);

}  // namespace roctomap::pipeline
