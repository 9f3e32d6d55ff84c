#include "data/kitti_raw.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "data/kitti_calib.hpp"
#include "data/oxts.hpp"
#include "data/velodyne_bin.hpp"
#include "core/classes.hpp"

namespace roctomap::data {
namespace fs = std::filesystem;
namespace {

// Days from 1970-01-01 to y-m-d, proleptic Gregorian (H. Hinnant's days_from_civil).
int64_t days_from_civil(int64_t y, int64_t m, int64_t d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const int64_t yoe = y - era * 400;
  const int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

int32_t class_of_tracklet_type(const std::string& type) {
  if (type == "Car") return kCar;
  if (type == "Pedestrian") return kPedestrian;
  if (type == "Cyclist") return kCyclist;
  return kIgnoreLabel;  // Van, Truck, Tram, Misc, Person_sitting, ...
}

}  // namespace

RawDrivePath split_raw_drive_path(const std::string& drive_dir) {
  fs::path drive = fs::path(drive_dir).lexically_normal();
  if (drive.filename().empty()) drive = drive.parent_path();
  const fs::path date = drive.has_parent_path() ? drive.parent_path() : fs::path(".");
  return {date.string(), drive.filename().string()};
}

Pose read_raw_rigid_calib(const std::string& path) {
  const auto calib = read_kitti_calib(path);
  const std::vector<double>& R = calib_entry(calib, "R", 9, path);
  const std::vector<double>& T = calib_entry(calib, "T", 3, path);
  Pose pose = pose_from_3x4({R[0], R[1], R[2], T[0], R[3], R[4], R[5], T[1], R[6], R[7], R[8], T[2]}, path, "R");
  // The files print 7 digits, so R^T R is I only to about 1e-7; the nearest
  // rotation makes inverses exact (Isometry3d inverts by transposing).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(pose.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  pose.linear() = svd.matrixU() * svd.matrixV().transpose();
  return pose;
}

std::vector<double> read_raw_timestamps(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw DataError(path, "cannot open timestamps file");
  std::vector<double> times;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    int y = 0, mo = 0, d = 0, h = 0, mi = 0, consumed = 0;
    double s = 0;
    const bool ok = std::sscanf(line.c_str(), "%4d-%2d-%2d %2d:%2d:%lf%n", &y, &mo, &d, &h, &mi, &s, &consumed) == 6 &&
                    line.find_first_not_of(" \t\r", static_cast<size_t>(consumed)) == std::string::npos && mo >= 1 &&
                    mo <= 12 && d >= 1 && d <= 31 && h >= 0 && h < 24 && mi >= 0 && mi < 60 && s >= 0 && s < 61;
    if (!ok)
      throw DataError(path, "line " + std::to_string(lineno) + ": expected 'YYYY-MM-DD HH:MM:SS.fffffffff', got '" + line + "'");
    times.push_back(static_cast<double>(days_from_civil(y, mo, d) * 86400 + h * 3600 + mi * 60) + s);
  }
  return times;
}

void label_from_tracklets(Scan& scan, const std::vector<TrackletBox>& boxes) {
  const size_t n = scan.size();
  scan.label.assign(n, kBackground);
  scan.instance.assign(n, 0);
  std::vector<int32_t> box_class;
  for (const TrackletBox& b : boxes) box_class.push_back(class_of_tracklet_type(b.type));
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = scan.point(i).cast<double>();
    for (size_t k = 0; k < boxes.size(); ++k)
      if (boxes[k].contains(p)) {
        scan.label[i] = box_class[k];
        scan.instance[i] = static_cast<uint32_t>(boxes[k].tracklet + 1);
        break;
      }
  }
}

KittiRawDrive KittiRawDrive::open(const std::string& day_dir, const std::string& drive_name) {
  KittiRawDrive d;
  const fs::path drive = fs::path(day_dir) / drive_name;
  if (!fs::is_directory(drive)) throw DataError(drive.string(), "drive folder does not exist");
  const fs::path velo = drive / "velodyne_points" / "data";
  if (!fs::is_directory(velo)) throw DataError(velo.string(), "scan folder does not exist");

  // Scans present, by frame number.
  std::vector<std::pair<int64_t, std::string>> scans;
  for (const auto& e : fs::directory_iterator(velo)) {
    if (e.path().extension() != ".bin") continue;
    const std::string stem = e.path().stem().string();
    if (stem.empty() || stem.size() > 18 || !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw DataError(e.path().string(), "scan file name is not a frame number (NNNNNNNNNN.bin)");
    scans.emplace_back(std::stoll(stem), e.path().string());
  }
  std::sort(scans.begin(), scans.end());
  for (const auto& [frame, p] : scans) {
    d.frames_.push_back(frame);
    d.scan_paths_.push_back(p);
  }
  const size_t frames_needed = scans.empty() ? 0 : static_cast<size_t>(scans.back().first) + 1;

  d.T_velo_imu_ = read_raw_rigid_calib((fs::path(day_dir) / "calib_imu_to_velo.txt").string());
  const fs::path oxts = drive / "oxts" / "data";
  d.records_ = read_oxts_dir(oxts.string());
  d.poses_ = oxts_to_velo_poses(d.records_, d.T_velo_imu_);
  if (d.poses_.size() < frames_needed)
    throw DataError(oxts.string(), "has " + std::to_string(d.poses_.size()) + " oxts records for scans up to frame " +
                                       std::to_string(frames_needed - 1));
  const std::string stamps = (drive / "velodyne_points" / "timestamps.txt").string();
  d.times_ = read_raw_timestamps(stamps);
  if (d.times_.size() < frames_needed)
    throw DataError(stamps, "has " + std::to_string(d.times_.size()) + " timestamps for scans up to frame " +
                                std::to_string(frames_needed - 1));

  const fs::path xml = drive / "tracklet_labels.xml";
  d.has_tracklets_ = fs::exists(xml);
  if (d.has_tracklets_) d.tracklets_ = read_tracklets(xml.string());
  for (size_t k = 0; k < d.tracklets_.size(); ++k) {
    const Tracklet& t = d.tracklets_[k];
    if (t.first_frame < 0 || (!t.poses.empty() && static_cast<size_t>(t.last_frame()) >= d.poses_.size()))
      throw DataError(xml.string(), "tracklet " + std::to_string(k) + " (" + t.type + ") has poses for frames " +
                                        std::to_string(t.first_frame) + ".." + std::to_string(t.last_frame()) +
                                        ", but the drive has only " + std::to_string(d.poses_.size()) + " frames (oxts records in " +
                                        oxts.string() + ")");
  }
  return d;
}

Scan KittiRawDrive::scan(size_t i) const {
  Scan s = read_velodyne_bin(scan_paths_.at(i));
  s.index = frames_[i];
  s.time = times_[static_cast<size_t>(frames_[i])];
  if (has_tracklets_) label_from_tracklets(s, boxes_at_frame(tracklets_, static_cast<int>(frames_[i])));
  return s;
}

}  // namespace roctomap::data
