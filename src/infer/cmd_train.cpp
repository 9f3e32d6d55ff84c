// roctomap train ...: training of the networks.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "infer/commands.hpp"
#include "nn/models/pointnet.hpp"
#include "train/classes.hpp"
#include "train/detector_training.hpp"
#include "train/kitti_samples.hpp"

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
};

void run_train_detector(const TrainDetectorOptions& o) {
  DetectorTrainConfig cfg = o.train;
  cfg.out_dir = o.out;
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
    nn::Rng shuffle(cfg.seed);
    for (size_t i = all.size(); i > 1; --i) std::swap(all[i - 1], all[shuffle.below(i)]);
  } else {
    spdlog::info("simulating {} clusters per class (ranges {:.0f}-{:.0f} m)", o.per_class, o.sim.min_range,
                 o.sim.max_range);
    all = simulate_object_set(o.per_class, o.sim, cfg.seed);
  }
  const size_t nval = static_cast<size_t>(all.size() * o.val_fraction);
  std::vector<ObjectSample> val(all.begin(), all.begin() + nval), train(all.begin() + nval, all.end());
  spdlog::info("{} training and {} validation clusters", train.size(), val.size());

  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(cfg.seed);
  model.init(rng);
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
      "clusters (cars, pedestrians, cyclists, background structures as a 32-beam lidar sees them)");
  det->add_option("--out", opts->out, "Output folder (detector.h5, checkpoint.h5, metrics.csv, summary.json)")
      ->required();
  det->add_option("--kitti", opts->kitti, "KITTI object training directory (velodyne/, label_2/, calib/)")
      ->check(CLI::ExistingDirectory);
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
  det->callback([opts] { run_train_detector(*opts); });
  add_train_fusion(*train);
}

}  // namespace roctomap::cli
