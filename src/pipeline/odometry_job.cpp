#include "pipeline/odometry_job.hpp"

#include <filesystem>
#include <memory>
#include <stdexcept>

#include "core/plot.hpp"
#include "odometry/metrics.hpp"
#include "pipeline/registration_map_file.hpp"
#include "train/progress.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
namespace {

Series path_series(const std::vector<data::Pose>& poses, const std::string& name, Rgb color) {
  Series s{name, {}, {}, color};
  for (const data::Pose& p : poses) {
    s.x.push_back(p.translation().x());
    s.y.push_back(p.translation().y());
  }
  return s;
}

}  // namespace

OdometryJobResult run_odometry_job(const OdometryJobConfig& config) {
  const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(
      config.data_root, config.day, data::default_semantickitti_class_map(), {"", true});
  const fs::path out = config.out_dir.empty() ? fs::path(seq.dir()) : fs::path(config.out_dir);
  OdometryJobResult result;
  result.poses_path = (out / "poses.txt").string();
  result.plot_path = (out / "path.png").string();
  if (fs::exists(result.poses_path) && !config.force)
    throw std::invalid_argument(result.poses_path + " exists; --force replaces it, --out writes elsewhere");

  std::optional<odometry::RegistrationMap> map;
  if (!config.map.empty()) {
    map = read_registration_map(config.map);
    if (!map) throw data::DataError(config.map, "the map holds no registration map (its days all came with poses and "
                                                "were mapped by an older roctomap): nothing to align the day to");
  }
  const std::unique_ptr<ProgressBar> bar =
      std::make_unique<ProgressBar>("odometry " + config.day, static_cast<int64_t>(seq.size()),
                                    config.progress ? stderr : nullptr);
  result.day = estimate_day_poses(seq, config.day, map ? &*map : nullptr, config.odometry,
                                  [&](size_t i, size_t) { bar->update(static_cast<int64_t>(i), ""); });
  bar->finish();

  fs::create_directories(out);
  data::write_poses(result.poses_path, result.day.poses, seq.lidar_to_camera());
  result.path_length = odometry::path_length(result.day.poses);
  const std::vector<Rgb> palette = default_palette();
  std::vector<Series> series{path_series(result.day.poses, "estimated (odometry)", palette[0])};
  if (seq.has_poses()) {
    std::vector<data::Pose> truth;
    for (size_t i = 0; i < seq.size(); ++i) truth.push_back(seq.pose(i));
    result.ate_rms = odometry::absolute_trajectory_error(truth, result.day.poses, false).rms;
    series.push_back(path_series(truth, "the day's poses.txt", palette[1]));
  }
  PlotOptions plot;
  plot.title = "day " + config.day + ": " + std::to_string(seq.size()) + " scans, " +
               std::to_string(static_cast<int>(result.path_length + 0.5)) + " m";
  plot.x_label = "x (m)";
  plot.y_label = "y (m)";
  plot.width = plot.height = 700;
  save_line_plot(result.plot_path, series, plot);
  return result;
}

}  // namespace roctomap::pipeline
