// roctomap experiment ...: the paper's experiment end to end (the README's main job).
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>
#include <stdexcept>

#include "infer/commands.hpp"
#include "pipeline/experiment.hpp"
#include "pipeline/train_detector_job.hpp"

namespace roctomap::cli {
namespace {

struct ExperimentOptions {
  std::string preset = "small", out, data, kitti, pretrain = "kitti", train_days = "01-07", test_days = "08-14",
              mntd = "1d", state_precision,
              fusion_select = pipeline::ExperimentConfig{}.fusion.select_by_val_loss ? "loss" : "mean-accuracy";
  int mix_sim = -1;
  uint64_t seed = 1;
  int days = 14, scans_per_day = 0, azimuth_steps = 0, fusion_epochs = -1, detector_epochs = -1,
      finetune_epochs = -1, per_class = -1, bucket_pool = -1;
  size_t test_stride = 1;
  bool progress = true, estimate_poses = false, mntd_sweep = true,
       z_from_ground = pipeline::ExperimentConfig{}.z_from_ground;
};

void run(const ExperimentOptions& o) {
  pipeline::ExperimentConfig c = pipeline::experiment_preset(o.preset);
  c.out_dir = o.out;
  c.data_root = o.data;
  c.z_from_ground = o.z_from_ground;
  if (o.per_class > 0) c.pretrain_per_class = o.per_class;
  // Pretraining source: the shipped KITTI sample unless --kitti names another folder.
  if (o.pretrain == "sim") {
    c.kitti_dir.clear();
  } else {
    c.kitti_dir = o.kitti.empty() ? std::string(ROCTOMAP_KITTI_SAMPLE_DIR) : o.kitti;
    if (!std::filesystem::is_directory(c.kitti_dir))
      throw std::runtime_error("the KITTI sample for pretraining is not at " + c.kitti_dir +
                               ": pass --kitti DIR (a KITTI object training folder) or --pretrain sim");
    c.pretrain.epochs = pipeline::kKittiPretrainEpochs;
    if (o.pretrain == "kitti+sim") c.pretrain_mix_sim = o.mix_sim >= 0 ? o.mix_sim : c.pretrain_per_class;
    else c.pretrain_mix_sim = 0;
  }
  c.train_days = o.train_days;
  c.test_days = o.test_days;
  c.mntd = o.mntd;
  if (!o.state_precision.empty()) c.state_precision = o.state_precision;
  c.seed = o.seed;
  c.pretrain.seed = c.finetune.seed = o.seed;
  c.sim_days = o.days;
  c.sim_scans_per_day = o.scans_per_day;
  c.sim_azimuth_steps = o.azimuth_steps;
  c.test_scan_stride = o.test_stride;
  if (o.fusion_epochs > 0) c.fusion.epochs = o.fusion_epochs;
  c.fusion.select_by_val_loss = o.fusion_select == "loss";
  if (o.bucket_pool >= 0) c.fusion.bucket_pool = o.bucket_pool;
  if (!o.mntd_sweep) c.mntd_sweep.clear();
  if (o.detector_epochs > 0) c.pretrain.epochs = o.detector_epochs;
  if (o.finetune_epochs > 0) c.finetune.epochs = o.finetune_epochs;
  c.estimate_poses = o.estimate_poses;
  c.progress = o.progress;
  const std::vector<pipeline::StageTime> times = pipeline::run_experiment(c);
  double total = 0;
  for (const auto& t : times) {
    spdlog::info("  {:<22} {:8.1f} s{}", t.stage, t.seconds, t.reused ? "  (reused)" : "");
    if (!t.reused) total += t.seconds;
  }
  spdlog::info("experiment done in {:.1f} s: {}/report.md, report.json, mntd.png", total, o.out);
}

}  // namespace

void add_experiment(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  CLI::App* cmd = app.add_subcommand(
      "experiment",
      "The paper's experiment end to end: simulate the parking lot (unless --data) -> pretrain the\n"
      "detector (on the shipped KITTI sample, --kitti DIR, or simulated objects) -> fine-tune it on the training days ->\n"
      "train the Nap-LSTM on the training days -> map the test days with Nap-LSTM, LSTM without\n"
      "napping and the Bayesian update (and the MNTD sweep) -> evaluate -> OUT/report.md (Table I),\n"
      "report.json, mntd.png, bird's-eye views. Stages already done with the same inputs are reused.");
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--preset", o->preset, "small (minutes) or paper")->capture_default_str()
      ->check(CLI::IsMember({"small", "paper"}));
  cmd->add_option("--data", o->data, "A SemanticKITTI-layout dataset instead of the simulated one")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--pretrain", o->pretrain,
                  "Detector pretraining: kitti (KITTI object frames), sim (simulated objects) or kitti+sim")
      ->capture_default_str()->check(CLI::IsMember({"kitti", "sim", "kitti+sim"}));
  cmd->add_option("--kitti", o->kitti, "KITTI object training folder for pretraining (default: the shipped sample, "
                  "data/kitti_object_sample/training)")->check(CLI::ExistingDirectory);
  cmd->add_option("--mix-sim", o->mix_sim, "kitti+sim: simulated clusters per class (default: --per-class)");
  cmd->add_flag("--z-from-ground,!--z-centred", o->z_from_ground,
                "Detector input z measured from the ground under each cluster (the default), or centred on the "
                "cluster's mean like x and y (--z-centred: the frame before the height above the ground)");
  cmd->add_option("--fusion-select", o->fusion_select,
                  "The validation score that picks the Nap-LSTM's best epoch: mean-accuracy or loss")
      ->capture_default_str()
      ->check(CLI::IsMember({"loss", "mean-accuracy"}));
  cmd->add_option("--train-days", o->train_days, "Training days")->capture_default_str();
  cmd->add_option("--test-days", o->test_days, "Test days")->capture_default_str();
  cmd->add_option("--mntd", o->mntd, "Nap-LSTM MNTD at test time")->capture_default_str();
  cmd->add_option("--state-precision", o->state_precision,
                  "LSTM states of the test maps' cells: fp32, fp16 or bf16 (default: " +
                      pipeline::experiment_preset("small").state_precision + ")")
      ->check(CLI::IsMember({"fp32", "fp16", "bf16"}));
  cmd->add_option("--seed", o->seed, "Seed of the simulation and the training")->capture_default_str();
  cmd->add_option("--days", o->days, "Simulated days")->capture_default_str()->check(CLI::Range(2, 365));
  cmd->add_option("--scans-per-day", o->scans_per_day, "Simulated scans per day (0: the preset's)");
  cmd->add_option("--azimuth-steps", o->azimuth_steps, "Simulated azimuth steps per turn (0: the preset's)");
  cmd->add_option("--fusion-epochs", o->fusion_epochs, "Nap-LSTM epochs (default: the preset's)");
  cmd->add_option("--bucket-pool", o->bucket_pool,
                  "Nap-LSTM training batches: sort pools of this many batches by remaining length "
                  "(0: plain shuffled batches; default: the preset's)");
  cmd->add_flag("!--no-mntd-sweep", o->mntd_sweep, "Map the test days with the three methods only (no Fig. 7 sweep)");
  cmd->add_option("--detector-epochs", o->detector_epochs, "Detector pretraining epochs (default 40 on KITTI, 20 on simulated objects)");
  cmd->add_option("--finetune-epochs", o->finetune_epochs, "Detector fine-tuning epochs (default 10)");
  cmd->add_option("--per-class", o->per_class, "Simulated pretraining clusters per class (default: the preset's)");
  cmd->add_option("--test-stride", o->test_stride, "Map every k-th test scan")->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--estimate-poses", o->estimate_poses,
                "Withhold the poses: estimate every day's by lidar odometry (OUT/data_estimated) and map the\n"
                "test days on them; the detector, the Nap-LSTM and the ground truth stay on the dataset's poses");
  cmd->add_flag("!--quiet", o->progress, "No progress bars");
  cmd->callback([o] { run(*o); });
}

}  // namespace roctomap::cli
