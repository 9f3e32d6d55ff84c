// roctomap train fusion: record the training days' cell observations (or
// reuse the cache), then train the shared-weight Nap-LSTM on them.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "data/day_list.hpp"
#include "data/point_cloud_io.hpp"
#include "data/semantickitti.hpp"
#include "infer/commands.hpp"
#include "mapping/detector.hpp"
#include "mapping/ground_truth.hpp"
#include "core/atomic_file.hpp"
#include "core/hash.hpp"
#include "core/classes.hpp"
#include "train/fusion_training.hpp"
#include "train/observations.hpp"

namespace roctomap::cli {
namespace {

namespace fs = std::filesystem;

struct TrainFusionOptions {
  std::string data, days = "01-07", detector, out, cache, gt;
  std::string mntd = "inf";
  float val_fraction = 0.1f;
  size_t scan_stride = 1;
  FusionTrainConfig train;
  ObservationRecorderConfig recorder;
};

// The day's ground truth, first found of: --gt DIR/SS.ply, DATA/groundtruth/SS.ply
// (what `roctomap groundtruth` writes), the day's annotated map, its labelled
// scans. `source` says which (it goes into the cache's inputs).
mapping::GroundTruthMap day_ground_truth(const TrainFusionOptions& o, const std::string& day, double resolution,
                                         std::string& source) {
  const std::string given = o.gt.empty() ? "" : (fs::path(o.gt) / (day + ".ply")).string();
  const std::string cached = (fs::path(o.data) / "groundtruth" / (day + ".ply")).string();
  for (const std::string& p : {given, cached})
    if (!p.empty() && fs::exists(p)) {
      source = p + " (" + core::file_fingerprint(p) + ")";
      return mapping::load_ground_truth(p, resolution);
    }
  mapping::GroundTruthConfig config;
  config.resolution = resolution;
  const auto seq = data::SemanticKittiSequence::open(o.data, day, data::default_semantickitti_class_map());
  const std::string annotation = mapping::find_annotation(seq.dir());
  if (!annotation.empty()) {
    source = annotation + " (" + core::file_fingerprint(annotation) + ")";
    return mapping::ground_truth_from_annotation(data::read_point_cloud(annotation), config);
  }
  source = "labelled scans of " + seq.dir();
  return mapping::build_ground_truth(seq, config);
}

void run_train_fusion(const TrainFusionOptions& o) {
  FusionTrainConfig cfg = o.train;
  cfg.out_dir = o.out;
  cfg.mntd = mapping::Mntd::parse(o.mntd);
  fs::create_directories(o.out);
  const std::vector<std::string> days = data::parse_day_list(o.days, data::list_sequences(o.data));
  const std::string cache = o.cache.empty() ? (fs::path(o.out) / "observations.h5").string() : o.cache;

  RecordObservationsConfig rec;
  rec.recorder = o.recorder;
  rec.run.scan_stride = o.scan_stride;
  rec.progress = cfg.progress;
  const double resolution = rec.map.occupancy.resolution;

  // Ground truths first: they decide which cells are kept, and name the inputs.
  std::vector<mapping::GroundTruthMap> gts;
  std::ostringstream inputs;
  inputs << "detector " << fs::absolute(o.detector).string() << " fnv64 " << core::file_fingerprint(o.detector) << "\n"
         << "data " << fs::absolute(o.data).string() << "\n"
         << "resolution " << resolution << " scan_stride " << o.scan_stride << "\n"
         << "recorder background_fraction " << o.recorder.background_fraction << " background_per_object "
         << o.recorder.background_per_object << " max_per_day " << o.recorder.max_per_day << " seed "
         << o.recorder.seed << "\n";
  for (const std::string& day : days) {
    std::string source;
    gts.push_back(day_ground_truth(o, day, resolution, source));
    inputs << "day " << day << " ground truth " << source << "\n";
  }

  std::optional<ObservationSet> all = load_observations(cache, inputs.str());
  if (all) {
    spdlog::info("observations from the cache {}", cache);
  } else {
    if (fs::exists(cache)) spdlog::info("the cache {} was recorded from other inputs: recording again", cache);
    const mapping::Detector detector(o.detector);
    all = record_observations(o.data, days, detector, gts, rec);
    save_observations(cache, *all, inputs.str());
    spdlog::info("wrote the observation cache {}", cache);
  }
  gts.clear();

  const ObservationStats st = observation_stats(*all);
  spdlog::info("{} sequences ({} with objects), {} observations, mean length {:.1f}, longest {}", st.sequences,
               st.object_sequences, st.observations, st.mean_length, st.max_length);
  spdlog::info("targets: {} background, {} car, {} pedestrian, {} cyclist, {} do not care", st.targets[0],
               st.targets[1], st.targets[2], st.targets[3], st.ignored);
  auto [train, val] = split_observations(*all, o.val_fraction, cfg.seed);
  all.reset();
  spdlog::info("{} training and {} validation sequences", train.size(), val.size());

  nn::ParamStore store;
  nn::FusionLstm model(store);
  nn::Rng rng(cfg.seed);
  model.init(rng);
  const FusionTrainResult result = train_fusion(model, train, val, cfg);

  nlohmann::json summary = {{"best_epoch", result.best_epoch},
                            {"epochs", result.history.size()},
                            {"stopped_early", result.stopped_early},
                            {"classes", class_names()},
                            {"sequences", st.sequences},
                            {"observations", st.observations},
                            {"targets", st.targets},
                            {"ignored", st.ignored}};
  if (val.size()) {
    const SequenceEval ev = evaluate_sequences(model, val, cfg.val_batch, cfg.segment, cfg.mntd);
    summary["validation"] = {{"overall_accuracy", ev.accuracy},
                             {"mean_accuracy", ev.mean_accuracy},
                             {"loss", ev.loss},
                             {"steps", ev.steps},
                             {"confusion", ev.confusion}};
    spdlog::info("validation (epoch {}): overall accuracy {:.3f}, mean accuracy {:.3f}", result.best_epoch,
                 ev.accuracy, ev.mean_accuracy);
  }
  const std::string summary_path = (fs::path(o.out) / "summary.json").string();
  {
    core::AtomicWrite w(summary_path);
    std::ofstream(w.temp()) << summary.dump(2) << '\n';
    w.commit();
  }
  spdlog::info("wrote {}/fusion.h5, metrics.csv, loss.png, accuracy.png, summary.json", o.out);
}

}  // namespace

void add_train_fusion(CLI::App& train) {
  auto o = std::make_shared<TrainFusionOptions>();
  CLI::App* cmd = train.add_subcommand(
      "fusion",
      "Train the Recurrent-OctoMap's shared Nap-LSTM (Sec. IV-B): map the training days with the\n"
      "detector, record every object cell's (and a sample of the background cells') observation\n"
      "sequence with each day's ground-truth label (cached in --cache), then train sequence to\n"
      "sequence with truncated BPTT. Writes OUT/fusion.h5 (the best validation epoch),\n"
      "checkpoint.h5, metrics.csv, loss.png, accuracy.png, summary.json.");
  cmd->add_option("--data", o->data, "Dataset root (sequences/SS/...)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--days", o->days, "Training days, e.g. 01-07 or 01,03")->capture_default_str();
  cmd->add_option("--detector", o->detector, "Detector weights (roctomap train detector)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--cache", o->cache, "Observation cache (default OUT/observations.h5); reused when its inputs match");
  cmd->add_option("--gt", o->gt, "Folder of ground-truth maps SS.ply (default DATA/groundtruth, else built)");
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
  cmd->add_option("--clip", o->train.clip_grad_norm, "Gradient-norm clipping (0: off)")->capture_default_str();
  cmd->add_option("--patience", o->train.patience,
                  "Early stopping: epochs without a better validation mean accuracy (0: off)")
      ->capture_default_str();
  cmd->add_option("--train-mntd", o->mntd, "MNTD in training (the paper: inf), e.g. 1d, 100f")->capture_default_str();
  cmd->add_option("--val-fraction", o->val_fraction, "Fraction of the cells held out for validation")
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
  cmd->callback([o] { run_train_fusion(*o); });
}

}  // namespace roctomap::cli
