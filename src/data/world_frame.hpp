#pragma once
// ROOT/world_frame.yaml: the world frame that all days of a dataset imported
// from KITTI raw drives share (roctomap import kitti-raw).
//
//   source: kitti_raw_oxts
//   first_day: "01"                 # the day that fixed it
//   oxts_origin: {lat: 49.01, lon: 8.43, alt: 112.8, roll: 0.02, pitch: 0.01, yaw: 0.5,
//                 mercator_scale: 0.6557}
//   velo_from_imu: [12 numbers]     # 3x4 row-major, the first day's lidar mounting
//
// The world is the first day's first lidar frame: a drive's lidar pose i is
//   T_w_velo(i) = velo_from_imu * T_origin_imu(i) * T_velo_imu(drive)^-1
// with T_origin_imu from oxts_to_imu_poses(records, oxts_origin), so the first
// day's first pose is the identity and later drives of the same place land in
// the same frame. Numbers are written with 17 digits (read back exactly).
#include <optional>
#include <string>

#include "data/oxts.hpp"
#include "data/types.hpp"

namespace roctomap::data {

struct KittiWorldFrame {
  OxtsOrigin oxts_origin;
  Pose velo_from_imu = Pose::Identity();
  std::string first_day;
};

// ROOT/world_frame.yaml.
std::string world_frame_path(const std::string& root);

// std::nullopt when the file does not exist; DataError naming it for YAML
// that does not parse, a missing or non-finite key, or a rotation that is
// not one.
std::optional<KittiWorldFrame> read_world_frame(const std::string& path);
// Atomic.
void write_world_frame(const std::string& path, const KittiWorldFrame& frame);

// Lidar poses in that world frame (the formula above).
std::vector<Pose> kitti_world_velo_poses(const std::vector<OxtsRecord>& records, const Pose& velo_from_imu,
                                         const KittiWorldFrame& frame);

}  // namespace roctomap::data
