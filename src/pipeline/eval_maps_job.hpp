#pragma once
// Scores of predicted maps against the ground truth (Sec. IV-C, Table I), as
// `roctomap eval` and the experiment's report compute them: overall accuracy,
// mean accuracy and mean IoU per day over the cells of PRED/days/SS/cells.ply.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/ground_truth_job.hpp"

namespace roctomap::pipeline {

struct EvalMapsJob {
  std::string pred_dir;              // holds days/SS/cells.ply (roctomap infer)
  std::string days = "all";          // day list of PRED/days
  std::string name;                  // the method's name; "" for the folder's name
  GroundTruthSource ground_truth;
  std::string bev_dir;               // a bird's-eye view per day (prediction, truth, errors); "" for none
  std::vector<std::string> compare;  // NAME=FILE: other methods' JSON scores, in the same table
  std::string json_path;             // the scores as JSON (with "method"); "" for none
  std::string markdown_path;         // the table; "" for none
};

struct EvalMapsResult {
  std::string name;
  nlohmann::json scores;  // mapping::evaluation_json of the days
  std::string table;      // Markdown, this method first, then the compared ones
};

// std::invalid_argument for a job without predictions or ground truth or a
// malformed compare entry; data::DataError for bad files.
EvalMapsResult run_eval_maps(const EvalMapsJob& job);

}  // namespace roctomap::pipeline
