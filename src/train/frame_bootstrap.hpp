#pragma once
// How far a cluster-classification score on a few real frames can be
// trusted: a percentile bootstrap over frames (Efron & Tibshirani, ch. 13).
// The frames are resampled with replacement, each resample's clusters
// pooled into one confusion matrix and scored as finish_cluster_eval scores
// (overall accuracy, mean accuracy over the classes present, each class's
// recall); the interval holds the central `level` of the resampled scores.
// Frames, not clusters, are the unit: the clusters of one frame share its
// scene, its sensor pose and its labelling, so they are not independent.
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

namespace roctomap {

struct ScoreInterval {
  double low = 0, high = 0;
};

struct FrameBootstrap {
  int resamples = 0;
  double level = 0.95;
  ScoreInterval overall_accuracy, mean_accuracy;
  // Per class: its recall's interval over the resamples in which the class
  // has a cluster (low = high = 0 when it never has one).
  std::vector<ScoreInterval> recall;
};

// One entry per scored cluster: its frame, true class and predicted class
// (classes in [0, num_classes)). std::invalid_argument for vectors of
// different lengths, a class out of range, no cluster, resamples < 1 or a
// level outside (0, 1). Deterministic for a seed.
FrameBootstrap bootstrap_by_frame(const std::vector<int64_t>& frame, const std::vector<int>& truth,
                                  const std::vector<int>& predicted, int num_classes, int resamples = 2000,
                                  double level = 0.95, uint64_t seed = 1);

// {"resamples", "level", "overall_accuracy": [low, high], "mean_accuracy":
// [low, high], "recall": {class name: [low, high]}}.
nlohmann::json frame_bootstrap_json(const FrameBootstrap& b);

}  // namespace roctomap
