// The experiment on estimated poses (ExperimentConfig::estimate_poses): the
// dataset again with every day's poses.txt estimated by lidar odometry.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "data/semantickitti.hpp"
#include "odometry/metrics.hpp"
#include "pipeline/day_odometry.hpp"
#include "pipeline/experiment_stages.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

json estimated_poses_stage(const std::string& root, const std::vector<std::string>& days, const std::string& dir) {
  const data::ClassMap cm = data::default_semantickitti_class_map();
  const DayOdometryConfig config;
  odometry::RegistrationMap map(config.odometry.voxel_size, config.odometry.max_points_per_voxel);
  fs::remove_all(fs::path(dir) / "sequences");  // links and our own files only
  json out = json::object();
  for (size_t d = 0; d < days.size(); ++d) {
    const fs::path from = fs::absolute(fs::path(root) / "sequences" / days[d]);
    const fs::path to = fs::path(dir) / "sequences" / days[d];
    fs::create_directories(to);
    // Scans and labels as they are, linked; the small files copied.
    for (const char* sub : {"velodyne", "labels"})
      if (fs::exists(from / sub)) fs::create_directory_symlink(from / sub, to / sub);
    for (const char* file : {"calib.txt", "times.txt", "day.yaml"})
      if (fs::exists(from / file)) fs::copy_file(from / file, to / file);
    // The estimate reads the scans only; the truth gives the gauge (day one's
    // first pose, so that the maps are in the ground truth's frame) and, afterwards, the errors.
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, days[d], cm);
    const DayOdometry est = estimate_day_poses(seq, days[d], &map, config, {}, seq.pose(0));
    data::write_poses((to / "poses.txt").string(), est.poses, seq.lidar_to_camera());
    std::vector<odometry::Pose> truth;
    for (size_t i = 0; i < seq.size(); ++i) truth.push_back(seq.pose(i));
    const double world = odometry::absolute_trajectory_error(truth, est.poses, false).rms;
    const double aligned = odometry::absolute_trajectory_error(truth, est.poses).rms;
    spdlog::info("day {}: poses estimated ({:.1f} ms per scan), ATE {:.3f} m ({:.3f} m after a rigid alignment)",
                 days[d], est.mean_ms, world, aligned);
    out[days[d]] = {{"ate_m", world}, {"ate_aligned_m", aligned}, {"ms_per_scan", est.mean_ms}};
  }
  return out;
}

}  // namespace roctomap::pipeline
