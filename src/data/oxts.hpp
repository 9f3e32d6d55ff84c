#pragma once
// KITTI raw GPS/IMU records (oxts/data/NNNNNNNNNN.txt: 30 numbers per file,
// oxts/dataformat.txt) and their conversion to poses, as in the KITTI raw
// devkit's convertOxtsToPose.m (also pykitti).
#include <string>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

// The first six of the 30 values; angles in radians, lat/lon in degrees.
struct OxtsRecord {
  double lat = 0, lon = 0, alt = 0;     // WGS84 degrees, metres
  double roll = 0, pitch = 0, yaw = 0;  // rad; yaw 0 = east, counter-clockwise
};

// One record file; DataError naming the file unless it holds 30 numbers with
// the first six finite.
OxtsRecord read_oxts_record(const std::string& path);

// Every NNNNNNNNNN.txt of a folder, in frame order; DataError when the file
// names are not the frames 0, 1, ..., n-1.
std::vector<OxtsRecord> read_oxts_dir(const std::string& dir);

// Where the conversion's world frame lies: the IMU frame at one record (the
// first of a drive, or the first imported day's first record, so that several
// drives of one place share a world frame) and the Mercator scale.
struct OxtsOrigin {
  OxtsRecord record;
  double mercator_scale = 1;  // cos(lat) of the record that fixed it
};
// The origin at `first`: its record and scale cos(first.lat).
OxtsOrigin oxts_origin(const OxtsRecord& first);

// IMU poses T_w_imu. Mercator with the origin's scale s and er = 6378137 m:
//   t = (s er lon pi/180, s er log(tan((90 + lat) pi/360)), alt),
//   R = Rz(yaw) Ry(pitch) Rx(roll);
// then made relative to the origin's pose (the world frame is the IMU frame
// at the origin's record). Without an origin, the first record's: pose 0 is
// the identity.
std::vector<Pose> oxts_to_imu_poses(const std::vector<OxtsRecord>& records);
std::vector<Pose> oxts_to_imu_poses(const std::vector<OxtsRecord>& records, const OxtsOrigin& origin);

// Velodyne poses T_w_velo = T_w_imu * T_velo_imu^-1, where T_velo_imu maps IMU
// coordinates to Velodyne coordinates (calib_imu_to_velo.txt).
std::vector<Pose> oxts_to_velo_poses(const std::vector<OxtsRecord>& records, const Pose& T_velo_imu);

}  // namespace roctomap::data
