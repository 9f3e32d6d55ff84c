// The experiment's presets and its settings as JSON.
#include <stdexcept>

#include "pipeline/experiment.hpp"

namespace roctomap::pipeline {
using nlohmann::json;

ExperimentConfig experiment_preset(const std::string& name) {
  ExperimentConfig c;
  c.preset = name;
  c.finetune.epochs = 10;
  c.finetune.lr = 0.001f;
  if (name == "small") {
    c.fusion.epochs = 10;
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
  return {{"epochs", t.epochs}, {"lr", t.lr}, {"lr_decay", t.lr_decay}, {"batch", t.batch},
          {"clip", t.clip_grad_norm}, {"class_weights", t.class_weights}, {"random_yaw", t.random_yaw},
          {"seed", t.seed}};
}

json experiment_settings_json(const ExperimentConfig& c) {
  return {{"preset", c.preset},
          {"data", c.data_root.empty() ? "simulated" : c.data_root},
          {"kitti", c.kitti_dir},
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
            {"patience", c.fusion.patience},
            {"clip", c.fusion.clip_grad_norm},
            {"class_weights", c.fusion.class_weights}}},
          {"background_fraction", c.background_fraction},
          {"mntd", c.mntd},
          {"mntd_sweep", c.mntd_sweep},
          {"test_scan_stride", c.test_scan_stride}};
}

}  // namespace roctomap::pipeline
