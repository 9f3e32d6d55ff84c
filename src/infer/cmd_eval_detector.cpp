// roctomap eval detector: the single-scan detector as a cluster classifier,
// on KITTI object frames or on labelled mapping days.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "infer/commands.hpp"
#include "mapping/detector.hpp"
#include "train/detector_eval.hpp"
#include "train/kitti_cluster_images.hpp"

namespace roctomap::cli {
namespace {

struct EvalDetectorOptions {
  std::string model;
  std::string kitti;
  int kitti_frames = 0;
  std::string kitti_raw;
  int kitti_raw_stride = 1;
  std::string data;
  std::string days = "all";
  MappingSampleConfig mapping = [] {
    MappingSampleConfig c;
    c.scan_stride = 1;  // every scan: evaluation is not trimmed for speed
    return c;
  }();
  std::string json;
  std::string images;
};

void run_eval_detector(const EvalDetectorOptions& o) {
  const mapping::Detector detector(o.model, o.mapping.detector);
  ClusterEval ev;
  std::string source;
  nlohmann::json timings;
  if (!o.kitti.empty()) {
    KittiSampleStats st;
    if (o.images.empty()) {
      ev = evaluate_detector_on_kitti(detector, o.kitti, o.kitti_frames, &st);
    } else {
      // The same clusters and scores, with each frame's picture on the way.
      const std::vector<KittiClusterRecord> records =
          write_kitti_cluster_images(detector.model(), o.kitti, kitti_eval_config(detector),
                                     detector.config().z_from_ground, o.images, o.kitti_frames, {}, 1, {}, &ev, &st);
      write_cluster_csv((std::filesystem::path(o.images) / "clusters.csv").string(), records);
      spdlog::info("wrote {} frame images and clusters.csv to {}", st.frames, o.images);
    }
    source = "KITTI " + o.kitti + " (" + std::to_string(st.frames) + " frames, HDL-32E rings)";
  } else if (!o.kitti_raw.empty()) {
    KittiSampleStats st;
    ev = evaluate_detector_on_kitti_raw(detector, o.kitti_raw, o.kitti_raw_stride, &st);
    source = "KITTI raw " + o.kitti_raw + " (" + std::to_string(st.frames) + " scans, 1 in " +
             std::to_string(o.kitti_raw_stride) + ", HDL-32E rings, labelled by the tracklets)";
  } else {
    const std::vector<std::string> days = data::parse_day_list(o.days, data::list_sequences(o.data));
    MappingSampleStats st;
    ev = evaluate_detector_on_days(detector, o.data, days, o.mapping, &st);
    source = o.data + " days " + o.days + " (" + std::to_string(st.scans) + " scans, " +
             std::to_string(st.clusters) + " clusters; skipped " + std::to_string(st.skipped_no_majority) +
             " without majority, " + std::to_string(st.skipped_unlabelled) + " unlabelled)";
    if (st.scans > 0) {
      const double n = static_cast<double>(st.scans);
      timings = {{"scans", st.scans},
                 {"points_per_scan", st.points / n},
                 {"ground_ms", st.timings.ground_ms / n},
                 {"cluster_ms", st.timings.cluster_ms / n},
                 {"network_ms", st.timings.network_ms / n},
                 {"total_ms", st.timings.total_ms / n}};
      std::printf("detector time per scan (%.0f points, mean of %lld scans): ground %.1f ms, clustering %.1f ms, "
                  "network %.1f ms, total %.1f ms\n",
                  st.points / n, static_cast<long long>(st.scans), st.timings.ground_ms / n,
                  st.timings.cluster_ms / n, st.timings.network_ms / n, st.timings.total_ms / n);
    }
  }
  std::printf("detector %s on %s\n\n%s", o.model.c_str(), source.c_str(), detector_eval_table(ev).c_str());
  std::optional<FrameBootstrap> interval;
  if ((!o.kitti.empty() || !o.kitti_raw.empty()) && !ev.labels.empty()) {
    // A few frames' clusters: how far the scores can be trusted. A drive's
    // scans are resampled in blocks of consecutive scans.
    interval = bootstrap_cluster_evals({&ev});
    std::printf("95%% intervals over %s (bootstrap, %d resamples): overall accuracy %.3f-%.3f, "
                "mean accuracy %.3f-%.3f\n",
                o.kitti.empty() ? fmt::format("blocks of {} scans", kRawDriveBootstrapBlock).c_str() : "frames",
                interval->resamples, interval->overall_accuracy.low, interval->overall_accuracy.high,
                interval->mean_accuracy.low, interval->mean_accuracy.high);
  }
  if (!o.json.empty()) {
    nlohmann::json j = detector_eval_json(ev);
    if (interval) j["frame_bootstrap"] = frame_bootstrap_json(*interval);
    j["model"] = o.model;
    j["source"] = source;
    if (!timings.is_null()) j["timings_ms_per_scan"] = timings;
    const std::filesystem::path parent = std::filesystem::path(o.json).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    std::ofstream out(o.json);
    out << j.dump(2) << '\n';
    if (!out) throw std::runtime_error(o.json + ": cannot write");
    spdlog::info("wrote {}", o.json);
  }
}

}  // namespace

void add_eval_detector(CLI::App& eval) {
  auto opts = std::make_shared<EvalDetectorOptions>();
  CLI::App* det = eval.add_subcommand(
      "detector",
      "Score the single-scan detector as a cluster classifier: on KITTI object frames (--kitti) or a\n"
      "KITTI raw drive's scans labelled by its tracklets (--kitti-raw), the detector's clusters in the\n"
      "camera's view each labelled by the box holding most of its points, or on labelled mapping days\n"
      "(--data, --days: the detector's own clusters, each labelled by the majority of its points).\n"
      "Prints per-class precision and recall and the confusion matrix");
  det->add_option("--model", opts->model, "Detector weights (detector.h5)")->required()->check(CLI::ExistingFile);
  CLI::Option* kitti = det->add_option("--kitti", opts->kitti, "KITTI object training directory (velodyne/, label_2/, calib/)")
                           ->check(CLI::ExistingDirectory);
  det->add_option("--kitti-frames", opts->kitti_frames, "Use only the first N KITTI frames (0: all)")
      ->capture_default_str()->check(CLI::NonNegativeNumber)->needs(kitti);
  CLI::Option* raw = det->add_option("--kitti-raw", opts->kitti_raw,
                                     "KITTI raw drive with tracklet_labels.xml (DATE/DATE_drive_NNNN_sync): its "
                                     "clusters labelled by the tracks, in the front camera's view")
                         ->check(CLI::ExistingDirectory)->excludes(kitti);
  det->add_option("--kitti-raw-stride", opts->kitti_raw_stride, "Use every K-th scan of --kitti-raw")
      ->capture_default_str()->check(CLI::PositiveNumber)->needs(raw);
  CLI::Option* data = det->add_option("--data", opts->data, "Dataset in the SemanticKITTI layout (labelled days)")
                          ->check(CLI::ExistingDirectory)->excludes(kitti)->excludes(raw);
  det->add_option("--days", opts->days, "Days (sequences) of --data: 08-14, 01,03, all")->capture_default_str()->needs(data);
  det->add_option("--scan-stride", opts->mapping.scan_stride, "Use every K-th scan of a day")
      ->capture_default_str()->check(CLI::PositiveNumber)->needs(data);
  det->add_option("--max-points-per-cluster", opts->mapping.detector.max_points_per_cluster,
                  "Network input per cluster, as the mapper's option (0: all)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  det->add_flag("!--no-band-merge", opts->mapping.detector.cluster.merge_across_bands,
                "Cluster each range band alone (the published scheme), as a detector trained with it");
  det->add_option("--json", opts->json, "Also write the scores as JSON to this file");
  det->add_option("--images", opts->images,
                  "With --kitti: write each frame seen from above (OUT/NNNNNN.png: clusters in the predicted "
                  "class's colour, mistakes circled) and every scored cluster (OUT/clusters.csv) to this folder")
      ->needs(kitti);
  det->callback([opts, kitti, raw, data] {
    if (kitti->count() == 0 && raw->count() == 0 && data->count() == 0)
      throw CLI::RequiredError("--kitti, --kitti-raw or --data");
    run_eval_detector(*opts);
  });
}

}  // namespace roctomap::cli
