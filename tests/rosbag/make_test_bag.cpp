// A bag from the first N scans of a KITTI raw drive, for the command-line
// tests (tests/cli/bad_input.sh): clouds on /velodyne_points, the IMU's poses
// on /odom, the lidar's mounting in /tf_static; optionally broken.
//   make_test_bag OUT.bag DATE_DIR DRIVE N [ok|no-z|empty|backwards]
#include <cstdio>
#include <string>

#include "data/kitti_raw.hpp"
#include "rosbag/bag_writer.hpp"

int main(int argc, char** argv) {
  using namespace roctomap;
  if (argc < 5) {
    std::fprintf(stderr, "usage: make_test_bag OUT.bag DATE_DIR DRIVE N [ok|no-z|empty|backwards]\n");
    return 2;
  }
  const std::string broken = argc > 5 ? argv[5] : "ok";
  const data::KittiRawDrive d = data::KittiRawDrive::open(argv[2], argv[3]);
  testing::TestBag bag;
  const size_t n = std::stoul(argv[4]);
  for (size_t i = 0; i < n && i < d.size(); ++i) {
    const data::Scan s = d.scan(i);
    testing::TestCloud c;
    c.stamp = s.time;
    c.xyz = s.xyz;
    c.intensity = s.intensity;
    bag.clouds.push_back(c);
    bag.odom.push_back({s.time, "odom", "base_link", d.pose(i) * d.velo_from_imu()});
  }
  bag.tf.push_back({d.time(0), "base_link", "velodyne", d.velo_from_imu().inverse(), true});
  if (broken == "no-z") bag.clouds.back().without_z = true;
  if (broken == "empty") bag.clouds.back().xyz.clear(), bag.clouds.back().intensity.clear();
  if (broken == "backwards") bag.clouds.back().header_offset = bag.clouds.front().stamp - bag.clouds.back().stamp - 1.0;
  testing::write_test_bag(argv[1], bag);
  return 0;
}
