// roctomap import kitti-raw: a KITTI raw drive as one day.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "data/day_writer.hpp"
#include "data/kitti_camera_view.hpp"
#include "data/kitti_raw.hpp"
#include "data/world_frame.hpp"
#include "pipeline/import_job.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;

ImportReport import_kitti_raw(const ImportKittiRawConfig& c) {
  // DATE/DATE_drive_NNNN_sync: the calibration files are in DATE/.
  const data::RawDrivePath where = data::split_raw_drive_path(c.drive_dir);
  const fs::path date = where.day_dir, drive = date / where.drive_name;
  const data::KittiRawDrive d = data::KittiRawDrive::open(where.day_dir, where.drive_name);
  if (d.size() == 0) throw data::DataError((drive / "velodyne_points" / "data").string(), "no scans (NNNNNNNNNN.bin)");

  // The dataset's world frame: fixed by the first imported drive.
  const std::string frame_path = data::world_frame_path(c.root);
  std::optional<data::KittiWorldFrame> frame = data::read_world_frame(frame_path);
  const bool new_frame = !frame;
  if (new_frame) frame = data::KittiWorldFrame{data::oxts_origin(d.oxts_records().front()), d.velo_from_imu(), c.day};
  const std::vector<data::Pose> poses = data::kitti_world_velo_poses(d.oxts_records(), d.velo_from_imu(), *frame);

  // Lidar -> camera (calib.txt's Tr), and the camera's view for the labels.
  const std::string velo_to_cam = (date / "calib_velo_to_cam.txt").string();
  data::DayFinish finish;
  if (d.has_labels() || fs::exists(velo_to_cam)) finish.lidar_to_camera = data::read_raw_rigid_calib(velo_to_cam);
  std::optional<data::CameraView> view;
  if (d.has_labels())
    view = data::read_kitti_raw_camera_view((date / "calib_cam_to_cam.txt").string(), finish.lidar_to_camera);

  const size_t n = c.max_scans > 0 ? std::min(c.max_scans, d.size()) : d.size();
  const std::string stamps = (drive / "velodyne_points" / "timestamps.txt").string();
  data::DayWriter out(c.root, c.day);
  for (size_t i = 0; i < n; ++i) {
    data::Scan s = d.scan(i);
    if (view) data::ignore_background_outside_view(s, *view);
    if (!finish.times.empty() && s.time < finish.times.back())
      throw data::DataError(stamps, "line " + std::to_string(d.frame(i) + 1) + ": time goes backwards");
    out.add(s);
    finish.times.push_back(s.time);
    finish.poses.push_back(poses[static_cast<size_t>(d.frame(i))]);
    if (c.progress && (i + 1) % std::max<size_t>(1, n / 10) == 0) spdlog::info("import: {}/{} scans", i + 1, n);
  }
  finish.start_note = "s since 1970 (UTC): the first scan, rounded down to 0.1 s";
  if (new_frame) data::write_world_frame(frame_path, *frame);
  ImportReport r;
  r.day_dir = out.commit(finish);
  r.scans = n;
  r.labelled = d.has_labels();
  r.has_poses = true;
  r.notes = "poses from the oxts in the world frame of " + frame_path +
            (new_frame ? " (written now: this drive fixes it)" : " (day " + frame->first_day + "'s)") +
            (r.labelled ? "; labels from tracklet_labels.xml, do-not-care outside the camera's view" : "; no tracklets: unlabelled");
  return r;
}

}  // namespace roctomap::pipeline
