#include "pipeline/day_poses.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "core/timing.hpp"
#include "train/progress.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;

DayPoses prepare_day_poses(const std::string& root, const std::vector<std::string>& days, const std::string& out_dir,
                           const data::ClassMap& class_map, std::optional<odometry::RegistrationMap> prior,
                           size_t stride, const DayOdometryConfig& config, bool progress) {
  DayPoses out{{}, prior ? std::move(*prior) : odometry::RegistrationMap(config.odometry.voxel_size,
                                                                         config.odometry.max_points_per_voxel)};
  for (const std::string& day : days) {
    if (data::has_poses_file(root, day)) {
      // The registration map only: every stride-th scan read once more, downsampled.
      const auto t0 = std::chrono::steady_clock::now();
      add_day_to_map(data::SemanticKittiSequence::open(root, day, class_map), day, out.map, stride);
      spdlog::info("day {}: added to the registration map in {:.2f} s", day, core::ms_since(t0) / 1000.0);
      continue;
    }
    const fs::path file = fs::path(out_dir) / "poses" / day / "poses.txt";
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, day, class_map, {"", true});
    if (fs::exists(file)) {
      // Estimated by an earlier run into this folder (and checked then).
      const data::SemanticKittiSequence again =
          data::SemanticKittiSequence::open(root, day, class_map, {file.string()});
      spdlog::info("day {} has no poses.txt: using the poses estimated before, {}", day, file.string());
      add_day_to_map(again, day, out.map, stride);
    } else {
      spdlog::info("day {} has no poses.txt: estimating its poses by lidar odometry{} into {}", day,
                   out.map.empty() ? "" : " (aligned to the map of the days before it)", file.string());
      const auto bar = std::make_unique<ProgressBar>("odometry " + day, static_cast<int64_t>(seq.size()),
                                                     progress ? stderr : nullptr);
      const DayOdometry est = estimate_day_poses(seq, day, &out.map, config,
                                                 [&](size_t i, size_t) { bar->update(static_cast<int64_t>(i)); });
      bar->finish();
      if (est.aligned)
        spdlog::info("day {} aligned: {:.0f}% of its first scan within {} m of the map", day,
                     100 * est.first_scan_inliers, config.inlier_distance);
      fs::create_directories(file.parent_path());
      data::write_poses(file.string(), est.poses, seq.lidar_to_camera());
    }
    out.pose_files[day] = file.string();
  }
  return out;
}

}  // namespace roctomap::pipeline
