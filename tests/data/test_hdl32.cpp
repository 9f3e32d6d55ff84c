// HDL-64E -> HDL-32E conversion: the beam table against the datasheet, ring
// assignment against hand-computed elevations, a synthetic scan made at the
// HDL-32E's elevations kept whole, and the ring histogram of the real KITTI
// scans (which beams receive points, how many points survive).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "data/hdl32.hpp"
#include "data/kitti_object.hpp"
#include "data/velodyne_bin.hpp"
#include "common/data_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap::data;

namespace {

const std::string& kTraining = roctomap::testing::kKittiTraining;

// A point at `range` metres, azimuth `az` and elevation `elev` (degrees).
Eigen::Vector3f polar(double range, double az_deg, double elev_deg) {
  const double a = az_deg * std::numbers::pi / 180, e = elev_deg * std::numbers::pi / 180;
  return Eigen::Vector3d(range * std::cos(e) * std::cos(a), range * std::cos(e) * std::sin(a), range * std::sin(e))
      .cast<float>();
}

void push(Scan& s, const Eigen::Vector3f& p) { s.xyz.insert(s.xyz.end(), {p.x(), p.y(), p.z()}); }

TEST(Hdl32, ElevationTableMatchesTheDatasheet) {
  const std::vector<double> e = hdl32_elevations_deg();
  ASSERT_EQ(e.size(), 32u);
  EXPECT_NEAR(e.front(), -30.67, 0.005);
  EXPECT_NEAR(e.back(), 10.67, 0.005);
  // Datasheet values, rounded to 0.01 degree.
  const double sheet[] = {-30.67, -29.33, -28.00, -26.67, -25.33, -24.00, -22.67, -21.33, -20.00, -18.67, -17.33,
                          -16.00, -14.67, -13.33, -12.00, -10.67, -9.33,  -8.00,  -6.67,  -5.33,  -4.00,  -2.67,
                          -1.33,  0.00,   1.33,   2.67,   4.00,   5.33,   6.67,   8.00,   9.33,   10.67};
  for (int k = 0; k < 32; ++k) EXPECT_NEAR(e[k], sheet[k], 0.005) << "beam " << k;
  int in_64e = 0;
  for (double v : e) in_64e += v >= -24.9 && v <= 2.0;
  EXPECT_EQ(in_64e, 20) << "HDL-32E beams inside the HDL-64E's -24.9..+2 degrees";
}

TEST(Hdl32, RingOfByHand) {
  const std::vector<double> e = hdl32_elevations_deg();
  EXPECT_NEAR(elevation_deg(Eigen::Vector3f(1, 0, 1)), 45.0, 1e-5);
  EXPECT_NEAR(elevation_deg(Eigen::Vector3f(0, -3, -3 * std::sqrt(3.0f))), -60.0, 1e-4);
  EXPECT_EQ(ring_of(polar(20, 0, -10.67 + 0.1), e, 0.2), 15);
  EXPECT_EQ(ring_of(polar(20, 130, -10.67 - 0.19), e, 0.2), 15);
  EXPECT_EQ(ring_of(polar(20, 0, -10.67 + 0.3), e, 0.2), -1);     // between beams
  EXPECT_EQ(ring_of(polar(20, 0, -10.67 + 0.3), e, 0.7), 15);     // wider tolerance
  EXPECT_EQ(ring_of(polar(20, 0, -10.67 + 0.7), e, 0.7), 16);     // nearer to -9.33
  EXPECT_EQ(ring_of(polar(20, 0, -40.0), e, 0.2), -1);            // below the lowest beam
  EXPECT_EQ(ring_of(polar(20, 0, -30.67 - 0.1), e, 0.2), 0);
  EXPECT_EQ(ring_of(polar(20, 0, 10.67 + 0.1), e, 0.2), 31);
  EXPECT_EQ(ring_of(polar(20, 0, 30.0), e, 0.2), -1);
  EXPECT_EQ(ring_of(Eigen::Vector3f(0, 0, 0), e, 0.2), 23);  // atan2(0, 0) = 0: the horizontal beam
}

TEST(Hdl32, SyntheticHdl32ScanIsKeptWhole) {
  const std::vector<double> e = hdl32_elevations_deg();
  // Every beam, 90 azimuths, ranges 3..60 m; labels, instances and intensity
  // to follow the points.
  Scan s;
  std::vector<int> beam;
  for (int k = 0; k < 32; ++k)
    for (int a = 0; a < 90; ++a) {
      push(s, polar(3.0 + 0.65 * a, 4.0 * a - 180.0, e[k]));
      beam.push_back(k);
      s.intensity.push_back(0.01f * k);
      s.label.push_back(k % 4);
      s.instance.push_back(static_cast<uint32_t>(1000 * k + a));
    }
  // Points between the beams, dropped.
  for (int k = 0; k + 1 < 32; ++k) {
    push(s, polar(15.0, 10.0 * k, 0.5 * (e[k] + e[k + 1])));
    beam.push_back(-1);
    s.intensity.push_back(-1.0f);
    s.label.push_back(-1);
    s.instance.push_back(0);
  }
  s.index = 42;
  s.time = 4.2;

  // The HDL-64E sees only beams 5 (-24.00) .. 24 (+1.33).
  std::vector<int32_t> kept;
  std::vector<int> rings;
  const Scan out = convert_to_hdl32(s, {}, &kept, &rings);
  ASSERT_EQ(out.size(), 20u * 90u);
  ASSERT_EQ(kept.size(), out.size());
  ASSERT_EQ(rings.size(), out.size());
  EXPECT_EQ(out.index, 42);
  EXPECT_EQ(out.time, 4.2);
  for (size_t j = 0; j < out.size(); ++j) {
    const int32_t i = kept[j];
    EXPECT_EQ(rings[j], beam[i]);
    EXPECT_GE(rings[j], 5);
    EXPECT_LE(rings[j], 24);
    EXPECT_EQ(out.point(j), s.point(i));
    EXPECT_EQ(out.intensity[j], s.intensity[i]);
    EXPECT_EQ(out.label[j], s.label[i]);
    EXPECT_EQ(out.instance[j], s.instance[i]);
    if (j > 0) {
      EXPECT_LT(kept[j - 1], i) << "original order";
    }
  }

  // With the source's field of view opened to every beam, every beam point
  // stays and every point between beams goes.
  Hdl32Config all;
  all.source_min_elevation_deg = -90;
  all.source_max_elevation_deg = 90;
  const Scan whole = convert_to_hdl32(s, all, &kept, &rings);
  ASSERT_EQ(whole.size(), 32u * 90u);
  for (size_t j = 0; j < whole.size(); ++j) EXPECT_EQ(rings[j], beam[kept[j]]);
}

TEST(Hdl32, SensorHeightOffsetMovesTheOrigin) {
  const std::vector<double> e = hdl32_elevations_deg();
  Hdl32Config c;
  c.sensor_height_offset = 0.5;
  Scan s;
  push(s, polar(10, 30, e[10]) + Eigen::Vector3f(0, 0, 0.5f));  // beam 10 from 0.5 m up
  push(s, polar(30, 30, e[10]));  // beam 10 from the scan origin: -18.24 degrees from 0.5 m up
  std::vector<int> rings;
  const Scan out = convert_to_hdl32(s, c, nullptr, &rings);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(rings[0], 10);
  EXPECT_EQ(out.point(0), s.point(0)) << "points stay in the scan frame";
}

// A tilted virtual sensor: each beam's elevation moves by the offset, so a
// point on beam 10 is dropped by a 0.5-degree tilt and a point 0.5 degrees
// above beam 10 is kept on it.
TEST(Hdl32, ElevationOffsetTiltsTheBeams) {
  const std::vector<double> e = hdl32_elevations_deg();
  Scan s;
  push(s, polar(10, 30, e[10]));
  push(s, polar(10, 60, e[10] + 0.5));
  push(s, polar(10, 90, e[12] + 0.5));
  Hdl32Config c;
  std::vector<int32_t> kept;
  std::vector<int> rings;
  convert_to_hdl32(s, c, &kept, &rings);
  EXPECT_EQ(kept, std::vector<int32_t>{0});
  c.elevation_offset_deg = 0.5;
  convert_to_hdl32(s, c, &kept, &rings);
  EXPECT_EQ(kept, (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(rings, (std::vector<int>{10, 12}));
  c.elevation_offset_deg = -0.5;
  convert_to_hdl32(s, c, &kept, &rings);
  EXPECT_TRUE(kept.empty());
}

TEST(Hdl32, EmptyScan) {
  std::vector<int32_t> kept{1, 2};
  EXPECT_EQ(convert_to_hdl32(Scan{}, {}, &kept).size(), 0u);
  EXPECT_TRUE(kept.empty());
}

TEST(Hdl32, RealKittiScans) {
  if (!fs::is_directory(kTraining)) GTEST_SKIP() << "shared KITTI samples not found at " << kTraining;
  const std::vector<double> e = hdl32_elevations_deg();
  const Hdl32Config config;
  std::vector<size_t> hist(32, 0);
  size_t total = 0, kept_total = 0;
  std::printf("frame   HDL-64E   HDL-32E   kept\n");
  for (int index : list_kitti_object_frames(kTraining)) {
    const Scan scan = read_velodyne_bin(kTraining + "/velodyne/" + kitti_frame_name(index) + ".bin");
    std::vector<int32_t> kept;
    std::vector<int> rings;
    const Scan out = convert_to_hdl32(scan, config, &kept, &rings);
    ASSERT_EQ(out.intensity.size(), out.size());
    const double frac = static_cast<double>(out.size()) / scan.size();
    std::printf("%6d %9zu %9zu  %.3f\n", index, scan.size(), out.size(), frac);
    // 20 beams with 0.4-degree windows cover 8 of the HDL-64E's 26.9
    // degrees: 0.30 of the points if they were spread evenly in elevation.
    // Measured 0.26-0.30 per frame (the lowest beam, -24.00, falls below
    // the lowest HDL-64E ring as seen from the origin and gets almost none).
    EXPECT_GT(frac, 0.24) << "frame " << index;
    EXPECT_LT(frac, 0.34) << "frame " << index;
    total += scan.size();
    kept_total += out.size();
    for (size_t j = 0; j < out.size(); ++j) {
      const int r = rings[j];
      ASSERT_TRUE(r >= 0 && r < 32);
      ++hist[r];
      EXPECT_TRUE(e[r] >= -24.9 && e[r] <= 2.0) << "beam " << r << " is outside the HDL-64E's coverage";
      const double el = elevation_deg(scan.point(kept[j]));
      if (std::abs(el - e[r]) > config.tolerance_deg + 1e-9) ADD_FAILURE() << "point " << kept[j] << " elevation " << el;
    }
  }
  std::printf("HDL-32E ring histogram over %zu scans (%zu of %zu points, %.3f):\n",
              list_kitti_object_frames(kTraining).size(), kept_total, total, double(kept_total) / total);
  int used = 0;
  for (int k = 0; k < 32; ++k) {
    if (hist[k] == 0) continue;
    ++used;
    std::printf("  beam %2d %7.2f deg %7zu\n", k, e[k], hist[k]);
  }
  EXPECT_LE(used, 20);
  // Beams 6 (-22.67) .. 24 (+1.33) each receive at least a thousand points.
  for (int k = 6; k <= 24; ++k) EXPECT_GE(hist[k], 1000u) << "beam " << k;
  const double frac = static_cast<double>(kept_total) / total;
  EXPECT_GT(frac, 0.26);
  EXPECT_LT(frac, 0.32);
}

}  // namespace
