#include "pipeline/train_fusion_job.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/classes.hpp"
#include "core/hash.hpp"
#include "pipeline/day_poses.hpp"
#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "mapping/detector.hpp"
#include "pipeline/stage.hpp"
#include "core/atomic_file.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
namespace {

void write_summary(const std::string& dir, const TrainFusionResult& r) {
  const ObservationStats& st = r.observations;
  nlohmann::json summary = {{"best_epoch", r.train.best_epoch},
                            {"epochs", r.train.history.size()},
                            {"stopped_early", r.train.stopped_early},
                            {"classes", class_names()},
                            {"sequences", st.sequences},
                            {"observations", st.observations},
                            {"targets", st.targets},
                            {"ignored", st.ignored}};
  if (r.val)
    summary["validation"] = {{"overall_accuracy", r.val->accuracy},
                             {"mean_accuracy", r.val->mean_accuracy},
                             {"loss", r.val->loss},
                             {"steps", r.val->steps},
                             {"confusion", r.val->confusion}};
  core::write_text_atomic((fs::path(dir) / "summary.json").string(), summary.dump(2) + "\n");
}

}  // namespace

std::string observation_cache_key(const TrainFusionJob& job, double resolution, const std::vector<std::string>& days,
                                  const std::vector<std::string>& ground_truth_sources) {
  const ObservationRecorderConfig& rc = job.recorder;
  std::ostringstream key;
  key << "detector " << fs::absolute(job.detector).string() << " fnv64 " << core::file_fingerprint(job.detector)
      << " max_points_per_cluster " << mapping::DetectorConfig{}.max_points_per_cluster << " band_merge "
      << mapping::ClusterConfig{}.merge_across_bands << "\n"
      << "data " << fs::absolute(job.data_root).string() << "\n"
      << "resolution " << resolution << " scan_stride " << job.scan_stride << "\n"
      << "recorder background_fraction " << rc.background_fraction << " background_per_object "
      << rc.background_per_object << " max_per_day " << rc.max_per_day << " seed " << rc.seed << "\n";
  for (size_t i = 0; i < days.size(); ++i) key << "day " << days[i] << " ground truth " << ground_truth_sources[i] << "\n";
  return key.str();
}

TrainFusionResult run_train_fusion(const TrainFusionJob& job) {
  const FusionTrainConfig& cfg = job.train;
  fs::create_directories(cfg.out_dir);
  const std::vector<std::string> days = data::parse_day_list(job.days, data::list_sequences(job.data_root));
  const std::string cache = job.cache.empty() ? (fs::path(cfg.out_dir) / "observations.h5").string() : job.cache;

  RecordObservationsConfig rec;
  rec.recorder = job.recorder;
  rec.run.scan_stride = job.scan_stride;
  rec.progress = cfg.progress;
  const double resolution = rec.map.occupancy.resolution;

  // Days without poses.txt: estimated by odometry into OUT/poses.
  rec.run.pose_files = prepare_day_poses(job.data_root, days, cfg.out_dir, rec.run.class_map, std::nullopt,
                                         job.scan_stride, DayOdometryConfig{}, cfg.progress)
                           .pose_files;

  // Ground truths first: they decide which cells are kept, and name the inputs.
  GroundTruthSource gs = job.ground_truth;
  if (gs.data_root.empty()) gs.data_root = job.data_root;
  if (gs.data_root == job.data_root) gs.pose_files = rec.run.pose_files;
  std::vector<mapping::GroundTruthMap> gts;
  std::vector<std::string> sources;
  for (const std::string& day : days) {
    DayGroundTruth gt = day_ground_truth(gs, day, resolution);
    gts.push_back(std::move(gt.map));
    sources.push_back(gt.source);
  }
  const std::string key = observation_cache_key(job, resolution, days, sources);

  std::optional<ObservationSet> all = load_observations(cache, key);
  if (all) {
    spdlog::info("observations from the cache {}", cache);
  } else {
    if (fs::exists(cache)) spdlog::info("the cache {} was recorded from other inputs: recording again", cache);
    const mapping::Detector detector(job.detector);
    all = record_observations(job.data_root, days, detector, gts, rec);
    save_observations(cache, *all, key);
    spdlog::info("wrote the observation cache {}", cache);
  }
  gts.clear();

  TrainFusionResult r;
  const ObservationStats& st = r.observations = observation_stats(*all);
  spdlog::info("{} sequences ({} with objects), {} observations, mean length {:.1f}, longest {}", st.sequences,
               st.object_sequences, st.observations, st.mean_length, st.max_length);
  spdlog::info("targets: {} background, {} car, {} pedestrian, {} cyclist, {} do not care", st.targets[0],
               st.targets[1], st.targets[2], st.targets[3], st.ignored);
  auto [train, val] = split_observations(std::move(*all), job.val_fraction, cfg.seed);
  all.reset();
  spdlog::info("{} training and {} validation sequences", train.size(), val.size());

  nn::ParamStore store;
  nn::FusionLstm model(store);
  nn::Rng rng(cfg.seed);
  model.init(rng);
  r.train = train_fusion(model, train, val, cfg);
  if (val.size()) {
    r.val = evaluate_sequences(model, val, cfg.val_batch, cfg.segment, cfg.mntd);
    spdlog::info("validation (epoch {}): overall accuracy {:.3f}, mean accuracy {:.3f}", r.train.best_epoch,
                 r.val->accuracy, r.val->mean_accuracy);
  }
  write_summary(cfg.out_dir, r);
  spdlog::info("wrote {}/fusion.h5, metrics.csv, loss.png, accuracy.png, summary.json", cfg.out_dir);
  return r;
}

}  // namespace roctomap::pipeline
