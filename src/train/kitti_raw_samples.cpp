#include "train/kitti_raw_samples.hpp"

#include <algorithm>
#include <filesystem>

#include "core/classes.hpp"
#include "data/kitti_camera_view.hpp"
#include "data/kitti_raw.hpp"

namespace roctomap {

std::vector<ObjectSample> kitti_raw_samples(const std::string& drive_dir, const KittiSampleConfig& config,
                                            int scan_stride, uint64_t seed, KittiSampleStats* stats,
                                            int source_block) {
  namespace fs = std::filesystem;
  KittiSampleStats local;
  KittiSampleStats& st = stats ? *stats : local;
  const data::RawDrivePath where = data::split_raw_drive_path(drive_dir);
  const data::KittiRawDrive drive = data::KittiRawDrive::open(where.day_dir, where.drive_name);
  const fs::path date = where.day_dir;
  if (!drive.has_labels())
    throw data::DataError((date / where.drive_name / "tracklet_labels.xml").string(),
                          "missing: detector samples need the drive's tracklet labels");
  if (drive.size() == 0)
    throw data::DataError((date / where.drive_name / "velodyne_points" / "data").string(), "no scans (NNNNNNNNNN.bin)");
  const data::CameraView view = data::read_kitti_raw_camera_view(
      (date / "calib_cam_to_cam.txt").string(), data::read_raw_rigid_calib((date / "calib_velo_to_cam.txt").string()));

  std::vector<ObjectSample> out;
  const size_t stride = static_cast<size_t>(std::max(1, scan_stride));
  for (size_t i = 0; i < drive.size(); i += stride) {
    data::Scan scan = drive.scan(i);
    data::ignore_background_outside_view(scan, view);
    // The tracklet of each object point is its box; its class is the point's.
    std::vector<int> box_class(drive.tracklets().size(), kIgnoreLabel);
    std::vector<int32_t> box_of(scan.size(), -1);
    for (size_t k = 0; k < scan.size(); ++k) {
      if (scan.instance[k] == 0 || scan.label[k] < kCar || scan.label[k] >= kNumClasses) continue;
      box_of[k] = static_cast<int32_t>(scan.instance[k] - 1);
      box_class[box_of[k]] = scan.label[k];
    }
    nn::Rng rng(seed * 7919u + 1000003u + static_cast<uint64_t>(drive.frame(i)));
    const int64_t source = source_block > 0 ? static_cast<int64_t>(drive.frame(i)) / source_block : -1;
    labelled_scan_samples(scan, box_of, box_class, config, source, rng, out, st);
  }
  return out;
}

}  // namespace roctomap
