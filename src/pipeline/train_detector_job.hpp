#pragma once
// Training the single-scan detector, as `roctomap train detector` and the
// experiment's two detector stages run it: pretraining on KITTI object
// frames (kitti_dir) or simulated object clusters, or fine-tuning on the
// detector's own clusters of labelled mapping days (data_root). The
// validation set is val_days when given; for KITTI, whole frames holding at
// least val_fraction of the clusters (no frame on both sides); else the
// first val_fraction of the shuffled clusters.
//
//   OUT/detector.h5, checkpoint.h5, metrics.csv, loss.png, accuracy.png (train_detector)
//   OUT/summary.json   the final model on the validation set
#include <cstdint>
#include <string>
#include <vector>

#include "train/detector_training.hpp"
#include "train/frame_bootstrap.hpp"
#include "train/kitti_cluster_images.hpp"
#include "train/kitti_samples.hpp"
#include "train/mapping_samples.hpp"
#include "train/synthetic_objects.hpp"

namespace roctomap::pipeline {

// Pretraining's recipe beside DetectorTrainConfig's defaults, for `train
// detector` (KITTI or simulated) and the experiment's pretraining; fine-tuning
// on mapping days keeps the recipe Table I was measured with (off). Chosen by
// frame-level cross-validation (docs/DESIGN.md, "Weight averaging and dropout").
inline constexpr float kPretrainEma = 0.99f;      // DetectorTrainConfig::ema
inline constexpr float kPretrainDropout = 0.3f;   // DetectorTrainConfig::dropout
// Epochs of KITTI pretraining (`train detector --kitti` and the experiment's
// KITTI pretraining; simulated pretraining keeps DetectorTrainConfig's 20):
// with clusters merged across band boundaries, 40 epochs raised the frame-level
// CV background recall from 0.77 to 0.83 at the same mean accuracy
// (docs/DESIGN.md, "Clusters across band boundaries").
inline constexpr int kKittiPretrainEpochs = 40;
// Conversions to HDL-32E rings of each KITTI training scan (TrainDetectorJob::
// kitti_ring_phases): three beam grids 4/9 degree apart take other HDL-64E
// rings of every object, which raised the frame-level CV mean accuracy from
// 0.655 to 0.709 at the same background recall (docs/DESIGN.md, "Other rings
// of the same scans").
inline constexpr int kKittiRingPhases = 3;
// Points kept of each KITTI training sample; every draw of it in training
// takes a fresh subset of the network's input (sim.max_points), so the
// epochs see all of a near object's points (docs/DESIGN.md, "Other rings of
// the same scans"). Validation and scoring keep the input cap itself.
inline constexpr int kKittiStoredPoints = 512;

struct TrainDetectorJob {
  // Optimisation and output (train.out_dir); train.seed also seeds the data,
  // the initialisation and the shuffle before the split.
  DetectorTrainConfig train;
  std::string init;              // weights loaded before training; "" for a fresh initialisation
  float val_fraction = 0.2f;     // held out for validation (without val_days)
  // Pretraining (data_root empty): KITTI objects when kitti_dir is given, else simulated.
  std::string kitti_dir;
  int kitti_frames = 0;          // 0: all
  KittiSamples kitti_samples = KittiSamples::ClustersAndBoxes;  // training samples of kitti_dir
  // Conversions to HDL-32E rings of each training scan (KittiSampleConfig::
  // ring_phases); validation and scoring use the first only.
  int kitti_ring_phases = kKittiRingPhases;
  int per_class = 300;           // simulated clusters per class (without kitti_dir)
  int mix_sim_per_class = 0;     // with kitti_dir: simulated clusters per class added to the training side
  int mix_sim_background = 0;    // with kitti_dir: simulated background clusters only (walls, poles, bushes...)
  // With kitti_dir: KITTI raw drives with tracklets (DATE/DATE_drive_NNNN_sync)
  // whose every kitti_raw_stride-th scan adds box and cluster samples to the
  // training side (kitti_raw_samples.hpp), never to validation.
  std::vector<std::string> kitti_raw;
  int kitti_raw_stride = 5;
  SyntheticObjectConfig sim;     // its max_points bounds the clusters of every source
  // Fine-tuning on mapping days.
  std::string data_root;         // SemanticKITTI-layout root
  std::string days = "all";      // day list of data_root
  std::string val_days;          // validation days; "" for a held-out fraction
  MappingSampleConfig mapping;   // scan stride, background ratio (its seed is train.seed)
};

struct TrainDetectorResult {
  std::vector<DetectorEpoch> history;
  size_t samples = 0;            // clusters of the training source, before the split
  MappingSampleStats mapping;    // fine-tuning: the training days' clusters
  ClusterEval val;               // the final model on the validation set
};

TrainDetectorResult run_train_detector(const TrainDetectorJob& job);

// Frame-level cross-validation of KITTI pretraining (job.kitti_dir): the
// labelled frames in a seeded order are dealt into `folds` folds; for each,
// a fresh model is trained on the other folds' frames as run_train_detector
// would (job.mix_sim_per_class simulated clusters and the job.kitti_raw
// drives' samples added) and scored on the
// fold's frames as `eval detector --kitti` scores (the detector's clusters,
// majority-labelled). Writes OUT/fold-K/ (each fold's training) and
// OUT/cv.json: the pooled scores (detector_eval_json), each fold's scores
// and frames, and a 95 % bootstrap interval over frames of the pooled
// scores (frame_bootstrap.hpp); OUT/images/: each frame as its fold's model sees it
// (kitti_cluster_images.hpp) and clusters.csv, every test cluster.
struct DetectorCvResult {
  ClusterEval pooled;                   // confusion summed over the folds
  std::vector<ClusterEval> folds;
  std::vector<std::vector<int>> fold_frames;
  std::vector<KittiClusterRecord> clusters;  // every fold's test clusters, fold by fold
  FrameBootstrap bootstrap;                  // of the pooled scores, over the frames
};
DetectorCvResult run_detector_cv(const TrainDetectorJob& job, int folds);

}  // namespace roctomap::pipeline
