#pragma once
// Training the single-scan classifier (PointNet with objectness pooling) on
// labelled clusters: Eq. 5, mini-batches of clusters drawn class-balanced
// (class_sampler.hpp), lidar-like augmentation (cluster_augment.hpp), Adam,
// exponential decay of the learning rate per epoch, an atomic checkpoint
// every epoch and exact resume.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/thread_governor.hpp"
#include "nn/models/pointnet.hpp"
#include "train/cluster_augment.hpp"
#include "train/synthetic_objects.hpp"

namespace roctomap {

struct DetectorTrainConfig {
  // Optimisation (the paper: 20 epochs, lr 0.005, decay 0.95 per epoch; with
  // He initialisation lr 0.005 overshoots on a few hundred real clusters).
  int epochs = 20;
  float lr = 0.001f;
  float lr_decay = 0.95f;
  int batch = 32;              // clusters per mini-batch
  float clip_grad_norm = 0.0f; // 0: off
  float weight_decay = 0.0f;   // Adam's L2 term
  // Weight averaging: > 0 keeps an exponential moving average of the weights
  // (decay per mini-batch, nn::AdamOptions::ema); validation and the saved
  // detector use the average. 0: the last step's weights.
  float ema = 0.0f;
  float dropout = 0.0f;        // on the object feature before the classifier (training only)
  // Against class imbalance: batches drawn with p(class) ∝ n^(1 - class_balance)
  // (0: the natural mix, each cluster once an epoch in a shuffled order; 1:
  // every class equally often), and/or inverse-frequency weights in the loss
  // (of the drawn mix).
  float class_balance = 0.5f;
  bool class_weights = false;
  int steps_per_epoch = 40;    // mini-batches an epoch; 0: one pass over the clusters
  bool augment = true;         // off: clusters only centred
  ClusterAugmentConfig augmentation;
  // The input frame (mapping::DetectorConfig::z_from_ground): z measured
  // from each sample's ground_z; recorded in the weight file. Off: centred.
  bool z_from_ground = true;
  uint64_t seed = 1;
  // Output: DIR/checkpoint.h5 (every epoch), DIR/detector.h5 (final),
  // DIR/metrics.csv (one row per epoch), DIR/loss.png and DIR/accuracy.png.
  std::string out_dir;
  bool resume = false;         // continue from DIR/checkpoint.h5
  bool progress = true;
  // Each step's thread count (up to OpenMP's current count) chosen from the
  // steps' times; the weights are the same for every count. On unless the
  // user fixed the count (--threads N).
  bool adaptive_threads = core::adaptive_threads();
};

struct DetectorEpoch {
  int epoch = 0;  // 1-based
  float lr = 0;
  double train_loss = 0, train_accuracy = 0;
  double val_loss = 0, val_accuracy = 0, val_mean_accuracy = 0;
  double seconds = 0;
  // The fields in order: metrics.csv's columns, the checkpoint's history (TrainingLog).
  template <class Self, class F>
  static void fields(Self& e, F&& f) {
    f("epoch", e.epoch), f("lr", e.lr), f("train_loss", e.train_loss), f("train_accuracy", e.train_accuracy);
    f("val_loss", e.val_loss), f("val_accuracy", e.val_accuracy), f("val_mean_accuracy", e.val_mean_accuracy);
    f("seconds", e.seconds);
  }
};

// Classification metrics of the model on a set of clusters.
struct ClusterEval {
  double loss = 0, accuracy = 0, mean_accuracy = 0;
  std::vector<std::vector<int64_t>> confusion;  // [truth][predicted]
  // evaluate_clusters: each scored cluster's label and class probabilities
  // [clusters, classes] (what a post-hoc prior correction works on).
  std::vector<int32_t> labels;
  std::vector<float> probs;
  std::vector<int64_t> sources;  // each scored cluster's ObjectSample::source (its frame)
};
ClusterEval evaluate_clusters(const nn::PointNet& model, const std::vector<ObjectSample>& set, int batch,
                              bool z_from_ground = true);

// Trains `model` (whose store is initialised, or restored when resuming) and
// returns the metrics of every epoch so far (resumed epochs included).
std::vector<DetectorEpoch> train_detector(nn::PointNet& model, const std::vector<ObjectSample>& train,
                                          const std::vector<ObjectSample>& val,
                                          const DetectorTrainConfig& cfg);

// Packs clusters [first, last) of `set` (in `order`) into one batch:
// points in the input frame [N, 3] (z from each sample's ground_z with
// z_from_ground, centred otherwise), segment ids and labels; augmented when
// `rng` is given.
struct ClusterBatch {
  nn::Tensor points;
  std::vector<int32_t> segment;
  std::vector<int32_t> labels;
};
ClusterBatch make_batch(const std::vector<ObjectSample>& set, const std::vector<size_t>& order,
                        size_t first, size_t last, nn::Rng* rng = nullptr,
                        const ClusterAugmentConfig& augmentation = {}, bool z_from_ground = true);

}  // namespace roctomap
