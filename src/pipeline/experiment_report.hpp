#pragma once
// The experiment's report files (internal to the pipeline).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/experiment.hpp"

namespace roctomap::pipeline {

// OUT/mntd.png (Fig. 7: the sweep's three means against the MNTD) and
// OUT/bev_daySS_METHOD.png (the first test day of each method beside the ground truth).
void write_experiment_figures(const ExperimentConfig& c, const std::vector<std::string>& test_days,
                              const nlohmann::json& report, const std::string& maps_dir, const std::string& gt_dir,
                              double resolution);
// OUT/report.json: `report` (evaluate_stage) with the stage times.
void write_experiment_json(const ExperimentConfig& c, nlohmann::json report, const std::vector<StageTime>& times);
// OUT/report.html (experiment_report_html.cpp): Table I, the sweep, the
// figures and the first test day's 3D maps of every method beside the ground
// truth, linked. `root`: the dataset, for the robot's path.
void write_experiment_html(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& test_days,
                           const nlohmann::json& report, const std::string& maps_dir, const std::string& gt_dir,
                           double resolution);
// OUT/report.md; fusion_out and finetune_out are those stages' outputs.
void write_experiment_report(const ExperimentConfig& c, const std::string& root,
                             const std::vector<std::string>& test_days, const nlohmann::json& report,
                             const std::vector<StageTime>& times, const nlohmann::json& fusion_out,
                             const nlohmann::json& finetune_out);

}  // namespace roctomap::pipeline
