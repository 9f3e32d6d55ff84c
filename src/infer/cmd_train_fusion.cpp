// roctomap train fusion: options into pipeline::TrainFusionJob.
#include <memory>

#include "infer/commands.hpp"
#include "pipeline/train_fusion_job.hpp"

namespace roctomap::cli {

void add_train_fusion(CLI::App& train) {
  auto o = std::make_shared<pipeline::TrainFusionJob>();
  auto mntd = std::make_shared<std::string>("inf");
  // Parsed as a float, as always: the split compares with it (the experiment gives a double).
  auto val_fraction = std::make_shared<float>(0.1f);
  auto select = std::make_shared<std::string>(FusionTrainConfig{}.select_by_val_loss ? "loss" : "mean-accuracy");
  CLI::App* cmd = train.add_subcommand(
      "fusion",
      "Train the Recurrent-OctoMap's shared Nap-LSTM (Sec. IV-B): map the training days with the\n"
      "detector, record every object cell's (and a sample of the background cells') observation\n"
      "sequence with each day's ground-truth label (cached in --cache), then train sequence to\n"
      "sequence with truncated BPTT. Writes OUT/fusion.h5 (the best validation epoch),\n"
      "checkpoint.h5, metrics.csv, loss.png, accuracy.png, summary.json.");
  cmd->add_option("--data", o->data_root, "Dataset root (sequences/SS/...)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--days", o->days, "Training days, e.g. 01-07 or 01,03")->capture_default_str();
  cmd->add_option("--detector", o->detector, "Detector weights (roctomap train detector)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->train.out_dir, "Output folder")->required();
  cmd->add_option("--cache", o->cache, "Observation cache (default OUT/observations.h5); reused when its inputs match");
  cmd->add_option("--gt", o->ground_truth.dir, "Folder of ground-truth maps SS.ply (default DATA/groundtruth, else built)");
  cmd->add_option("--class-map", o->ground_truth.class_map,
                  "YAML class map for building ground truth from scans (default: SemanticKITTI ids)");
  cmd->add_option("--epochs", o->train.epochs, "Epochs")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--lr", o->train.lr, "Initial learning rate (Adam)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--lr-decay", o->train.lr_decay, "Learning-rate decay per epoch")
      ->capture_default_str()
      ->check(CLI::Range(0.0f, 1.0f));
  cmd->add_option("--batch", o->train.batch, "Sequences per mini-batch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--segment", o->train.segment, "Truncated BPTT: steps per unrolled segment")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--bucket-pool", o->train.bucket_pool,
                  "Length bucketing: batches per pool sorted by remaining length (0: plain shuffled batches; "
                  "faster, but trains another model)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--clip", o->train.clip_grad_norm, "Gradient-norm clipping (0: off)")->capture_default_str();
  cmd->add_option("--patience", o->train.patience,
                  "Early stopping: epochs without a better validation score (--select; 0: off)")
      ->capture_default_str();
  cmd->add_option("--select", *select,
                  "The validation score that picks the best epoch and stops early: loss or mean-accuracy")
      ->capture_default_str()
      ->check(CLI::IsMember({"loss", "mean-accuracy"}));
  cmd->add_option("--train-mntd", *mntd, "MNTD in training (the paper: inf), e.g. 1d, 100f")->capture_default_str();
  cmd->add_option("--val-fraction", *val_fraction, "Fraction of the cells held out for validation")
      ->capture_default_str()
      ->check(CLI::Range(0.0f, 0.9f));
  cmd->add_option("--background-fraction", o->recorder.background_fraction,
                  "Fraction of the background cells recorded (default: background-per-object)");
  cmd->add_option("--background-per-object", o->recorder.background_per_object,
                  "Background cells recorded per object cell")
      ->capture_default_str();
  cmd->add_option("--max-per-day", o->recorder.max_per_day, "Observations of a cell per day at most (0: all)")
      ->capture_default_str();
  cmd->add_option("--scan-stride", o->scan_stride, "Map every k-th scan only")->capture_default_str();
  cmd->add_option("--seed", o->train.seed, "Random seed (initialisation, shuffling, split)")->capture_default_str();
  cmd->add_flag("--resume", o->train.resume, "Continue from OUT/checkpoint.h5 if present");
  cmd->add_flag("--class-weights,!--no-class-weights", o->train.class_weights,
                "Weight the loss by inverse class frequency (default: plain NLL, as in the paper)");
  cmd->add_flag("!--quiet", o->train.progress, "No progress bar");
  cmd->callback([o, mntd, val_fraction, select] {
    o->train.mntd = mapping::Mntd::parse(*mntd);
    o->train.select_by_val_loss = *select == "loss";
    o->val_fraction = *val_fraction;
    pipeline::run_train_fusion(*o);
  });
}

}  // namespace roctomap::cli
