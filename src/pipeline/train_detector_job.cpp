#include "pipeline/train_detector_job.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/classes.hpp"
#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/weights_io.hpp"
#include "pipeline/stage.hpp"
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
    KittiSampleConfig kc;
    kc.max_points = job.sim.max_points;
    KittiSampleStats st;
    all = kitti_object_samples(job.kitti_dir, kc, seed, job.kitti_frames, &st);
    spdlog::info("KITTI {}: {} frames (HDL-32E rings) -> {} background, {} car, {} pedestrian, {} cyclist samples",
                 job.kitti_dir, st.frames, st.samples_per_class[0], st.samples_per_class[1], st.samples_per_class[2],
                 st.samples_per_class[3]);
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

}  // namespace

TrainDetectorResult run_train_detector(const TrainDetectorJob& job) {
  const DetectorTrainConfig& cfg = job.train;
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(cfg.seed);
  model.init(rng);
  if (!job.init.empty()) {
    nn::load_weights(job.init, store, model.architecture());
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
    val = std::move(split.val);
  } else {
    // The first fraction of the shuffled clusters. Clusters of nearby scans of
    // one day are near copies: val_days gives the honest validation.
    const size_t nval = static_cast<size_t>(train.size() * job.val_fraction);
    val.assign(train.begin(), train.begin() + nval);
    train.erase(train.begin(), train.begin() + nval);
  }
  spdlog::info("{} training and {} validation clusters", train.size(), val.size());

  r.history = train_detector(model, train, val, cfg);
  r.val = evaluate_clusters(model, val, cfg.batch);
  write_summary(cfg.out_dir, r);
  spdlog::info("validation: overall accuracy {:.3f}, mean accuracy {:.3f}", r.val.accuracy, r.val.mean_accuracy);
  spdlog::info("wrote {}/detector.h5, metrics.csv, summary.json", cfg.out_dir);
  return r;
}

}  // namespace roctomap::pipeline
