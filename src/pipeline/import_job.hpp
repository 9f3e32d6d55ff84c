#pragma once
// `roctomap import`: recordings in, one day of the SemanticKITTI layout out
// (ROOT/sequences/SS: velodyne/, labels/ when labelled, poses.txt when the
// recording has poses, times.txt, calib.txt, day.yaml), written whole or not
// at all (data/day_writer.hpp), so that groundtruth, infer and eval read it.
//
//   import_kitti_raw  a KITTI raw drive: scans, times, poses from the oxts in
//                     the dataset's world frame (ROOT/world_frame.yaml, fixed by
//                     the first imported drive), tracklet labels
//   import_bag        a ROS 1 bag: PointCloud2 clouds, poses from odometry or tf
//   import_folder     a folder of PCD / PLY / .bin scans with a times file
#include <cstddef>
#include <optional>
#include <string>

#include "data/types.hpp"

namespace roctomap::pipeline {

struct ImportKittiRawConfig {
  std::string drive_dir;  // DATE/DATE_drive_NNNN_sync (calibration files in DATE/)
  std::string root;       // dataset root (created when absent)
  std::string day;        // sequence name, e.g. 01
  size_t max_scans = 0;   // the first N scans only; 0: all
  bool progress = true;
};

struct ImportBagConfig {
  std::string bag, cloud_topic;
  std::string odom_topic;           // nav_msgs/Odometry; "" for none
  std::string fixed_frame;          // tf lookups fixed <- cloud frame; "" for none
  std::optional<data::Pose> lidar_mount;  // base -> lidar mounting (T_base_lidar); default from /tf_static
  std::string root, day;
  size_t max_scans = 0;
  bool progress = true;
};

struct ImportFolderConfig {
  std::string dir;         // scans *.pcd, *.ply, *.bin (any case), in file-name order
  std::string times;       // one time (s) per scan and line, non-decreasing
  std::string poses;       // optional: one 3x4 row-major lidar pose per line; "" for none
  std::string root, day;
  size_t max_scans = 0;
  bool progress = true;
};

struct ImportReport {
  std::string day_dir;      // ROOT/sequences/SS
  size_t scans = 0;
  bool labelled = false;
  bool has_poses = false;
  std::string notes;        // one line for the log: where the poses came from, what was skipped
};

// data::DataError naming the input file (and topic, message or line) for bad
// input; nothing is left under ROOT/sequences then.
ImportReport import_kitti_raw(const ImportKittiRawConfig& config);
// std::runtime_error when roctomap was built without the ROS libraries.
ImportReport import_bag(const ImportBagConfig& config);
ImportReport import_folder(const ImportFolderConfig& config);

// Whether this build reads ROS bags.
bool bag_import_available();

}  // namespace roctomap::pipeline
