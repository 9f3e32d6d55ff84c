// roctomap odometry: a day's poses from its own scans.
#include <spdlog/spdlog.h>

#include <memory>

#include "infer/commands.hpp"
#include "pipeline/odometry_job.hpp"

namespace roctomap::cli {
namespace {

void run_odometry(const pipeline::OdometryJobConfig& config) {
  const pipeline::OdometryJobResult r = pipeline::run_odometry_job(config);
  if (r.day.aligned)
    spdlog::info("day {} aligned to the map {}: {:.0f}% of its first scan within {} m, RMS {:.3f} m", config.day,
                 config.map, 100 * r.day.first_scan_inliers, config.odometry.inlier_distance, r.day.first_scan_rms);
  spdlog::info("{} poses, {:.1f} m of path, {:.1f} ms per scan", r.day.poses.size(), r.path_length, r.day.mean_ms);
  if (r.ate_rms >= 0) spdlog::info("against the day's own poses.txt: {:.3f} m RMS", r.ate_rms);
  spdlog::info("wrote {} and {}", r.poses_path, r.plot_path);
}

}  // namespace

void add_odometry(CLI::App& app) {
  auto o = std::make_shared<pipeline::OdometryJobConfig>();
  CLI::App* cmd = app.add_subcommand(
      "odometry",
      "Estimate a day's poses from its lidar scans (scan-to-map registration in the manner of\n"
      "KISS-ICP) and write them as the day's poses.txt, with a plot of the path (path.png).\n"
      "With --map, the day is first registered to the registration map a roctomap infer run\n"
      "keeps in its map.h5 (starting from the last day's start), so its poses are in that map's\n"
      "world frame; a day that does not align is refused.");
  cmd->add_option("--data", o->data_root, "Dataset root in the SemanticKITTI layout (ROOT/sequences/SS)")->required();
  cmd->add_option("--day", o->day, "Sequence (day) name, e.g. 08")->required();
  cmd->add_option("--out", o->out_dir, "Output folder (default: the day's own folder)");
  cmd->add_option("--map", o->map, "map.h5 of earlier days to align the day to");
  cmd->add_flag("--force", o->force, "Replace a poses.txt already in the output folder");
  odometry::OdometryConfig& c = o->odometry.odometry;
  cmd->add_option("--voxel-size", c.voxel_size, "Local map voxel (m)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-range", c.max_range, "Points farther from the sensor are dropped (m)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--min-range", c.min_range, "Points nearer the sensor are dropped (m)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->callback([o] { run_odometry(*o); });
}

}  // namespace roctomap::cli
