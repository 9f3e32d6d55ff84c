// roctomap import kitti-raw on the real drive: poses against the devkit
// conversion of KittiRawDrive, labels against the tracklet labelling and the
// camera's view, times, one world frame over days (the drive twice, and a
// shifted copy), and bad drives leaving no day behind.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "core/classes.hpp"
#include "data/day_meta.hpp"
#include "data/kitti_camera_view.hpp"
#include "data/kitti_raw.hpp"
#include "data/semantickitti.hpp"
#include "data/world_frame.hpp"
#include "pipeline/import_job.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using roctomap::testing::expect_data_error;

namespace {

const fs::path kDate = fs::path(ROCTOMAP_SHARED_DATA_DIR) / "kitti_raw" / "2011_09_26";
const char* kDrive = "2011_09_26_drive_0001_sync";
constexpr size_t kScans = 4;

#define SKIP_WITHOUT_DRIVE() \
  if (!fs::is_directory(kDate / kDrive)) GTEST_SKIP() << "no KITTI raw drive at " << (kDate / kDrive)

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

class ImportKittiRaw : public roctomap::testing::TempDirTest {
 protected:
  // A copy of the drive with its first `scans` scans (oxts, timestamps, tracklets, calibration whole).
  fs::path copy_drive(const std::string& date_name, size_t scans) {
    const fs::path date = dir_ / date_name;
    const fs::path drive = date / kDrive;
    fs::create_directories(drive / "velodyne_points" / "data");
    for (const char* f : {"calib_imu_to_velo.txt", "calib_velo_to_cam.txt", "calib_cam_to_cam.txt"}) fs::copy(kDate / f, date / f);
    fs::copy(kDate / kDrive / "oxts", drive / "oxts", fs::copy_options::recursive);
    fs::copy(kDate / kDrive / "tracklet_labels.xml", drive / "tracklet_labels.xml");
    fs::copy(kDate / kDrive / "velodyne_points" / "timestamps.txt", drive / "velodyne_points" / "timestamps.txt");
    for (size_t i = 0; i < scans; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%010zu.bin", i);
      fs::copy(kDate / kDrive / "velodyne_points" / "data" / name, drive / "velodyne_points" / "data" / name);
    }
    return drive;
  }
  pipeline::ImportReport import(const fs::path& drive, const std::string& day, const std::string& root = "") {
    pipeline::ImportKittiRawConfig c;
    c.drive_dir = drive.string();
    c.root = root.empty() ? path("root") : root;
    c.day = day;
    c.max_scans = kScans;
    c.progress = false;
    return pipeline::import_kitti_raw(c);
  }
  // Nothing under ROOT/sequences but the given days (no temp folder).
  void expect_only_days(const std::vector<std::string>& days) {
    std::vector<std::string> have;
    if (fs::exists(path("root/sequences")))
      for (const auto& e : fs::directory_iterator(path("root/sequences"))) have.push_back(e.path().filename().string());
    std::sort(have.begin(), have.end());
    EXPECT_EQ(have, days);
  }
};

TEST_F(ImportKittiRaw, PosesTimesAndLabelsMatchTheDriveReader) {
  SKIP_WITHOUT_DRIVE();
  const pipeline::ImportReport r = import(kDate / kDrive, "01");
  EXPECT_EQ(r.scans, kScans);
  EXPECT_TRUE(r.labelled);
  const data::KittiRawDrive drive = data::KittiRawDrive::open(kDate.string(), kDrive);
  const data::SemanticKittiSequence seq =
      data::SemanticKittiSequence::open(path("root"), "01", data::default_semantickitti_class_map());
  ASSERT_EQ(seq.size(), kScans);
  ASSERT_TRUE(seq.has_labels());
  const auto start = data::read_day_start_time(seq.dir() + "/day.yaml");
  ASSERT_TRUE(start.has_value());
  const data::Pose to_first_lidar = drive.pose(0).inverse();
  const data::CameraView view = data::read_kitti_raw_camera_view((kDate / "calib_cam_to_cam.txt").string(),
                                                                 data::read_raw_rigid_calib((kDate / "calib_velo_to_cam.txt").string()));
  size_t car = 0, background = 0, outside = 0;
  for (size_t i = 0; i < kScans; ++i) {
    // World: the first lidar frame (the devkit's poses, made relative to scan 0).
    const data::Pose want = to_first_lidar * drive.pose(i);
    EXPECT_LT((seq.pose(i).matrix() - want.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "scan " << i;
    EXPECT_NEAR(seq.time(i) + *start, drive.time(i), 1e-6) << "scan " << i;
    const data::Scan got = seq.scan(i), ref = drive.scan(i);
    ASSERT_EQ(got.xyz, ref.xyz);
    for (size_t k = 0; k < ref.size(); ++k) {
      if (ref.label[k] != kBackground) {
        ASSERT_EQ(got.label[k], ref.label[k]) << "scan " << i << " point " << k;
        ASSERT_EQ(got.instance[k], ref.instance[k]);
        car += ref.label[k] == kCar;
      } else {
        const bool seen = view.sees(ref.point(k).cast<double>());
        ASSERT_EQ(got.label[k], seen ? kBackground : kIgnoreLabel) << "scan " << i << " point " << k;
        (seen ? background : outside)++;
      }
    }
  }
  EXPECT_NEAR(seq.pose(0).translation().norm(), 0.0, 1e-9);
  EXPECT_GT(car, 100u);
  EXPECT_GT(background, 10000u);
  EXPECT_GT(outside, background);  // the camera sees about a quarter of a 360-degree scan
  expect_only_days({"01"});
}

TEST_F(ImportKittiRaw, SecondDriveOfThePlaceSharesTheWorldFrame) {
  SKIP_WITHOUT_DRIVE();
  import(kDate / kDrive, "01");
  const std::string frame_file = slurp(path("root/world_frame.yaml"));
  import(kDate / kDrive, "02");
  EXPECT_EQ(slurp(path("root/world_frame.yaml")), frame_file);  // fixed by day 01
  EXPECT_EQ(slurp(path("root/sequences/01/poses.txt")), slurp(path("root/sequences/02/poses.txt")));

  // The same drive shifted 20 m east in longitude (and 3 m up): its poses are day 01's
  // moved by that offset, not restarted at the identity.
  const fs::path shifted = copy_drive("shifted", kScans);
  const data::OxtsOrigin origin = data::oxts_origin(data::read_oxts_record((kDate / kDrive / "oxts/data/0000000000.txt").string()));
  const double dlon = 20.0 / (origin.mercator_scale * 6378137.0 * M_PI / 180.0);
  for (const auto& e : fs::directory_iterator(shifted / "oxts" / "data")) {
    std::ifstream in(e.path());
    std::vector<double> v;
    double x;
    while (in >> x) v.push_back(x);
    in.close();
    v[1] += dlon;
    v[2] += 3.0;
    std::ofstream out(e.path());
    out.precision(17);
    for (double y : v) out << y << ' ';
  }
  import(shifted, "03");
  const auto cm = data::default_semantickitti_class_map();
  const auto d1 = data::SemanticKittiSequence::open(path("root"), "01", cm);
  const auto d3 = data::SemanticKittiSequence::open(path("root"), "03", cm);
  const data::KittiWorldFrame frame = *data::read_world_frame(path("root/world_frame.yaml"));
  // East and up in the Mercator frame, seen in the world frame (day 01's first lidar frame):
  // R_velo_imu * R_imu0^T.
  const Eigen::Matrix3d R_imu0 = (Eigen::AngleAxisd(origin.record.yaw, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(origin.record.pitch, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(origin.record.roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
  const Eigen::Vector3d offset = frame.velo_from_imu.rotation() * R_imu0.transpose() * Eigen::Vector3d(20.0, 0.0, 3.0);
  for (size_t i = 0; i < kScans; ++i) {
    EXPECT_LT((d3.pose(i).translation() - d1.pose(i).translation() - offset).norm(), 1e-6) << "scan " << i;
    EXPECT_LT((d3.pose(i).rotation() - d1.pose(i).rotation()).cwiseAbs().maxCoeff(), 1e-9);
  }
  EXPECT_NEAR(d3.pose(0).translation().norm(), std::sqrt(409.0), 1e-6);

  // Imported alone, the shifted drive fixes its own frame: pose 0 is the identity.
  import(shifted, "01", path("alone"));
  const auto alone = data::SemanticKittiSequence::open(path("alone"), "01", cm);
  EXPECT_NEAR(alone.pose(0).translation().norm(), 0.0, 1e-9);
}

TEST_F(ImportKittiRaw, ExistingDayIsRefused) {
  SKIP_WITHOUT_DRIVE();
  import(kDate / kDrive, "01");
  const std::string poses = slurp(path("root/sequences/01/poses.txt"));
  expect_data_error([&] { import(kDate / kDrive, "01"); }, "sequences/01", "day already exists");
  EXPECT_EQ(slurp(path("root/sequences/01/poses.txt")), poses);
  expect_data_error([&] { import(kDate / kDrive, "day1"); }, "sequences/day1", "not a sequence number");
  expect_only_days({"01"});
}

TEST_F(ImportKittiRaw, BadDrivesNameTheFileAndLeaveNoDay) {
  SKIP_WITHOUT_DRIVE();
  const fs::path oxts = fs::path("oxts") / "data";
  {  // oxts folder missing
    const fs::path d = copy_drive("a", kScans);
    fs::remove_all(d / "oxts");
    expect_data_error([&] { import(d, "01"); }, (d / oxts).string(), "oxts folder does not exist");
  }
  {  // a short oxts record
    const fs::path d = copy_drive("b", kScans);
    std::ofstream(d / oxts / "0000000002.txt") << "49.0 8.4 116.4 0.03 0.009";
    expect_data_error([&] { import(d, "01"); }, (d / oxts / "0000000002.txt").string(), "expected 30 values, got 5");
  }
  {  // fewer oxts records than scans
    const fs::path d = copy_drive("c", kScans);
    for (int k = 2; k < 108; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%010d.txt", k);
      fs::remove(d / oxts / name);
    }
    expect_data_error([&] { import(d, "01"); }, (d / oxts).string(), "has 2 oxts records for scans up to frame 3");
  }
  {  // tracklets for frames the drive does not have (oxts cut to 60 records; tracks run to frame 107)
    const fs::path d = copy_drive("t", kScans);
    for (int k = 60; k < 108; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%010d.txt", k);
      fs::remove(d / oxts / name);
    }
    expect_data_error([&] { import(d, "01"); }, (d / "tracklet_labels.xml").string(), "but the drive has only 60 frames");
  }
  {  // times going backwards
    const fs::path d = copy_drive("e", kScans);
    std::ifstream in(d / "velodyne_points" / "timestamps.txt");
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    in.close();
    std::swap(lines[1], lines[2]);
    std::ofstream out(d / "velodyne_points" / "timestamps.txt");
    for (const auto& l : lines) out << l << '\n';
    out.close();
    expect_data_error([&] { import(d, "01"); }, (d / "velodyne_points" / "timestamps.txt").string(),
                      "line 3: time goes backwards");
  }
  expect_only_days({});
  EXPECT_FALSE(fs::exists(path("root/world_frame.yaml")));
}

TEST_F(ImportKittiRaw, WorldFrameFileReadsBackExactly) {
  data::KittiWorldFrame f;
  f.oxts_origin = data::oxts_origin({49.015003823272, 8.4342971002335, 116.43032836914, 0.035752, 0.00903, -2.6087069803847});
  f.velo_from_imu = Eigen::Translation3d(0.81, -0.32, 0.80) * Eigen::AngleAxisd(0.01, Eigen::Vector3d(1, 2, 3).normalized());
  f.first_day = "01";
  data::write_world_frame(path("w.yaml"), f);
  const auto g = data::read_world_frame(path("w.yaml"));
  ASSERT_TRUE(g);
  EXPECT_EQ(g->oxts_origin.record.lat, f.oxts_origin.record.lat);
  EXPECT_EQ(g->oxts_origin.record.yaw, f.oxts_origin.record.yaw);
  EXPECT_EQ(g->oxts_origin.mercator_scale, f.oxts_origin.mercator_scale);
  EXPECT_EQ(g->velo_from_imu.matrix(), f.velo_from_imu.matrix());
  EXPECT_EQ(g->first_day, "01");
  EXPECT_FALSE(data::read_world_frame(path("none.yaml")));
  std::ofstream(path("bad.yaml")) << "oxts_origin: {lat: 1, lon: 2, alt: 3, roll: 0, pitch: 0, yaw: .nan, mercator_scale: 0.5}\n";
  expect_data_error([&] { data::read_world_frame(path("bad.yaml")); }, path("bad.yaml"), "'yaw' is NaN or infinite");
}

}  // namespace
