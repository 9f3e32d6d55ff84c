// The experiment's presets and its settings as JSON.
#include <stdexcept>

#include "pipeline/experiment.hpp"
#include "pipeline/train_detector_job.hpp"

namespace roctomap::pipeline {
using nlohmann::json;

ExperimentConfig experiment_preset(const std::string& name) {
  ExperimentConfig c;
  c.preset = name;
  // Fine-tuning as before the real-detector work: one pass over the day's
  // clusters an epoch (background already capped at 3 per object cluster),
  // inverse-frequency weights.
  c.finetune.epochs = 10;
  c.finetune.lr = 0.001f;
  c.finetune.class_balance = 0.0f;
  c.finetune.class_weights = true;
  c.finetune.steps_per_epoch = 0;
  c.pretrain.ema = kPretrainEma;
  c.pretrain.dropout = kPretrainDropout;
  if (name == "small") {
    // 20: with the detector of the band merge the Bayesian update's overall
    // accuracy came within 0.3 points (seed 1) and past (seed 2) a Nap-LSTM
    // still learning at epoch 10 (docs/DESIGN.md, "Clusters across band
    // boundaries").
    c.fusion.epochs = 20;
  } else if (name == "paper") {
    c.pretrain_per_class = 2000;
    c.finetune_scan_stride = 8;
    c.fusion.epochs = 100;
  } else {
    throw std::invalid_argument("unknown experiment preset '" + name + "' (small, paper)");
  }
  return c;
}

json detector_train_json(const DetectorTrainConfig& t) {
  const ClusterAugmentConfig& a = t.augmentation;
  json augment = nullptr;
  if (t.augment)
    augment = {{"yaw", a.yaw}, {"scale", {a.scale_min, a.scale_max}}, {"jitter_sigma", a.jitter_sigma},
               {"dropout_max", a.dropout_max}, {"occlusion_prob", a.occlusion_prob},
               {"occlusion_max", a.occlusion_max}, {"min_points", a.min_points}, {"mirror_prob", a.mirror_prob}};
  return {{"epochs", t.epochs}, {"lr", t.lr}, {"lr_decay", t.lr_decay}, {"batch", t.batch},
          {"steps_per_epoch", t.steps_per_epoch}, {"clip", t.clip_grad_norm}, {"weight_decay", t.weight_decay},
          {"ema", t.ema}, {"dropout", t.dropout}, {"class_balance", t.class_balance},
          {"class_weights", t.class_weights}, {"augment", augment}, {"seed", t.seed}};
}

json experiment_settings_json(const ExperimentConfig& c) {
  return {{"preset", c.preset},
          {"data", c.data_root.empty() ? "simulated" : c.data_root},
          {"kitti", c.kitti_dir},
          {"pretrain_mix_sim", c.pretrain_mix_sim},
          {"z_from_ground", c.z_from_ground},
          {"train_days", c.train_days},
          {"test_days", c.test_days},
          {"seed", c.seed},
          {"pretrain", detector_train_json(c.pretrain)},
          {"pretrain_per_class", c.pretrain_per_class},
          {"finetune", detector_train_json(c.finetune)},
          {"finetune_scan_stride", c.finetune_scan_stride},
          {"fusion",
           {{"epochs", c.fusion.epochs},
            {"lr", c.fusion.lr},
            {"lr_decay", c.fusion.lr_decay},
            {"batch", c.fusion.batch},
            {"segment", c.fusion.segment},
            {"bucket_pool", c.fusion.bucket_pool},
            {"packed", c.fusion.packed},
            {"patience", c.fusion.patience},
            {"select_by_val_loss", c.fusion.select_by_val_loss},
            {"clip", c.fusion.clip_grad_norm},
            {"class_weights", c.fusion.class_weights}}},
          {"background_fraction", c.background_fraction},
          {"mntd", c.mntd},
          {"state_precision", c.state_precision},
          {"mntd_sweep", c.mntd_sweep},
          {"test_scan_stride", c.test_scan_stride},
          {"estimate_poses", c.estimate_poses}};
}

}  // namespace roctomap::pipeline
