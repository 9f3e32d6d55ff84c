// roctomap train ...: training of the networks.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "infer/commands.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/weights_io.hpp"
#include "core/classes.hpp"
#include "train/detector_training.hpp"
#include "train/kitti_samples.hpp"
#include "train/mapping_samples.hpp"

namespace roctomap::cli {
namespace {

struct TrainDetectorOptions {
  std::string out;
  std::string kitti;    // KITTI object training directory; empty: simulated clusters
  int kitti_frames = 0;  // 0: all
  int per_class = 300;
  float val_fraction = 0.2f;
  DetectorTrainConfig train;
  SyntheticObjectConfig sim;
  // Fine-tuning on mapping days (--data)
  std::string data;      // SemanticKITTI-layout root
  std::string days = "all";
  std::string val_days;  // empty: a held-out fraction of the clusters
  MappingSampleConfig mapping;
  std::string init;      // weights loaded before training
};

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

void run_train_detector(const TrainDetectorOptions& o) {
  DetectorTrainConfig cfg = o.train;
  cfg.out_dir = o.out;
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(cfg.seed);
  model.init(rng);
  if (!o.init.empty()) {
    nn::load_weights(o.init, store, model.architecture());
    spdlog::info("initial weights from {}", o.init);
  }
  std::vector<ObjectSample> train, val;
  if (!o.data.empty()) {
    // Fine-tuning on the mapping days' own clusters.
    MappingSampleConfig mc = o.mapping;
    mc.detector.max_points_per_cluster = o.sim.max_points;
    mc.seed = cfg.seed;
    const std::vector<std::string> available = data::list_sequences(o.data);
    MappingSampleStats st;
    train = mapping_cluster_samples(o.data, data::parse_day_list(o.days, available), mc, &st);
    log_mapping_samples(o.data + " days " + o.days, st);
    shuffle_samples(train, cfg.seed);
    if (!o.val_days.empty()) {
      MappingSampleStats vst;
      val = mapping_cluster_samples(o.data, data::parse_day_list(o.val_days, available), mc, &vst);
      log_mapping_samples("validation days " + o.val_days, vst);
    } else {
      // Clusters of nearby scans of one day are near copies: --val-days
      // gives the honest validation.
      const size_t nval = static_cast<size_t>(train.size() * o.val_fraction);
      val.assign(train.begin(), train.begin() + nval);
      train.erase(train.begin(), train.begin() + nval);
    }
  } else {
    std::vector<ObjectSample> all;
    if (!o.kitti.empty()) {
      KittiSampleConfig kc;
      kc.max_points = o.sim.max_points;
      KittiSampleStats st;
      all = kitti_object_samples(o.kitti, kc, cfg.seed, o.kitti_frames, &st);
      spdlog::info("KITTI {}: {} frames (HDL-32E rings) -> {} background, {} car, {} pedestrian, {} cyclist samples",
                   o.kitti, st.frames, st.samples_per_class[0], st.samples_per_class[1], st.samples_per_class[2],
                   st.samples_per_class[3]);
      // Shuffle before the validation split (the samples come frame by frame).
      shuffle_samples(all, cfg.seed);
    } else {
      spdlog::info("simulating {} clusters per class (ranges {:.0f}-{:.0f} m)", o.per_class, o.sim.min_range,
                   o.sim.max_range);
      all = simulate_object_set(o.per_class, o.sim, cfg.seed);
    }
    const size_t nval = static_cast<size_t>(all.size() * o.val_fraction);
    val.assign(all.begin(), all.begin() + nval);
    train.assign(all.begin() + nval, all.end());
  }
  spdlog::info("{} training and {} validation clusters", train.size(), val.size());

  const std::vector<DetectorEpoch> history = train_detector(model, train, val, cfg);

  const ClusterEval ev = evaluate_clusters(model, val, cfg.batch);
  nlohmann::json summary = {{"overall_accuracy", ev.accuracy},
                            {"mean_accuracy", ev.mean_accuracy},
                            {"loss", ev.loss},
                            {"confusion", ev.confusion},
                            {"classes", class_names()},
                            {"epochs", history.size()}};
  const std::string summary_path = (std::filesystem::path(o.out) / "summary.json").string();
  std::ofstream(summary_path) << summary.dump(2) << '\n';
  spdlog::info("validation: overall accuracy {:.3f}, mean accuracy {:.3f}", ev.accuracy, ev.mean_accuracy);
  spdlog::info("wrote {}/detector.h5, metrics.csv, summary.json", o.out);
}

}  // namespace

void add_train(CLI::App& app) {
  CLI::App* train = app.add_subcommand("train", "Train the networks");
  train->require_subcommand(1);

  auto opts = std::make_shared<TrainDetectorOptions>();
  CLI::App* det = train->add_subcommand(
      "detector",
      "Train the single-scan detector (PointNet with objectness pooling): on a KITTI object\n"
      "directory (--kitti: objects from the label boxes, background from clusters in the camera's\n"
      "view that touch no box, HDL-64E converted to HDL-32E rings), or else on simulated object\n"
      "clusters (cars, pedestrians, cyclists, background structures as a 32-beam lidar sees them);\n"
      "or fine-tune on mapping days (--data, --days: the detector's own clusters of the labelled\n"
      "scans, each labelled by the majority of its points), by default with lr 0.001 and 10 epochs");
  det->add_option("--out", opts->out, "Output folder (detector.h5, checkpoint.h5, metrics.csv, summary.json)")
      ->required();
  det->add_option("--kitti", opts->kitti, "KITTI object training directory (velodyne/, label_2/, calib/)")
      ->check(CLI::ExistingDirectory);
  det->add_option("--data", opts->data, "Fine-tune on the clusters of this dataset's days (SemanticKITTI layout)")
      ->check(CLI::ExistingDirectory)
      ->excludes("--kitti");
  det->add_option("--days", opts->days, "Days (sequences) of --data to train on: 01-07, 01,03, all")
      ->capture_default_str()->needs("--data");
  det->add_option("--val-days", opts->val_days, "Days of --data for validation (default: --val-fraction of the clusters)")
      ->needs("--data");
  det->add_option("--scan-stride", opts->mapping.scan_stride, "Use every K-th scan of a day (--data)")
      ->capture_default_str()->check(CLI::PositiveNumber)->needs("--data");
  det->add_option("--max-background-ratio", opts->mapping.max_background_ratio,
                  "Background clusters kept per object cluster (--data; 0: all)")
      ->capture_default_str()->check(CLI::NonNegativeNumber)->needs("--data");
  det->add_option("--init", opts->init, "Initial weights (a detector.h5, architecture checked)")->check(CLI::ExistingFile);
  det->add_option("--kitti-frames", opts->kitti_frames, "Use only the first N KITTI frames (0: all)")->capture_default_str();
  det->add_option("--epochs", opts->train.epochs, "Epochs")->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--lr", opts->train.lr, "Initial learning rate (Adam)")->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--lr-decay", opts->train.lr_decay, "Learning-rate decay per epoch")
      ->capture_default_str()->check(CLI::Range(0.0f, 1.0f));
  det->add_option("--batch", opts->train.batch, "Clusters per mini-batch")->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--clip", opts->train.clip_grad_norm, "Gradient-norm clipping (0: off)")->capture_default_str();
  det->add_option("--per-class", opts->per_class, "Simulated clusters per class")
      ->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--val-fraction", opts->val_fraction, "Fraction held out for validation")
      ->capture_default_str()->check(CLI::Range(0.0f, 0.9f));
  det->add_option("--max-points", opts->sim.max_points, "Points per cluster at most")->capture_default_str();
  det->add_option("--seed", opts->train.seed, "Random seed (data, initialisation, shuffling)")->capture_default_str();
  det->add_flag("--resume", opts->train.resume, "Continue from OUT/checkpoint.h5 if present");
  det->add_flag("!--no-class-weights", opts->train.class_weights, "Do not weight the loss by inverse class frequency");
  det->add_flag("!--no-augment", opts->train.random_yaw, "No random yaw rotation of the clusters");
  det->add_flag("!--quiet", opts->train.progress, "No progress bar");
  det->callback([opts, det] {
    // The paper's fine-tuning: lr 0.001 for 10 epochs, unless given.
    if (!opts->data.empty()) {
      if (det->get_option("--lr")->count() == 0) opts->train.lr = 0.001f;
      if (det->get_option("--epochs")->count() == 0) opts->train.epochs = 10;
    }
    run_train_detector(*opts);
  });
  add_train_fusion(*train);
}

}  // namespace roctomap::cli
