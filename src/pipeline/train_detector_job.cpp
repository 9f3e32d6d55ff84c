#include "pipeline/train_detector_job.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/classes.hpp"
#include "data/day_list.hpp"
#include "data/kitti_object.hpp"
#include "data/semantickitti.hpp"
#include "mapping/detector.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/weights_io.hpp"
#include "pipeline/stage.hpp"
#include "train/detector_eval.hpp"
#include "train/kitti_cluster_images.hpp"
#include "train/kitti_raw_samples.hpp"
#include "train/kitti_samples.hpp"
#include "train/sample_split.hpp"
#include "core/atomic_file.hpp"

namespace roctomap::pipeline {
namespace {

void log_mapping_samples(const std::string& what, const MappingSampleStats& st) {
  spdlog::info("{}: {} scans, {} clusters -> {} background, {} car, {} pedestrian, {} cyclist "
               "(skipped: {} without majority, {} unlabelled; {} background dropped)",
               what, st.scans, st.clusters, st.samples_per_class[0], st.samples_per_class[1],
               st.samples_per_class[2], st.samples_per_class[3], st.skipped_no_majority, st.skipped_unlabelled,
               st.background_dropped);
}

void shuffle_samples(std::vector<ObjectSample>& all, uint64_t seed) {
  nn::Rng shuffle(seed);
  for (size_t i = all.size(); i > 1; --i) std::swap(all[i - 1], all[shuffle.below(i)]);
}

// The sampling of job's KITTI scans; `training` converts each scan
// job.kitti_ring_phases times, scoring once.
KittiSampleConfig kitti_sample_config(const TrainDetectorJob& job, KittiSamples which, bool training) {
  KittiSampleConfig kc;
  kc.samples = which;
  kc.ring_phases = training ? job.kitti_ring_phases : 1;
  kc.max_points = training ? std::max(job.sim.max_points, kKittiStoredPoints) : job.sim.max_points;
  kc.ground = job.mapping.detector.ground;
  kc.clusters = job.mapping.detector.cluster;
  return kc;
}

std::vector<ObjectSample> kitti_samples(const TrainDetectorJob& job, KittiSamples which, bool training) {
  const KittiSampleConfig kc = kitti_sample_config(job, which, training);
  KittiSampleStats st;
  std::vector<ObjectSample> all = kitti_object_samples(job.kitti_dir, kc, job.train.seed, job.kitti_frames, &st);
  spdlog::info("KITTI {}: {} frames (HDL-32E rings{}) -> {} background, {} car, {} pedestrian, {} cyclist samples ({})",
               job.kitti_dir, st.frames,
               kc.ring_phases > 1 ? fmt::format(", {} ring phases", kc.ring_phases) : std::string(),
               st.samples_per_class[0], st.samples_per_class[1], st.samples_per_class[2], st.samples_per_class[3],
               which == KittiSamples::Boxes ? "box points" : which == KittiSamples::Clusters ? "clusters" : "clusters and box points");
  return all;
}

// What KITTI training adds to its training side, never held out: simulated
// clusters and the clusters of KITTI raw drives (their source stays -1).
std::vector<ObjectSample> extra_training_samples(const TrainDetectorJob& job) {
  std::vector<ObjectSample> extra;
  if (job.mix_sim_per_class > 0) {
    spdlog::info("adding {} simulated clusters per class", job.mix_sim_per_class);
    extra = simulate_object_set(job.mix_sim_per_class, job.sim, job.train.seed + 17);
  }
  if (job.mix_sim_background > 0) {
    // Simulated objects do not look like KITTI's; simulated background
    // structures only widen what background looks like.
    spdlog::info("adding {} simulated background clusters", job.mix_sim_background);
    nn::Rng rng(job.train.seed + 19);
    for (int i = 0; i < job.mix_sim_background; ++i) extra.push_back(simulate_object(kBackground, job.sim, rng));
  }
  for (const std::string& drive : job.kitti_raw) {
    KittiSampleStats st;
    std::vector<ObjectSample> raw =
        kitti_raw_samples(drive, kitti_sample_config(job, job.kitti_samples, true), job.kitti_raw_stride, job.train.seed, &st);
    spdlog::info("KITTI raw {}: {} scans (1 in {}, HDL-32E rings) -> {} background, {} car, {} pedestrian, {} cyclist "
                 "samples",
                 drive, st.frames, job.kitti_raw_stride, st.samples_per_class[0], st.samples_per_class[1],
                 st.samples_per_class[2], st.samples_per_class[3]);
    extra.insert(extra.end(), std::make_move_iterator(raw.begin()), std::make_move_iterator(raw.end()));
  }
  return extra;
}

void add_extra(const TrainDetectorJob& job, const std::vector<ObjectSample>& extra, std::vector<ObjectSample>& train) {
  if (extra.empty()) return;
  train.insert(train.end(), extra.begin(), extra.end());
  shuffle_samples(train, job.train.seed + 18);
}

// The training clusters of the job's source, shuffled where they come in order.
std::vector<ObjectSample> training_samples(const TrainDetectorJob& job, TrainDetectorResult& r) {
  const uint64_t seed = job.train.seed;
  std::vector<ObjectSample> all;
  if (!job.data_root.empty()) {
    MappingSampleConfig mc = job.mapping;
    mc.detector.max_points_per_cluster = job.sim.max_points;
    mc.seed = seed;
    all = mapping_cluster_samples(job.data_root, data::parse_day_list(job.days, data::list_sequences(job.data_root)),
                                  mc, &r.mapping);
    log_mapping_samples(job.data_root + " days " + job.days, r.mapping);
    shuffle_samples(all, seed);
  } else if (!job.kitti_dir.empty()) {
    all = kitti_samples(job, job.kitti_samples, true);
    // Shuffled before the validation split: the samples come frame by frame.
    shuffle_samples(all, seed);
  } else {
    spdlog::info("simulating {} clusters per class (ranges {:.0f}-{:.0f} m)", job.per_class, job.sim.min_range,
                 job.sim.max_range);
    all = simulate_object_set(job.per_class, job.sim, seed);
  }
  r.samples = all.size();
  return all;
}

void write_summary(const std::string& dir, const TrainDetectorResult& r) {
  const nlohmann::json summary = {{"overall_accuracy", r.val.accuracy},
                                  {"mean_accuracy", r.val.mean_accuracy},
                                  {"loss", r.val.loss},
                                  {"confusion", r.val.confusion},
                                  {"classes", class_names()},
                                  {"epochs", r.history.size()}};
  core::write_text_atomic((std::filesystem::path(dir) / "summary.json").string(), summary.dump(2) + "\n");
}

// The training configuration, in the input frame of the job's detector.
DetectorTrainConfig train_config(const TrainDetectorJob& job) {
  DetectorTrainConfig cfg = job.train;
  cfg.z_from_ground = job.mapping.detector.z_from_ground;
  // Samples stored with more points than the network takes (KITTI) show a
  // fresh subset each draw.
  cfg.augmentation.max_points = job.sim.max_points;
  return cfg;
}

// job.init into the store: its architecture, and its input frame when it
// records one, must be the job's.
void load_init(const TrainDetectorJob& job, nn::ParamStore& store, const nn::PointNet& model) {
  const nn::WeightsMeta meta = nn::load_weights(job.init, store, model.architecture());
  const std::optional<bool> frame = mapping::detector_input_of(meta, job.init);
  if (frame && *frame != job.mapping.detector.z_from_ground)
    throw nn::WeightsError(job.init + ": the initial weights were trained on '" + mapping::detector_input_attribute(*frame) +
                           "', this training uses '" +
                           mapping::detector_input_attribute(job.mapping.detector.z_from_ground) +
                           "' (--z-centred chooses the centred frame)");
}

}  // namespace

TrainDetectorResult run_train_detector(const TrainDetectorJob& job) {
  const DetectorTrainConfig cfg = train_config(job);
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(cfg.seed);
  model.init(rng);
  if (!job.init.empty()) {
    load_init(job, store, model);
    spdlog::info("initial weights from {}", job.init);
  }
  TrainDetectorResult r;
  std::vector<ObjectSample> train = training_samples(job, r), val;
  if (!job.val_days.empty()) {
    MappingSampleConfig mc = job.mapping;
    mc.detector.max_points_per_cluster = job.sim.max_points;
    mc.seed = cfg.seed;
    MappingSampleStats vst;
    val = mapping_cluster_samples(job.data_root,
                                  data::parse_day_list(job.val_days, data::list_sequences(job.data_root)), mc, &vst);
    log_mapping_samples("validation days " + job.val_days, vst);
  } else if (!job.kitti_dir.empty() && job.data_root.empty()) {
    // Whole KITTI frames held out: no frame's clusters on both sides.
    SampleSplit split = split_by_source(train, job.val_fraction, cfg.seed);
    train = std::move(split.train);
    // Validated as scored: the held-out frames' clusters, one conversion,
    // the network's input cap.
    std::vector<int64_t> held;
    for (const ObjectSample& s : split.val) held.push_back(s.source);
    std::sort(held.begin(), held.end());
    held.erase(std::unique(held.begin(), held.end()), held.end());
    const KittiSampleConfig scored = kitti_sample_config(job, KittiSamples::Clusters, false);
    KittiSampleStats vst;
    for (int64_t frame : held)
      kitti_frame_samples(job.kitti_dir, static_cast<int>(frame), scored, cfg.seed, val, vst);
    add_extra(job, extra_training_samples(job), train);
  } else {
    // The first fraction of the shuffled clusters. Clusters of nearby scans of
    // one day are near copies: val_days gives the honest validation.
    const size_t nval = static_cast<size_t>(train.size() * job.val_fraction);
    val.assign(train.begin(), train.begin() + nval);
    train.erase(train.begin(), train.begin() + nval);
  }
  spdlog::info("{} training and {} validation clusters", train.size(), val.size());

  r.history = train_detector(model, train, val, cfg);
  r.val = evaluate_clusters(model, val, cfg.batch, cfg.z_from_ground);
  write_summary(cfg.out_dir, r);
  spdlog::info("validation: overall accuracy {:.3f}, mean accuracy {:.3f}", r.val.accuracy, r.val.mean_accuracy);
  spdlog::info("wrote {}/detector.h5, metrics.csv, summary.json", cfg.out_dir);
  return r;
}

}  // namespace roctomap::pipeline

namespace roctomap::pipeline {

DetectorCvResult run_detector_cv(const TrainDetectorJob& job, int folds) {
  namespace fs = std::filesystem;
  if (job.kitti_dir.empty()) throw std::invalid_argument("cross-validation needs a KITTI object folder");
  if (folds < 2) throw std::invalid_argument("cross-validation needs at least 2 folds");
  std::vector<int> frames = data::list_labelled_kitti_frames(job.kitti_dir);
  if (job.kitti_frames > 0 && static_cast<int>(frames.size()) > job.kitti_frames) frames.resize(job.kitti_frames);
  if (static_cast<int>(frames.size()) < folds)
    throw std::invalid_argument(job.kitti_dir + ": " + std::to_string(frames.size()) + " frames for " +
                                std::to_string(folds) + " folds");
  nn::Rng order_rng(job.train.seed * 31 + 5);
  for (size_t i = frames.size(); i > 1; --i) std::swap(frames[i - 1], frames[order_rng.below(i)]);
  DetectorCvResult r;
  r.fold_frames.resize(folds);
  for (size_t i = 0; i < frames.size(); ++i) r.fold_frames[i % folds].push_back(frames[i]);
  for (auto& f : r.fold_frames) std::sort(f.begin(), f.end());

  const std::vector<ObjectSample> train_all = kitti_samples(job, job.kitti_samples, true);
  const std::vector<ObjectSample> test_all = kitti_samples(job, KittiSamples::Clusters, false);
  const std::vector<ObjectSample> extra = extra_training_samples(job);
  for (int k = 0; k < folds; ++k) {
    const std::vector<int>& held = r.fold_frames[k];
    auto in_fold = [&](const ObjectSample& s) { return std::find(held.begin(), held.end(), s.source) != held.end(); };
    std::vector<ObjectSample> train, test;
    for (const ObjectSample& s : train_all)
      if (!in_fold(s)) train.push_back(s);
    for (const ObjectSample& s : test_all)
      if (in_fold(s)) test.push_back(s);
    shuffle_samples(train, job.train.seed + static_cast<uint64_t>(k));
    add_extra(job, extra, train);
    spdlog::info("fold {}/{}: {} frames held out, {} training and {} test clusters", k + 1, folds, held.size(),
                 train.size(), test.size());
    DetectorTrainConfig cfg = train_config(job);
    cfg.out_dir = (fs::path(job.train.out_dir) / ("fold-" + std::to_string(k + 1))).string();
    nn::ParamStore store;
    nn::PointNet model(store);
    nn::Rng rng(cfg.seed);
    model.init(rng);
    if (!job.init.empty()) load_init(job, store, model);
    train_detector(model, train, test, cfg);
    ClusterEval ev = evaluate_clusters(model, test, cfg.batch, cfg.z_from_ground);
    spdlog::info("fold {}: overall accuracy {:.3f}, mean accuracy {:.3f}", k + 1, ev.accuracy, ev.mean_accuracy);
    // What this fold's model makes of the frames it did not see.
    const std::vector<KittiClusterRecord> seen = write_kitti_cluster_images(
        model, job.kitti_dir, kitti_sample_config(job, KittiSamples::Clusters, false), cfg.z_from_ground,
        (fs::path(job.train.out_dir) / "images").string(), 0, held, job.train.seed);
    r.clusters.insert(r.clusters.end(), seen.begin(), seen.end());
    r.folds.push_back(std::move(ev));
  }
  std::vector<const ClusterEval*> folds_scored;
  for (const ClusterEval& ev : r.folds) folds_scored.push_back(&ev);
  r.pooled = pool_cluster_evals(folds_scored);
  r.bootstrap = bootstrap_cluster_evals({&r.pooled}, 2000, job.train.seed);
  nlohmann::json j = detector_eval_json(r.pooled);
  j["frame_bootstrap"] = frame_bootstrap_json(r.bootstrap);
  j["source"] = job.kitti_dir;
  j["folds"] = nlohmann::json::array();
  for (int k = 0; k < folds; ++k) {
    nlohmann::json f = detector_eval_json(r.folds[k]);
    f["frames"] = r.fold_frames[k];
    f["labels"] = r.folds[k].labels;
    f["probs"] = r.folds[k].probs;
    j["folds"].push_back(f);
  }
  core::write_text_atomic((fs::path(job.train.out_dir) / "cv.json").string(), j.dump(2) + "\n");
  write_cluster_csv((fs::path(job.train.out_dir) / "images" / "clusters.csv").string(), r.clusters);
  return r;
}

}  // namespace roctomap::pipeline
