#pragma once
// KITTI raw drives (synced and rectified):
//
//   DAY/calib_imu_to_velo.txt, DAY/calib_velo_to_cam.txt   "R: 9 numbers", "T: 3 numbers"
//   DAY/DRIVE/velodyne_points/data/NNNNNNNNNN.bin          scans (velodyne_bin.hpp)
//   DAY/DRIVE/velodyne_points/timestamps.txt               "2011-09-26 13:02:25.964389445"
//   DAY/DRIVE/oxts/data/NNNNNNNNNN.txt                     GPS/IMU (oxts.hpp)
//   DAY/DRIVE/tracklet_labels.xml                          object tracks (tracklets.hpp)
//
// A drive may hold fewer scans than oxts records and timestamps (a sample of
// the drive): the scans present are used, each with the record and timestamp
// of its frame number.
#include <string>
#include <vector>

#include "data/oxts.hpp"
#include "data/tracklets.hpp"
#include "data/types.hpp"

namespace roctomap::data {

class KittiRawDrive {
 public:
  // DataError naming the file for a missing folder or calibration, fewer
  // oxts records or timestamps than the highest scan frame needs, a
  // tracklet with poses for frames the drive does not have (past its last
  // oxts record), or any malformed file. Without tracklet_labels.xml the
  // scans are unlabelled.
  static KittiRawDrive open(const std::string& day_dir, const std::string& drive_name);

  size_t size() const { return scan_paths_.size(); }  // scans present
  // Scan i (frame frame(i)): points, time (seconds since 1970, the
  // timestamp read as UTC), and, with tracklets, per-point classes: inside a
  // Car box -> car, Pedestrian -> pedestrian, Cyclist -> cyclist, inside a
  // box of another tracked type (Van, Truck, Tram, Misc, Person_sitting) ->
  // kIgnoreLabel, elsewhere background. `instance` is the tracklet index + 1
  // (0 outside every box). A point in several boxes takes the first box in
  // file order.
  Scan scan(size_t i) const;
  // T_w_velo of scan i; the world frame is the IMU frame of frame 0.
  const Pose& pose(size_t i) const { return poses_.at(static_cast<size_t>(frames_.at(i))); }
  double time(size_t i) const { return times_.at(static_cast<size_t>(frames_.at(i))); }
  int64_t frame(size_t i) const { return frames_.at(i); }
  bool has_labels() const { return has_tracklets_; }
  const std::vector<Tracklet>& tracklets() const { return tracklets_; }
  const Pose& velo_from_imu() const { return T_velo_imu_; }
  // Every oxts record of the drive (frame order), for conversions in another
  // world frame (world_frame.hpp).
  const std::vector<OxtsRecord>& oxts_records() const { return records_; }

 private:
  std::vector<std::string> scan_paths_;
  std::vector<int64_t> frames_;
  std::vector<OxtsRecord> records_;  // per frame
  std::vector<Pose> poses_;    // per oxts record (frame)
  std::vector<double> times_;  // per timestamp (frame)
  std::vector<Tracklet> tracklets_;
  bool has_tracklets_ = false;
  Pose T_velo_imu_ = Pose::Identity();
};

// A drive's folder DATE/DATE_drive_NNNN_sync as its day folder (DATE, where
// the calibration files are) and its name; a trailing '/' is allowed.
struct RawDrivePath {
  std::string day_dir, drive_name;
};
RawDrivePath split_raw_drive_path(const std::string& drive_dir);

// "R: 9 numbers" and "T: 3 numbers" of a raw calib file as a transform, R
// replaced by the nearest rotation (SVD; the files' 7 digits leave R^T R - I
// at about 1e-7, which inverses by transposition would carry into poses).
Pose read_raw_rigid_calib(const std::string& path);

// Text timestamps, one per line, as seconds since 1970-01-01 (read as UTC);
// DataError naming the file and line for a malformed one.
std::vector<double> read_raw_timestamps(const std::string& path);

// Per-point class and instance from boxes in the scan's frame (see scan()).
void label_from_tracklets(Scan& scan, const std::vector<TrackletBox>& boxes);

}  // namespace roctomap::data
