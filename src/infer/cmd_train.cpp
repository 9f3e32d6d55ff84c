// roctomap train detector: options into pipeline::TrainDetectorJob.
#include <cstdio>
#include <map>
#include <memory>

#include "infer/commands.hpp"
#include "pipeline/train_detector_job.hpp"
#include "train/detector_eval.hpp"

namespace roctomap::cli {

void add_train(CLI::App& app) {
  CLI::App* train = app.add_subcommand("train", "Train the networks");
  train->require_subcommand(1);

  auto opts = std::make_shared<pipeline::TrainDetectorJob>();
  // Pretraining's recipe (docs/DESIGN.md, "Weight averaging and dropout"):
  // fine-tuning (--data) keeps its own, below.
  opts->train.ema = pipeline::kPretrainEma;
  opts->train.dropout = pipeline::kPretrainDropout;
  CLI::App* det = train->add_subcommand(
      "detector",
      "Train the single-scan detector (PointNet with objectness pooling): on a KITTI object\n"
      "directory (--kitti: the detector's clusters of the scans converted to HDL-32E rings, each\n"
      "labelled by the majority of its points, plus the points of each label box), or else on simulated object\n"
      "clusters (cars, pedestrians, cyclists, background structures as a 32-beam lidar sees them);\n"
      "or fine-tune on mapping days (--data, --days: the detector's own clusters of the labelled\n"
      "scans, each labelled by the majority of its points), by default with lr 0.001 and 10 epochs");
  det->add_option("--out", opts->train.out_dir, "Output folder (detector.h5, checkpoint.h5, metrics.csv, summary.json)")
      ->required();
  det->add_option("--kitti", opts->kitti_dir, "KITTI object training directory (velodyne/, label_2/, calib/)")
      ->check(CLI::ExistingDirectory);
  det->add_option("--data", opts->data_root, "Fine-tune on the clusters of this dataset's days (SemanticKITTI layout)")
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
  const std::map<std::string, KittiSamples> kitti_samples = {
      {"clusters", KittiSamples::Clusters}, {"boxes", KittiSamples::Boxes}, {"both", KittiSamples::ClustersAndBoxes}};
  det->add_option("--kitti-samples", opts->kitti_samples,
                  "KITTI training samples: the detector's majority-labelled clusters, the box points, or both")
      ->transform(CLI::CheckedTransformer(kitti_samples, CLI::ignore_case))->default_str("both")->needs("--kitti");
  det->add_option("--kitti-ring-phases", opts->kitti_ring_phases,
                  "With --kitti: convert each training scan to HDL-32E rings this many times, the beams shifted by "
                  "a fraction of their spacing (1: once; validation and scoring always once)")
      ->capture_default_str()->check(CLI::Range(1, 16))->needs("--kitti");
  det->add_option("--mix-sim", opts->mix_sim_per_class,
                  "With --kitti: add this many simulated clusters per class to the training side")
      ->capture_default_str()->check(CLI::NonNegativeNumber)->needs("--kitti");
  det->add_option("--mix-sim-background", opts->mix_sim_background,
                  "With --kitti: add this many simulated background clusters (no simulated objects)")
      ->capture_default_str()->check(CLI::NonNegativeNumber)->needs("--kitti");
  det->add_option("--kitti-raw", opts->kitti_raw,
                  "With --kitti: KITTI raw drives with tracklet_labels.xml (DATE/DATE_drive_NNNN_sync, repeatable) "
                  "whose scans add training samples, never validation ones")
      ->check(CLI::ExistingDirectory)->needs("--kitti");
  det->add_option("--kitti-raw-stride", opts->kitti_raw_stride, "Use every K-th scan of a --kitti-raw drive")
      ->capture_default_str()->check(CLI::PositiveNumber)->needs("--kitti-raw");
  auto cv_folds = std::make_shared<int>(0);
  det->add_option("--cv", *cv_folds,
                  "With --kitti: K-fold cross-validation by frame (OUT/fold-K/, OUT/cv.json, OUT/images/) instead of one training")
      ->check(CLI::Range(2, 100))->needs("--kitti");
  det->add_option("--epochs", opts->train.epochs, "Epochs (40 with --kitti and 10 with --data unless given)")->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--lr", opts->train.lr, "Initial learning rate (Adam)")->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--lr-decay", opts->train.lr_decay, "Learning-rate decay per epoch")
      ->capture_default_str()->check(CLI::Range(0.0f, 1.0f));
  det->add_option("--batch", opts->train.batch, "Clusters per mini-batch")->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--clip", opts->train.clip_grad_norm, "Gradient-norm clipping (0: off)")->capture_default_str();
  det->add_option("--weight-decay", opts->train.weight_decay, "L2 weight decay (Adam)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  det->add_option("--ema", opts->train.ema,
                  "Exponential moving average of the weights, decay per mini-batch (0: off, the last weights)")
      ->capture_default_str()->check(CLI::Range(0.0f, 0.9999f));
  det->add_option("--dropout", opts->train.dropout, "Dropout on the object feature before the classifier")
      ->capture_default_str()->check(CLI::Range(0.0f, 0.9f));
  det->add_option("--per-class", opts->per_class, "Simulated clusters per class")
      ->capture_default_str()->check(CLI::PositiveNumber);
  det->add_option("--val-fraction", opts->val_fraction, "Fraction held out for validation (--kitti: whole frames)")
      ->capture_default_str()->check(CLI::Range(0.0f, 0.9f));
  det->add_option("--max-points", opts->sim.max_points, "Points per cluster at most")->capture_default_str();
  det->add_option("--seed", opts->train.seed, "Random seed (data, initialisation, shuffling)")->capture_default_str();
  det->add_flag("--resume", opts->train.resume, "Continue from OUT/checkpoint.h5 if present");
  det->add_option("--steps", opts->train.steps_per_epoch, "Mini-batches per epoch (0: one pass over the clusters)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  det->add_option("--class-balance", opts->train.class_balance,
                  "Batches drawn with p(class) ~ count^(1 - B): 0 the natural mix, 1 every class equally often")
      ->capture_default_str()->check(CLI::Range(0.0f, 1.0f));
  det->add_flag("--class-weights,!--no-class-weights", opts->train.class_weights,
                "Weight the loss by the inverse class frequency of the drawn mix")->capture_default_str();
  det->add_flag("!--no-augment", opts->train.augment,
                "No augmentation (rotation about z, scaling, jitter, point dropout, occlusion): clusters only centred");
  det->add_flag("!--no-band-merge", opts->mapping.detector.cluster.merge_across_bands,
                "Cluster each range band alone (the published scheme): objects across a band boundary are cut in two");
  det->add_flag("!--z-centred", opts->mapping.detector.z_from_ground,
                "Centre z on the cluster's mean like x and y (detectors before the height above the ground)");
  det->add_flag("!--quiet", opts->train.progress, "No progress bar");
  det->callback([opts, det, cv_folds] {
    // The paper's fine-tuning: lr 0.001 for 10 epochs, unless given.
    // The experiment's fine-tuning (experiment_preset.cpp): one pass an epoch, class weights.
    if (!opts->data_root.empty()) {
      if (det->get_option("--lr")->count() == 0) opts->train.lr = 0.001f;
      if (det->get_option("--epochs")->count() == 0) opts->train.epochs = 10;
      if (det->get_option("--steps")->count() == 0) opts->train.steps_per_epoch = 0;
      if (det->get_option("--class-balance")->count() == 0) opts->train.class_balance = 0.0f;
      if (det->get_option("--class-weights")->count() == 0) opts->train.class_weights = true;
      if (det->get_option("--ema")->count() == 0) opts->train.ema = 0.0f;
      if (det->get_option("--dropout")->count() == 0) opts->train.dropout = 0.0f;
    }
    if (!opts->kitti_dir.empty() && det->get_option("--epochs")->count() == 0)
      opts->train.epochs = pipeline::kKittiPretrainEpochs;
    if (*cv_folds > 0) {
      const pipeline::DetectorCvResult r = pipeline::run_detector_cv(*opts, *cv_folds);
      std::printf("%d-fold cross-validation by frame on %s (wrote %s/cv.json)\n\n%s", *cv_folds,
                  opts->kitti_dir.c_str(), opts->train.out_dir.c_str(), detector_eval_table(r.pooled).c_str());
      std::printf("overall accuracy %.3f, mean accuracy %.3f\n", r.pooled.accuracy, r.pooled.mean_accuracy);
      std::printf("95%% intervals over frames (bootstrap, %d resamples): overall accuracy %.3f-%.3f, "
                  "mean accuracy %.3f-%.3f\n",
                  r.bootstrap.resamples, r.bootstrap.overall_accuracy.low, r.bootstrap.overall_accuracy.high,
                  r.bootstrap.mean_accuracy.low, r.bootstrap.mean_accuracy.high);
      return;
    }
    pipeline::run_train_detector(*opts);
  });
  add_train_fusion(*train);
}

}  // namespace roctomap::cli
