#pragma once
// Writes test bags with the rosbag API (the same Debian ROS 1 libraries the
// importer reads with). Compiled as C++17 like roctomap_rosbag (ROS 1's
// message headers do not compile as C++20), so this header includes no ROS.
#include <string>
#include <vector>

#include "data/types.hpp"

namespace roctomap::testing {

struct TestCloud {
  double stamp = 0;            // record time and header stamp
  double header_offset = 0;    // added to the header stamp only (a stamp out of record order)
  std::string frame = "velodyne";
  std::vector<float> xyz, intensity;  // intensity empty: no field
  bool float64 = false;               // x, y, z as float64 (else float32)
  bool velodyne_extras = false;       // ring (uint16) and time (float32) fields too
  bool without_z = false;
};

struct TestOdom {
  double stamp = 0;
  std::string frame = "odom", child = "base_link";
  data::Pose pose = data::Pose::Identity();
};

struct TestTf {
  double stamp = 0;
  std::string parent, child;
  data::Pose transform = data::Pose::Identity();  // child -> parent
  bool is_static = false;
};

struct TestBag {
  std::string cloud_topic = "/velodyne_points";
  std::vector<TestCloud> clouds;
  std::string odom_topic = "/odom";
  std::vector<TestOdom> odom;
  std::vector<TestTf> tf;
};

// Messages are written in the order clouds, odometry, tf, each at its stamp
// as the bag's record time.
void write_test_bag(const std::string& path, const TestBag& bag);

}  // namespace roctomap::testing
