#include "train/detector_training.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "mapping/detector.hpp"
#include "nn/optim.hpp"
#include "nn/weights_io.hpp"
#include "core/classes.hpp"
#include "core/thread_governor.hpp"
#include "train/class_sampler.hpp"
#include "train/progress.hpp"
#include "train/training_log.hpp"

namespace roctomap {
namespace {

// Inverse-frequency weights of the mix the batches are drawn from.
std::vector<float> inverse_frequency_weights(const std::vector<ObjectSample>& set, float balance) {
  std::vector<int64_t> count(kNumClasses, 0);
  for (const auto& s : set)
    if (s.label >= 0) ++count[s.label];
  const std::vector<double> p = class_draw_probabilities(count, balance);
  std::vector<float> w(kNumClasses, 1.0f);
  for (int c = 0; c < kNumClasses; ++c) w[c] = p[c] > 0 ? static_cast<float>(1.0 / (kNumClasses * p[c])) : 0.0f;
  return w;
}

// The clusters of one epoch, in order: a shuffled pass over the set for the
// natural mix, else class-balanced draws.
std::vector<size_t> epoch_order(const std::vector<ObjectSample>& set, const DetectorTrainConfig& cfg,
                                size_t draws, nn::Rng& rng) {
  if (cfg.class_balance == 0.0f && draws == set.size()) {
    std::vector<size_t> order(set.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    return order;
  }
  std::vector<int> labels(set.size());
  for (size_t i = 0; i < set.size(); ++i) labels[i] = set[i].label;
  return balanced_draws(labels, kNumClasses, cfg.class_balance, draws, rng);
}

// Exchanges the store's parameters with `other` (the weight average, same flat layout).
void swap_values(nn::ParamStore& store, nn::Tensor& other) {
  nn::Tensor v = store.flat_values();
  std::swap_ranges(v.data(), v.data() + v.numel(), other.data());
}

nn::WeightsMeta detector_meta(const nn::PointNet& model, bool z_from_ground) {
  return trained_model_meta(model.architecture(), "detector", "input_normalisation",
                            mapping::detector_input_attribute(z_from_ground));
}

// loss.png and accuracy.png beside metrics.csv.
std::vector<CurvePlot> detector_curves() {
  return {{"loss.png", "Detector training: loss", "cross-entropy", false,
           {{"train", "train_loss", 0}, {"validation", "val_loss", 1}}},
          {"accuracy.png", "Detector training: accuracy", "accuracy", true,
           {{"train", "train_accuracy", 0}, {"validation", "val_accuracy", 1}}}};
}

}  // namespace

ClusterBatch make_batch(const std::vector<ObjectSample>& set, const std::vector<size_t>& order,
                        size_t first, size_t last, nn::Rng* rng, const ClusterAugmentConfig& augmentation,
                        bool z_from_ground) {
  ClusterBatch b;
  // Augmentation changes the point counts: the clusters go through one
  // buffer, then into the batch tensor.
  std::vector<float> all, pts;
  for (size_t i = first; i < last; ++i) {
    const ObjectSample& s = set[order[i]];
    const float ground_z = z_from_ground ? s.ground_z : std::numeric_limits<float>::quiet_NaN();
    if (rng) {
      augment_cluster(s.points, augmentation, *rng, pts, ground_z);
    } else {
      pts = s.points;
      centre_points(pts, ground_z);
    }
    all.insert(all.end(), pts.begin(), pts.end());
    b.segment.insert(b.segment.end(), pts.size() / 3, static_cast<int32_t>(i - first));
    b.labels.push_back(s.label);
  }
  b.points = nn::Tensor::empty(nn::Shape{static_cast<int64_t>(all.size() / 3), 3});
  std::copy(all.begin(), all.end(), b.points.data());
  return b;
}

ClusterEval evaluate_clusters(const nn::PointNet& model, const std::vector<ObjectSample>& set, int batch,
                              bool z_from_ground) {
  ClusterEval ev;
  ev.confusion.assign(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
  std::vector<size_t> order(set.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  double loss = 0;
  int64_t counted = 0;
  for (size_t first = 0; first < set.size(); first += batch) {
    const size_t last = std::min(set.size(), first + batch);
    ClusterBatch b = make_batch(set, order, first, last, nullptr, {}, z_from_ground);
    nn::Tensor features, probs;
    model.infer(b.points, b.segment, static_cast<int64_t>(last - first), &features, &probs);
    for (size_t k = 0; k < last - first; ++k) {
      const int y = b.labels[k];
      if (y < 0) continue;
      const float* p = probs.data() + k * kNumClasses;
      const int pred = static_cast<int>(std::max_element(p, p + kNumClasses) - p);
      ++ev.confusion[y][pred];
      ev.labels.push_back(y);
      ev.sources.push_back(set[order[first + k]].source);
      ev.probs.insert(ev.probs.end(), p, p + kNumClasses);
      loss -= std::log(std::max(p[y], 1e-12f));
      ++counted;
    }
  }
  int64_t correct = 0, present = 0;
  double mean_acc = 0;
  for (int c = 0; c < kNumClasses; ++c) {
    int64_t row = 0;
    for (int64_t v : ev.confusion[c]) row += v;
    correct += ev.confusion[c][c];
    if (row > 0) {
      mean_acc += static_cast<double>(ev.confusion[c][c]) / row;
      ++present;
    }
  }
  ev.loss = counted ? loss / counted : 0;
  ev.accuracy = counted ? static_cast<double>(correct) / counted : 0;
  ev.mean_accuracy = present ? mean_acc / present : 0;
  return ev;
}

std::vector<DetectorEpoch> train_detector(nn::PointNet& model, const std::vector<ObjectSample>& train,
                                          const std::vector<ObjectSample>& val,
                                          const DetectorTrainConfig& cfg) {
  namespace fs = std::filesystem;
  if (train.empty()) throw std::invalid_argument("train_detector: no training clusters");
  fs::create_directories(cfg.out_dir);
  const std::string final_path = (fs::path(cfg.out_dir) / "detector.h5").string();

  nn::ParamStore& store = model.store();
  nn::Adam adam(store, nn::AdamOptions{.lr = cfg.lr, .weight_decay = cfg.weight_decay, .ema = cfg.ema});
  TrainingLog<DetectorEpoch> log(cfg.out_dir, detector_curves());
  log.resume(cfg.resume, store, adam, model.architecture(), "detector");
  const int start_epoch = log.start_epoch();
  const nn::NllOptions loss_opt =
      training_loss(cfg.class_weights ? inverse_frequency_weights(train, cfg.class_balance) : std::vector<float>{});

  const size_t nbatches = cfg.steps_per_epoch > 0 ? static_cast<size_t>(cfg.steps_per_epoch)
                                                  : (train.size() + cfg.batch - 1) / cfg.batch;
  const size_t draws = cfg.steps_per_epoch > 0 ? nbatches * cfg.batch : train.size();
  nn::Tape tape;
  // Each step's thread count chosen from the steps' times per point (the
  // weights are the same bits for every count; core/thread_governor.hpp).
  core::GovernedThreads threads(cfg.adaptive_threads);
  for (int epoch = start_epoch; epoch < cfg.epochs; ++epoch) {
    // Each epoch's shuffle and augmentation depend on (seed, epoch) alone, so
    // a resumed run sees exactly the batches of an uninterrupted one.
    nn::Rng rng(cfg.seed * 1000003ull + static_cast<uint64_t>(epoch));
    const std::vector<size_t> order = epoch_order(train, cfg, draws, rng);
    adam.set_lr(nn::exponential_lr(cfg.lr, cfg.lr_decay, epoch));

    ProgressBar bar("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(cfg.epochs),
                    static_cast<int64_t>(nbatches), cfg.progress ? stderr : nullptr);
    double loss_sum = 0;
    int64_t correct = 0, seen = 0;
    for (size_t bi = 0; bi < nbatches; ++bi) {
      const size_t first = bi * cfg.batch, last = std::min(order.size(), first + cfg.batch);
      ClusterBatch b =
          make_batch(train, order, first, last, cfg.augment ? &rng : nullptr, cfg.augmentation, cfg.z_from_ground);
      core::GovernedThreads::Unit unit(threads, static_cast<double>(b.segment.size()));
      store.zero_grad();
      nn::PointNet::Output out = model.forward(&tape, b.points, b.segment, static_cast<int64_t>(last - first),
                                               cfg.dropout, cfg.dropout > 0 ? &rng : nullptr);
      nn::Var loss = nn::cross_entropy(out.logits, b.labels, loss_opt);
      tape.backward(loss);
      tape.clear();
      if (cfg.clip_grad_norm > 0) nn::clip_grad_norm(store, cfg.clip_grad_norm);
      adam.step();
      loss_sum += loss.value.at(0) * static_cast<double>(last - first);
      for (size_t k = 0; k < last - first; ++k) {
        const float* l = out.logits.value.data() + k * kNumClasses;
        correct += (std::max_element(l, l + kNumClasses) - l) == b.labels[k];
      }
      seen += static_cast<int64_t>(last - first);
      if (cfg.progress) {
        char status[96];
        std::snprintf(status, sizeof status, "loss %.4f acc %.3f", loss_sum / seen,
                      static_cast<double>(correct) / seen);
        bar.update(static_cast<int64_t>(bi + 1), status);
      }
    }
    DetectorEpoch e;
    e.epoch = epoch + 1;
    e.lr = adam.lr();
    e.train_loss = loss_sum / seen;
    e.train_accuracy = static_cast<double>(correct) / seen;
    if (!val.empty()) {
      if (adam.averaging()) swap_values(store, adam.average());
      record_validation(e, evaluate_clusters(model, val, cfg.batch, cfg.z_from_ground));
      if (adam.averaging()) swap_values(store, adam.average());
    }
    e.seconds = bar.elapsed_seconds();
    if (cfg.progress) {
      char status[128];
      std::snprintf(status, sizeof status, "loss %.4f acc %.3f | val loss %.4f acc %.3f",
                    e.train_loss, e.train_accuracy, e.val_loss, e.val_accuracy);
      bar.finish(status);
    }
    nn::CheckpointInfo info;
    info.meta = detector_meta(model, cfg.z_from_ground);
    info.epoch = epoch + 1;
    log.end_epoch(e, info, store, adam);
  }
  // The trained model is the average (the checkpoint keeps both for resume).
  if (adam.averaging()) swap_values(store, adam.average());
  nn::save_weights(final_path, store, detector_meta(model, cfg.z_from_ground));
  return log.history();
}

}  // namespace roctomap
