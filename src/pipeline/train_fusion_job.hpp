#pragma once
// Training the Nap-LSTM, as `roctomap train fusion` and the experiment's
// fusion stage run it: map the training days with the detector and record
// the cells' observation sequences with each day's ground truth (or reuse the
// cache when it was recorded from the same inputs), split the cells into
// training and validation, train.
//
//   OUT/fusion.h5, checkpoint.h5, metrics.csv, loss.png, accuracy.png (train_fusion)
//   OUT/observations.h5   the cache (unless `cache` names another file)
//   OUT/summary.json      the best epoch on the validation cells
#include <optional>
#include <string>

#include "pipeline/ground_truth_job.hpp"
#include "train/fusion_training.hpp"
#include "train/observations.hpp"

namespace roctomap::pipeline {

struct TrainFusionJob {
  std::string data_root;
  std::string days = "01-07";    // day list of data_root
  std::string detector;          // detector weights
  std::string cache;             // observation cache; "" for OUT/observations.h5
  // Ground truth of the days (its data_root is data_root when empty).
  GroundTruthSource ground_truth;
  size_t scan_stride = 1;        // map every k-th scan
  ObservationRecorderConfig recorder;
  double val_fraction = 0.1f;    // of the cells, by a hash of (cell, train.seed)
  FusionTrainConfig train;       // optimisation and output (train.out_dir)
};

struct TrainFusionResult {
  ObservationStats observations;          // the whole recorded set
  FusionTrainResult train;
  std::optional<SequenceEval> val;        // the best epoch on the validation cells (none without them)
};

TrainFusionResult run_train_fusion(const TrainFusionJob& job);

// The cache's key: the text of every input the observations depend on, the
// files named with their core::file_fingerprint (exposed for the tests).
std::string observation_cache_key(const TrainFusionJob& job, double resolution,
                                  const std::vector<std::string>& days,
                                  const std::vector<std::string>& ground_truth_sources);

}  // namespace roctomap::pipeline
