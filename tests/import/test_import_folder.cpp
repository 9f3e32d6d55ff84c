// roctomap import folder (PCD / PLY / .bin scans and a times file) and the
// day writer under it: read back through the SemanticKITTI reader, natural
// file order, all-or-nothing days, bad times and counts named by file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "core/classes.hpp"
#include "data/day_meta.hpp"
#include "data/day_writer.hpp"
#include "data/point_cloud_io.hpp"
#include "data/scan_folder.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"
#include "pipeline/import_job.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using roctomap::testing::expect_data_error;

namespace {

data::Scan scan_of(std::vector<float> xyz) {
  data::Scan s;
  s.xyz = std::move(xyz);
  return s;
}

class ImportFolder : public roctomap::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    fs::create_directories(path("scans"));
    // scan_2.pcd, scan_10.bin, scan_9.ply: file-name order with numbers compared as numbers is 2, 9, 10.
    data::write_point_cloud(path("scans/scan_2.pcd"), scan_of({1, 2, 3, 4, 5, 6}));
    data::write_point_cloud(path("scans/scan_9.ply"), scan_of({7, 8, 9}));
    data::write_velodyne_bin(path("scans/scan_10.bin"), scan_of({-1, -2, -3, 0.5f, 0.25f, 0.125f, 9, 9, 9}));
    std::ofstream(path("scans/notes.txt")) << "not a scan\n";
    std::ofstream(path("times.txt")) << "1700000000.25\n1700000000.35\n1700000000.45\n";
    std::ofstream(path("poses.txt")) << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n1 0 0 2 0 1 0 0 0 0 1 0\n";
  }
  pipeline::ImportFolderConfig config() {
    pipeline::ImportFolderConfig c;
    c.dir = path("scans");
    c.times = path("times.txt");
    c.root = path("root");
    c.day = "05";
    c.progress = false;
    return c;
  }
  bool no_day_left() const {
    if (!fs::exists(dir_ / "root" / "sequences")) return true;
    return fs::is_empty(dir_ / "root" / "sequences");
  }
};

TEST_F(ImportFolder, ScansInNaturalOrderWithTimesAndPoses) {
  auto c = config();
  c.poses = path("poses.txt");
  const auto r = pipeline::import_folder(c);
  EXPECT_EQ(r.scans, 3u);
  EXPECT_TRUE(r.has_poses);
  const auto seq = data::SemanticKittiSequence::open(path("root"), "05", data::default_semantickitti_class_map());
  ASSERT_EQ(seq.size(), 3u);
  EXPECT_EQ(seq.scan(0).xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(seq.scan(1).xyz, (std::vector<float>{7, 8, 9}));
  EXPECT_EQ(seq.scan(2).size(), 3u);
  EXPECT_EQ(seq.scan(2).intensity, (std::vector<float>{0, 0, 0}));
  EXPECT_EQ(seq.pose(2).translation().x(), 2.0);
  const auto start = data::read_day_start_time(seq.dir() + "/day.yaml");
  ASSERT_TRUE(start);
  EXPECT_EQ(*start, 1700000000.2);
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(seq.time(i) + *start, 1700000000.25 + 0.1 * i, 1e-6);
}

TEST_F(ImportFolder, WithoutPosesNoPosesFileIsWritten) {
  const auto r = pipeline::import_folder(config());
  EXPECT_FALSE(r.has_poses);
  EXPECT_TRUE(fs::exists(path("root/sequences/05/times.txt")));
  EXPECT_FALSE(fs::exists(path("root/sequences/05/poses.txt")));
  EXPECT_EQ(fs::file_size(path("root/sequences/05/velodyne/000002.bin")), 3u * 16u);
}

TEST_F(ImportFolder, BadTimesAndCountsNameTheFileAndLeaveNoDay) {
  std::ofstream(path("times.txt")) << "5.0\n4.0\n6.0\n";
  expect_data_error([&] { pipeline::import_folder(config()); }, path("times.txt"), "line 2: time goes backwards");
  std::ofstream(path("times.txt")) << "5.0\n6.0\n";
  expect_data_error([&] { pipeline::import_folder(config()); }, path("times.txt"), "has 2 times for 3 scans");
  std::ofstream(path("times.txt")) << "5.0\n6.0\n7.0\n";
  auto c = config();
  c.poses = path("poses.txt");
  std::ofstream(path("poses.txt")) << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  expect_data_error([&] { pipeline::import_folder(c); }, path("poses.txt"), "has 1 poses for 3 scans");
  // An empty scan (all NaN): refused naming it, after earlier scans were written.
  std::ofstream(path("scans/scan_10.bin"), std::ios::binary).write(reinterpret_cast<const char*>(std::vector<float>{}.data()), 0);
  expect_data_error([&] { pipeline::import_folder(config()); }, path("scans/scan_10.bin"), "empty scan");
  EXPECT_TRUE(no_day_left());
  expect_data_error([&] { data::list_scan_files(path("times.txt")); }, path("times.txt"), "scan folder does not exist");
  fs::create_directories(path("empty"));
  expect_data_error([&] { data::list_scan_files(path("empty")); }, path("empty"), "no scan files");
}

TEST_F(ImportFolder, DayWriterLeavesNothingWithoutCommitAndKeepsLabelsAllOrNone) {
  {
    data::DayWriter w(path("root"), "07");
    w.add(scan_of({1, 2, 3}));
    data::Scan labelled = scan_of({1, 2, 3});
    labelled.label = {kCar};
    expect_data_error([&] { w.add(labelled); }, "sequences/07", "scan 1 has labels but earlier scans have none");
  }
  EXPECT_TRUE(no_day_left());
  {
    data::DayWriter w(path("root"), "07");
    data::Scan s = scan_of({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15});
    s.label = {kBackground, kCar, kPedestrian, kCyclist, kIgnoreLabel};
    s.instance = {0, 3, 4, 5, 0};
    w.add(s);
    w.commit({{10.0}, {data::Pose::Identity()}, data::Pose::Identity(), ""});
  }
  const auto seq = data::SemanticKittiSequence::open(path("root"), "07", data::default_semantickitti_class_map());
  const data::Scan back = seq.scan(0);
  EXPECT_EQ(back.label, (std::vector<int32_t>{kBackground, kCar, kPedestrian, kCyclist, kIgnoreLabel}));
  EXPECT_EQ(back.instance, (std::vector<uint32_t>{0, 3, 4, 5, 0}));
  expect_data_error([&] { data::DayWriter(path("root"), "07"); }, "sequences/07", "day already exists");
}

}  // namespace
