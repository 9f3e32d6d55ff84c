// Detector samples from a KITTI raw drive's tracklets: cars from the tracked
// boxes, background only inside the front camera's view, never a held-out
// frame, and a clear error for a drive without labels.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common/data_testing.hpp"
#include "core/classes.hpp"
#include "train/kitti_raw_samples.hpp"

using namespace roctomap;
namespace fs = std::filesystem;

namespace {

const fs::path kDay = fs::path(ROCTOMAP_SHARED_DATA_DIR) / "kitti_raw" / "2011_09_26";
const fs::path kDrive = kDay / "2011_09_26_drive_0001_sync";

#define SKIP_WITHOUT_DRIVE() \
  if (!fs::is_directory(kDrive)) GTEST_SKIP() << "no KITTI raw drive at " << kDrive << " (shared data not present)"

}  // namespace

// Scans 0, 5, ..., 45 of drive 0001: a residential street whose tracklets in
// those scans are cars (9 tracks), a tram (do-not-care) and a cyclist far off.
TEST(KittiRawSamples, CarsFromTrackletsBackgroundInTheCameraView) {
  SKIP_WITHOUT_DRIVE();
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::ClustersAndBoxes;
  KittiSampleStats st;
  const std::vector<ObjectSample> samples = kitti_raw_samples((kDrive / "").string(), cfg, 5, 1, &st);
  std::printf("10 scans: background %ld car %ld pedestrian %ld cyclist %ld\n", static_cast<long>(st.samples_per_class[0]),
              static_cast<long>(st.samples_per_class[1]), static_cast<long>(st.samples_per_class[2]),
              static_cast<long>(st.samples_per_class[3]));
  EXPECT_EQ(st.frames, 10);
  // Each of the 10 scans sees several of the tracked cars, as box points and
  // as clusters (measured: 76 car samples).
  EXPECT_GE(st.samples_per_class[kCar], 40);
  EXPECT_EQ(st.samples_per_class[kPedestrian], 0) << "the drive tracks no pedestrian";
  EXPECT_GE(st.samples_per_class[kBackground], 30);
  for (const ObjectSample& s : samples) {
    EXPECT_EQ(s.source, -1) << "raw drive samples are never a held-out frame";
    ASSERT_GE(s.points.size(), 30u);
    ASSERT_TRUE(std::isfinite(s.ground_z));
    if (s.label != kBackground) continue;
    // The camera looks forward (+x) with a 90-degree view: background
    // clusters lie in front, within the view's angle (the image's edge is
    // about 41 degrees off the axis; clusters straddling it are allowed).
    double x = 0, y = 0;
    for (size_t k = 0; k < s.points.size(); k += 3) x += s.points[k], y += s.points[k + 1];
    EXPECT_GT(x, 0.0);
    EXPECT_LT(std::abs(std::atan2(y, x)), 55.0 * M_PI / 180.0) << "background at " << x << ", " << y;
  }
  // Deterministic for a seed.
  const std::vector<ObjectSample> again = kitti_raw_samples(kDrive.string(), cfg, 5, 1);
  ASSERT_EQ(again.size(), samples.size());
  for (size_t i = 0; i < samples.size(); ++i) ASSERT_EQ(again[i].points, samples[i].points);
}

// Scoring a drive (eval detector --kitti-raw): the same clusters, each with
// its block of consecutive scans as its source, for the frame bootstrap.
TEST(KittiRawSamples, ScoredScansKeepTheirBlockOfScans) {
  SKIP_WITHOUT_DRIVE();
  const KittiSampleConfig cfg;  // clusters only, as scored
  const std::vector<ObjectSample> training = kitti_raw_samples(kDrive.string(), cfg, 5, 1);
  const std::vector<ObjectSample> scored = kitti_raw_samples(kDrive.string(), cfg, 5, 1, nullptr, 10);
  ASSERT_EQ(scored.size(), training.size());
  std::vector<int64_t> blocks;
  for (size_t i = 0; i < scored.size(); ++i) {
    EXPECT_EQ(scored[i].points, training[i].points);
    EXPECT_EQ(scored[i].label, training[i].label);
    EXPECT_EQ(training[i].source, -1);
    // Scans 0..49: blocks 0..4, in scan order.
    ASSERT_GE(scored[i].source, 0);
    ASSERT_LE(scored[i].source, 4);
    if (blocks.empty() || blocks.back() != scored[i].source) blocks.push_back(scored[i].source);
  }
  EXPECT_EQ(blocks, (std::vector<int64_t>{0, 1, 2, 3, 4}));
}

TEST(KittiRawSamples, DriveWithoutTrackletsIsAnError) {
  SKIP_WITHOUT_DRIVE();
  const fs::path tmp = fs::temp_directory_path() / ("roctomap_test_raw_samples_" + std::to_string(::getpid()));
  const fs::path drive = tmp / kDrive.filename();
  fs::create_directories(drive / "oxts" / "data");
  fs::create_directories(drive / "velodyne_points" / "data");
  for (const char* f : {"calib_imu_to_velo.txt", "calib_velo_to_cam.txt", "calib_cam_to_cam.txt"})
    fs::copy_file(kDay / f, tmp / f);
  fs::copy_file(kDrive / "velodyne_points" / "timestamps.txt", drive / "velodyne_points" / "timestamps.txt");
  fs::copy(kDrive / "oxts" / "data", drive / "oxts" / "data");  // the records of all 108 frames (the tracks need them)
  fs::copy_file(kDrive / "velodyne_points" / "data" / "0000000000.bin", drive / "velodyne_points" / "data" / "0000000000.bin");
  roctomap::testing::expect_data_error([&] { kitti_raw_samples(drive.string(), {}, 1, 1); }, "tracklet_labels.xml",
                                       "need the drive's tracklet labels");
  // With the labels but without the camera calibration: named.
  fs::copy_file(kDrive / "tracklet_labels.xml", drive / "tracklet_labels.xml");
  fs::remove(tmp / "calib_cam_to_cam.txt");
  EXPECT_THROW(kitti_raw_samples(drive.string(), {}, 1, 1), data::DataError);
  try {
    kitti_raw_samples(drive.string(), {}, 1, 1);
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("calib_cam_to_cam.txt"), std::string::npos) << e.what();
  }
  fs::remove_all(tmp);
}
