#pragma once
// Scores of the single-scan detector as a cluster classifier (Sec. IV-B):
// on KITTI object frames (the clusters of kitti_samples.hpp) or on mapping
// days (the run-time detector's clusters, majority-labelled as in
// mapping_samples.hpp), with per-class precision and recall and the
// confusion matrix, as a table and as JSON.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mapping/detector.hpp"
#include "train/detector_training.hpp"
#include "train/frame_bootstrap.hpp"
#include "train/kitti_samples.hpp"
#include "train/mapping_samples.hpp"

namespace roctomap {

// Runs detector.detect() (its own configuration) on every
// config.scan_stride-th scan of each day and scores every cluster with a
// majority label; clusters without one are skipped, background is not
// subsampled (config.detector and max_background_ratio are not used).
// DataError naming the file for a bad or unlabelled sequence.
ClusterEval evaluate_detector_on_days(const mapping::Detector& detector, const std::string& root,
                                      const std::vector<std::string>& days, const MappingSampleConfig& config,
                                      MappingSampleStats* stats = nullptr);

// How the detector's KITTI clusters are cut for scoring: its ground removal
// and clustering, at most its max_points_per_cluster points per sample.
KittiSampleConfig kitti_eval_config(const mapping::Detector& detector);

// The KITTI object clusters of TRAINING_DIR (HDL-32E rings; ground removal
// and clustering of the detector's configuration; at most
// max_points_per_cluster points per sample), first `max_frames` frames
// (0: all).
ClusterEval evaluate_detector_on_kitti(const mapping::Detector& detector, const std::string& training_dir,
                                       int max_frames = 0, KittiSampleStats* stats = nullptr);

// Scans of a KITTI raw drive scored in blocks of this many (1 s of driving)
// by the frame bootstrap (kitti_raw_samples' source_block).
inline constexpr int kRawDriveBootstrapBlock = 10;

// The clusters of every scan_stride-th scan of a KITTI raw drive with
// tracklets (DATE/DATE_drive_NNNN_sync), labelled from its tracks and cut as
// evaluate_detector_on_kitti cuts object frames: real scans of a drive the
// object benchmark's frames do not hold. Each sample's source is its block of
// kRawDriveBootstrapBlock consecutive scans.
ClusterEval evaluate_detector_on_kitti_raw(const mapping::Detector& detector, const std::string& drive_dir,
                                           int scan_stride = 1, KittiSampleStats* stats = nullptr);

// Accuracy, mean accuracy and loss from `confusion` and the summed
// negative log-likelihood over `counted` clusters.
void finish_cluster_eval(ClusterEval& ev, double nll_sum, int64_t counted);

// {"overall_accuracy", "mean_accuracy", "loss", "clusters", "classes",
//  "confusion": [truth][predicted],
//  "per_class": {"car": {"precision", "recall", "support"}, ...}}.
// Fractions in [0, 1]; a precision with no prediction of the class, or a
// recall with no cluster of it, is 0.
// Several evaluations as one: confusions summed, the mean NLL weighted by
// each one's clusters, the per-cluster labels, probabilities and sources
// concatenated, the accuracies recomputed (the folds of a cross-validation,
// the frames of an image pass).
ClusterEval pool_cluster_evals(const std::vector<const ClusterEval*>& evals);

// The bootstrap over frames (frame_bootstrap.hpp) of clusters scored by
// evaluate_clusters (their labels, sources and argmax predictions); one or
// more evaluations pooled, e.g. the folds of a cross-validation. A cluster
// without a source (-1) counts as a frame of its own.
FrameBootstrap bootstrap_cluster_evals(const std::vector<const ClusterEval*>& evals, int resamples = 2000,
                                       uint64_t seed = 1);

nlohmann::json detector_eval_json(const ClusterEval& ev);

// The same as a fixed-width text table (per-class rows, then the confusion
// matrix).
std::string detector_eval_table(const ClusterEval& ev);

}  // namespace roctomap
