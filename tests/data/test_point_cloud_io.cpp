// PCD and PLY (our readers, PCL's writers): round trips with and without labels, ASCII and
// binary, raw labels through a class map, NaN points, and bad files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "data/point_cloud_io.hpp"
#include "core/classes.hpp"
#include "common/data_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::data;

namespace {

using roctomap::testing::expect_data_error;

class PointCloudIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("roctomap_test_point_cloud_io_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-50.f, 50.f);
    for (int i = 0; i < 200; ++i) {
      scan.xyz.insert(scan.xyz.end(), {u(rng), u(rng), 0.01f * u(rng)});
      scan.label.push_back(i % 5 - 1);  // -1 (ignore) .. 3 (cyclist)
    }
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string path(const std::string& name) const { return (dir / name).string(); }


  fs::path dir;
  Scan scan;
};

}  // namespace

TEST_F(PointCloudIo, RoundTripWithLabels) {
  for (const char* ext : {".pcd", ".ply", ".PCD"})
    for (bool binary : {true, false}) {
      const std::string p = path(std::string("cloud_") + (binary ? "bin" : "ascii") + ext);
      write_point_cloud(p, scan, binary);
      const Scan back = read_point_cloud(p);
      // ASCII writes 9 significant digits, which round-trips float32 exactly.
      EXPECT_EQ(back.xyz, scan.xyz) << p;
      EXPECT_EQ(back.label, scan.label) << p;
      EXPECT_TRUE(back.intensity.empty()) << p;
    }
}

TEST_F(PointCloudIo, RoundTripWithoutLabels) {
  scan.label.clear();
  for (const char* ext : {".pcd", ".ply"})
    for (bool binary : {true, false}) {
      const std::string p = path(std::string("plain_") + (binary ? "bin" : "ascii") + ext);
      write_point_cloud(p, scan, binary);
      const Scan back = read_point_cloud(p);
      EXPECT_EQ(back.xyz, scan.xyz) << p;
      EXPECT_TRUE(back.label.empty()) << p;
    }
}

TEST_F(PointCloudIo, RawLabelsThroughClassMap) {
  // SemanticKITTI-style raw labels: semantic id | instance << 16.
  for (size_t i = 0; i < scan.size(); ++i) scan.label[i] = static_cast<int32_t>((i % 2 ? 10u : 70u) | uint32_t(i) << 16);
  const std::string p = path("raw.pcd");
  write_point_cloud(p, scan);
  expect_data_error([&] { read_point_cloud(p); }, p, "is not a class id");
  const ClassMap cm = default_semantickitti_class_map();
  PointCloudReadOptions opt;
  opt.raw_labels = &cm;
  const Scan back = read_point_cloud(p, opt);
  ASSERT_EQ(back.label.size(), scan.size());
  for (size_t i = 0; i < scan.size(); ++i) {
    EXPECT_EQ(back.label[i], i % 2 ? kCar : kBackground);
    EXPECT_EQ(back.instance[i], i);
  }
}

TEST_F(PointCloudIo, ReadsIntensity) {
  const std::string p = path("intensity.pcd");
  std::ofstream(p) << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
                      "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 0.5\n4 5 6 0.25\n";
  const Scan s = read_point_cloud(p);
  EXPECT_EQ(s.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(s.intensity, (std::vector<float>{0.5f, 0.25f}));
  EXPECT_TRUE(s.label.empty());
}

TEST_F(PointCloudIo, NanPoints) {
  const std::string p = path("nan.pcd");
  std::ofstream(p) << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                      "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3 1\nnan nan nan 0\n4 5 6 2\n";
  expect_data_error([&] { read_point_cloud(p); }, p, "point 1 has a NaN");
  PointCloudReadOptions opt;
  opt.drop_nan_points = true;
  const Scan s = read_point_cloud(p, opt);
  EXPECT_EQ(s.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(s.label, (std::vector<int32_t>{kCar, kPedestrian}));

  scan.xyz[4] = NAN;
  expect_data_error([&] { write_point_cloud(path("out.pcd"), scan); }, "out.pcd", "point 1 is NaN");
  EXPECT_FALSE(fs::exists(path("out.pcd")));
}

TEST_F(PointCloudIo, BadFiles) {
  expect_data_error([&] { read_point_cloud(path("missing.pcd")); }, "missing.pcd", "cannot open");
  expect_data_error([&] { read_point_cloud(path("cloud.xyz")); }, "cloud.xyz", "unknown point cloud extension");
  expect_data_error([&] { write_point_cloud(path("cloud.xyz"), scan); }, "cloud.xyz", "unknown point cloud extension");

  const std::string garbage_pcd = path("garbage.pcd"), garbage_ply = path("garbage.ply");
  std::ofstream(garbage_pcd) << "this is not a point cloud\n\x01\x02\x03";
  std::ofstream(garbage_ply) << "this is not a point cloud\n\x01\x02\x03";
  expect_data_error([&] { read_point_cloud(garbage_pcd); }, garbage_pcd, "corrupt");
  expect_data_error([&] { read_point_cloud(garbage_ply); }, garbage_ply, "corrupt");

  // Files that crash PCL 1.13's own PCD reader: empty, and a header with no DATA line.
  for (const char* name : {"empty.pcd", "empty.ply"}) {
    std::ofstream(path(name)).flush();
    expect_data_error([&] { read_point_cloud(path(name)); }, name, "corrupt");
  }
  std::ofstream(path("no_data.pcd")) << "VERSION 0.7\nFIELDS x y z\n";
  expect_data_error([&] { read_point_cloud(path("no_data.pcd")); }, "no_data.pcd", "no DATA line");
  std::ofstream(path("short.pcd")) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
                                      "HEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5\n";
  expect_data_error([&] { read_point_cloud(path("short.pcd")); }, "short.pcd", "corrupt");

  // Found by fuzz_point_cloud: PCL reads this header (HEIGHT 0, sizes and
  // types that disagree) with two points of data, and its conversion then
  // indexed out of bounds; the blob's geometry is checked first now.
  static const char kHeight0[] =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z label\nSIZE 5 4 4 4\nTYPE F F F \xd5\nCOUNT 1 1 1"
      "\0\0\0\xfd 2\nWIDTH 2\nHEIGHT 0\nVIEWPOINT 0 0 0 1 0 0 0\x02POINTS 2\nDATA ascii\n1 2 3 0\n4 5 6 1\n";
  std::ofstream(path("height0.pcd"), std::ios::binary) << std::string(kHeight0, sizeof kHeight0 - 1);
  EXPECT_THROW(read_point_cloud(path("height0.pcd")), roctomap::data::DataError);

  // A binary file cut in half.
  for (const char* name : {"cut.pcd", "cut.ply"}) {
    const std::string p = path(name);
    write_point_cloud(p, scan, true);
    fs::resize_file(p, fs::file_size(p) / 2);
    expect_data_error([&] { read_point_cloud(p); }, p, "corrupt");
  }

  // Labels that are not class ids.
  const std::string bad_label = path("bad_label.pcd");
  std::ofstream(bad_label) << "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                              "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 40\n";
  expect_data_error([&] { read_point_cloud(bad_label); }, bad_label, "label 40 of point 0 is not a class id");

  expect_data_error([&] { write_point_cloud(path("empty.ply"), Scan{}); }, "empty.ply", "empty point cloud");
}
