// roctomap import bag: bags written with the rosbag API from the real KITTI
// drive (clouds in the lidar frame, the IMU's poses as odometry or tf, the
// lidar's mounting in /tf_static) read back through the SemanticKITTI reader
// and compared with the drive; bad bags named by file and topic, no day left.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "data/day_meta.hpp"
#include "data/kitti_raw.hpp"
#include "data/rosbag/bag_reader.hpp"
#include "data/semantickitti.hpp"
#include "pipeline/import_job.hpp"
#include "rosbag/bag_writer.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using roctomap::testing::expect_data_error;

namespace {

const fs::path kDate = fs::path(ROCTOMAP_SHARED_DATA_DIR) / "kitti_raw" / "2011_09_26";
const char* kDrive = "2011_09_26_drive_0001_sync";
constexpr size_t kScans = 3;

#define SKIP_WITHOUT_DRIVE() \
  if (!fs::is_directory(kDate / kDrive)) GTEST_SKIP() << "no KITTI raw drive at " << (kDate / kDrive)

class ImportBag : public roctomap::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    if (!fs::is_directory(kDate / kDrive)) return;
    drive_ = std::make_unique<data::KittiRawDrive>(data::KittiRawDrive::open(kDate.string(), kDrive));
    // The KITTI car as a robot: base_link is the IMU, velodyne is mounted on it.
    imu_from_velo_ = drive_->velo_from_imu().inverse();
    for (size_t i = 0; i < kScans; ++i) {
      const data::Scan s = drive_->scan(i);
      roctomap::testing::TestCloud c;
      c.stamp = s.time;
      c.xyz = s.xyz;
      c.intensity = s.intensity;
      c.velodyne_extras = true;
      bag_.clouds.push_back(c);
      bag_.odom.push_back({s.time, "odom", "base_link", drive_->pose(i) * drive_->velo_from_imu()});
    }
    bag_.tf.push_back({drive_->time(0), "base_link", "velodyne", imu_from_velo_, true});
  }
  pipeline::ImportBagConfig config() {
    pipeline::ImportBagConfig c;
    c.bag = path("rec.bag");
    c.cloud_topic = "/velodyne_points";
    c.root = path("root");
    c.day = "01";
    c.progress = false;
    return c;
  }
  data::SemanticKittiSequence read_day() {
    return data::SemanticKittiSequence::open(path("root"), "01", data::default_semantickitti_class_map());
  }
  void expect_same_as_drive(const data::SemanticKittiSequence& seq) {
    ASSERT_EQ(seq.size(), kScans);
    const double start = *data::read_day_start_time(seq.dir() + "/day.yaml");
    for (size_t i = 0; i < kScans; ++i) {
      EXPECT_LT((seq.pose(i).matrix() - drive_->pose(i).matrix()).cwiseAbs().maxCoeff(), 1e-6) << "scan " << i;
      EXPECT_NEAR(seq.time(i) + start, drive_->time(i), 1e-6);
      const data::Scan got = seq.scan(i), want = drive_->scan(i);
      EXPECT_EQ(got.xyz, want.xyz) << "scan " << i;
      EXPECT_EQ(got.intensity, want.intensity) << "scan " << i;
    }
  }
  bool no_day_left() const { return !fs::exists(dir_ / "root" / "sequences") || fs::is_empty(dir_ / "root" / "sequences"); }

  std::unique_ptr<data::KittiRawDrive> drive_;
  data::Pose imu_from_velo_;
  roctomap::testing::TestBag bag_;
};

TEST_F(ImportBag, OdometryWithTheMountingFromTfStatic) {
  SKIP_WITHOUT_DRIVE();
  // A cloud before the first odometry message is skipped, not guessed.
  roctomap::testing::TestCloud early = bag_.clouds[0];
  early.stamp -= 1.0;
  bag_.clouds.insert(bag_.clouds.begin(), early);
  roctomap::testing::write_test_bag(path("rec.bag"), bag_);
  auto c = config();
  c.odom_topic = "/odom";
  const auto r = pipeline::import_bag(c);
  EXPECT_EQ(r.scans, kScans);
  EXPECT_NE(r.notes.find("1 clouds outside the poses' time span skipped"), std::string::npos) << r.notes;
  expect_same_as_drive(read_day());
}

TEST_F(ImportBag, OdometryWithTheMountingGivenAndFloat64Points) {
  SKIP_WITHOUT_DRIVE();
  bag_.tf.clear();
  for (auto& cl : bag_.clouds) cl.float64 = true;
  roctomap::testing::write_test_bag(path("rec.bag"), bag_);
  auto c = config();
  c.odom_topic = "/odom";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "no mounting of the lidar frame 'velodyne'");
  EXPECT_TRUE(no_day_left());
  c.lidar_mount = imu_from_velo_;
  pipeline::import_bag(c);
  expect_same_as_drive(read_day());
}

TEST_F(ImportBag, TfLookupsInAFixedFrame) {
  SKIP_WITHOUT_DRIVE();
  for (const auto& o : bag_.odom) bag_.tf.push_back({o.stamp, "map", "base_link", o.pose, false});
  bag_.odom.clear();
  roctomap::testing::write_test_bag(path("rec.bag"), bag_);
  auto c = config();
  c.fixed_frame = "map";
  pipeline::import_bag(c);
  expect_same_as_drive(read_day());
}

TEST_F(ImportBag, WithoutPosesOnlyScansAndTimes) {
  SKIP_WITHOUT_DRIVE();
  roctomap::testing::write_test_bag(path("rec.bag"), bag_);
  auto c = config();
  c.max_scans = 2;
  const auto r = pipeline::import_bag(c);
  EXPECT_EQ(r.scans, 2u);
  EXPECT_FALSE(r.has_poses);
  EXPECT_FALSE(fs::exists(path("root/sequences/01/poses.txt")));
  EXPECT_EQ(data::read_times(path("root/sequences/01/times.txt")).size(), 2u);
}

TEST_F(ImportBag, BadBagsNameFileAndTopicAndLeaveNoDay) {
  SKIP_WITHOUT_DRIVE();
  auto c = config();
  roctomap::testing::write_test_bag(path("rec.bag"), bag_);
  c.cloud_topic = "/points";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"),
                    "topic /points is not in the bag (topics: /odom (nav_msgs/Odometry), /tf_static (tf2_msgs/TFMessage), "
                    "/velodyne_points (sensor_msgs/PointCloud2))");
  c.cloud_topic = "/odom";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "topic /odom has type nav_msgs/Odometry, not sensor_msgs/PointCloud2");
  c.cloud_topic = "/velodyne_points";
  c.odom_topic = "/tf_static";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "topic /tf_static has type tf2_msgs/TFMessage, not nav_msgs/Odometry");
  c.odom_topic = "";

  auto write = [&](const std::function<void(roctomap::testing::TestBag&)>& edit) {
    roctomap::testing::TestBag b = bag_;
    edit(b);
    roctomap::testing::write_test_bag(path("rec.bag"), b);
  };
  write([](roctomap::testing::TestBag& b) { b.clouds[1].without_z = true; });
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "topic /velodyne_points, message 1: point cloud has no x, y, z fields");
  write([](roctomap::testing::TestBag& b) { b.clouds[2].xyz.clear(), b.clouds[2].intensity.clear(); });
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "topic /velodyne_points, message 2: empty cloud");
  write([](roctomap::testing::TestBag& b) { b.clouds[2].header_offset = b.clouds[0].stamp - b.clouds[2].stamp - 0.5; });
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "message 2: stamp");
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "times go backwards");
  write([](roctomap::testing::TestBag& b) { for (auto& o : b.odom) o.stamp += 100; });
  c.odom_topic = "/odom";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "no cloud of topic /velodyne_points lies within the time span");
  c.odom_topic = "";
  c.fixed_frame = "world";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "no transform world <- velodyne");
  std::ofstream(path("rec.bag")) << "not a bag";
  expect_data_error([&] { pipeline::import_bag(c); }, path("rec.bag"), "cannot read ROS bag");
  EXPECT_TRUE(no_day_left());
}

}  // namespace
