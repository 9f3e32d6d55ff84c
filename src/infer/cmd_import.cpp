// roctomap import kitti-raw | bag | folder: options into pipeline's import jobs.
#include <spdlog/spdlog.h>

#include <memory>

#include "data/trajectory.hpp"
#include "infer/commands.hpp"
#include "pipeline/import_job.hpp"

namespace roctomap::cli {
namespace {

void log_report(const pipeline::ImportReport& r) {
  spdlog::info("imported {} scans{} into {}", r.scans, r.labelled ? " with labels" : "", r.day_dir);
  spdlog::info("{}", r.notes);
}

void add_out_options(CLI::App* cmd, std::string& root, std::string& day, size_t& max_scans, bool& progress) {
  cmd->add_option("--out", root, "Dataset root (SemanticKITTI layout; created when absent)")->required();
  cmd->add_option("--day", day, "Sequence (day) name to create, e.g. 01 (must not exist)")->required();
  cmd->add_option("--max-scans", max_scans, "Import only the first N scans (0: all)")->capture_default_str();
  cmd->add_flag("!--quiet", progress, "No progress lines");
}

struct BagOptions {
  pipeline::ImportBagConfig job;
  std::vector<double> mount;  // x y z yaw pitch roll, as static_transform_publisher takes them
};

}  // namespace

void add_import(CLI::App& app) {
  CLI::App* imp = app.add_subcommand(
      "import",
      "Turn a recording into one day (sequence) of a SemanticKITTI-layout dataset (scans,\n"
      "times, poses, labels when the recording has them), so groundtruth, infer and eval read it.\n"
      "The day is written whole or not at all.");
  imp->require_subcommand(1);

  auto kr = std::make_shared<pipeline::ImportKittiRawConfig>();
  CLI::App* k = imp->add_subcommand(
      "kitti-raw",
      "A KITTI raw drive (DATE/DATE_drive_NNNN_sync with velodyne_points, oxts, and the DATE/calib_*.txt files):\n"
      "scans, times, lidar poses from the oxts (the devkit's conversion), and with tracklet_labels.xml\n"
      "per-point labels (Car, Pedestrian, Cyclist boxes; background inside the front camera's view,\n"
      "do-not-care outside it and in other boxes). All drives imported into one ROOT share the world\n"
      "frame of the first (ROOT/world_frame.yaml: its first oxts record and Mercator scale).");
  k->add_option("DRIVE_DIR", kr->drive_dir, "The drive's folder")->required()->check(CLI::ExistingDirectory);
  add_out_options(k, kr->root, kr->day, kr->max_scans, kr->progress);
  k->callback([kr] { log_report(pipeline::import_kitti_raw(*kr)); });

  auto bo = std::make_shared<BagOptions>();
  CLI::App* b = imp->add_subcommand(
      "bag",
      "A ROS 1 bag: sensor_msgs/PointCloud2 of one topic (any field layout: x, y, z, optional\n"
      "intensity, ring, per-point time; NaN and zero points dropped), stamped by their headers; poses\n"
      "of the lidar from nav_msgs/Odometry (--odom-topic, with the lidar's mounting from /tf_static or\n"
      "--lidar-mount) or from tf (--fixed-frame); without either, no poses.txt (estimate them later).\n"
      "Clouds outside the poses' time span are skipped.");
  b->add_option("FILE", bo->job.bag, "The .bag file")->required()->check(CLI::ExistingFile);
  b->add_option("--cloud-topic", bo->job.cloud_topic, "PointCloud2 topic")->required();
  CLI::Option* odom = b->add_option("--odom-topic", bo->job.odom_topic, "nav_msgs/Odometry topic: the base's poses");
  b->add_option("--fixed-frame", bo->job.fixed_frame, "Poses from tf: this frame <- the cloud's frame_id")->excludes(odom);
  b->add_option("--lidar-mount", bo->mount,
                "The lidar's pose on the odometry's base frame: x y z yaw pitch roll (m, rad; the order of\n"
                "tf's static_transform_publisher with frame_id = base, child = lidar), instead of /tf_static")
      ->expected(6)->needs(odom);
  add_out_options(b, bo->job.root, bo->job.day, bo->job.max_scans, bo->job.progress);
  b->callback([bo] {
    if (bo->mount.size() == 6)
      bo->job.lidar_mount = data::pose_from_xyz_rpy(bo->mount[0], bo->mount[1], bo->mount[2], bo->mount[5], bo->mount[4], bo->mount[3]);
    log_report(pipeline::import_bag(bo->job));
  });

  auto fo = std::make_shared<pipeline::ImportFolderConfig>();
  CLI::App* f = imp->add_subcommand(
      "folder",
      "A folder of scans (*.pcd, *.ply, *.bin in file-name order, numbers compared as numbers) with a\n"
      "times file (one time in seconds per scan and line) and optionally a poses file (one 3x4\n"
      "row-major lidar -> world pose per line).");
  f->add_option("DIR", fo->dir, "The scan folder")->required()->check(CLI::ExistingDirectory);
  f->add_option("--times", fo->times, "Times file")->required()->check(CLI::ExistingFile);
  f->add_option("--poses", fo->poses, "Poses file (default: none, poses to be estimated)")->check(CLI::ExistingFile);
  add_out_options(f, fo->root, fo->day, fo->max_scans, fo->progress);
  f->callback([fo] { log_report(pipeline::import_folder(*fo)); });
}

}  // namespace roctomap::cli
