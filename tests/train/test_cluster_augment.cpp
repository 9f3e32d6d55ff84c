// Lidar-like augmentation of a training cluster: centred output, the
// rotation is about z only and keeps distances, scaling within its range,
// dropout and occlusion never leave fewer than min_points, occlusion removes
// one contiguous azimuth wedge as seen from the sensor, and nothing changes
// but centring without augmentation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "train/cluster_augment.hpp"
#include "train/synthetic_objects.hpp"

using namespace roctomap;

namespace {

// A 4 x 2 x 1.5 m box surface 10 m ahead: a grid of 200 points on the side
// facing the sensor (x = 8) and 100 on the top.
std::vector<float> box_cluster() {
  std::vector<float> p;
  for (int i = 0; i < 20; ++i)
    for (int k = 0; k < 10; ++k) p.insert(p.end(), {8.0f, -1.0f + 0.1f * i, 0.15f * k});
  for (int i = 0; i < 10; ++i)
    for (int k = 0; k < 10; ++k) p.insert(p.end(), {8.0f + 0.4f * i, -1.0f + 0.2f * k, 1.5f});
  return p;
}

std::array<double, 3> centroid(const std::vector<float>& p) {
  std::array<double, 3> c{0, 0, 0};
  for (size_t i = 0; i < p.size(); ++i) c[i % 3] += p[i];
  for (double& v : c) v /= static_cast<double>(p.size() / 3);
  return c;
}

double radius(const std::vector<float>& p, size_t i) {
  return std::sqrt(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1]);
}

}  // namespace

TEST(ClusterAugment, OffOnlyCentres) {
  const auto in = box_cluster();
  std::vector<float> want = in, out;
  centre_points(want);
  nn::Rng rng(1);
  augment_cluster(in, no_augmentation(), rng, out);
  EXPECT_EQ(out, want);
}

TEST(ClusterAugment, YawKeepsHeightAndHorizontalRadius) {
  const auto in = box_cluster();
  std::vector<float> centred = in, out;
  centre_points(centred);
  ClusterAugmentConfig cfg = no_augmentation();
  cfg.yaw = true;
  nn::Rng rng(2);
  augment_cluster(in, cfg, rng, out);
  ASSERT_EQ(out.size(), centred.size());
  bool moved = false;
  for (size_t i = 0; i < out.size() / 3; ++i) {
    EXPECT_NEAR(out[3 * i + 2], centred[3 * i + 2], 1e-5);
    EXPECT_NEAR(radius(out, i), radius(centred, i), 1e-4);
    moved |= std::abs(out[3 * i] - centred[3 * i]) > 1e-3f;
  }
  EXPECT_TRUE(moved);
}

// With a ground level, z is measured from it (x, y still centred), and the
// scaling keeps the object on the ground: its lowest point scales about z = 0.
TEST(ClusterAugment, HeightIsMeasuredFromTheGround) {
  const auto in = box_cluster();
  const float ground_z = -1.9f;
  std::vector<float> centred = in, framed = in, out;
  centre_points(centred);
  centre_points(framed, ground_z);
  const auto mean = centroid(in);
  for (size_t i = 0; i < in.size() / 3; ++i) {
    EXPECT_EQ(framed[3 * i], centred[3 * i]);
    EXPECT_EQ(framed[3 * i + 1], centred[3 * i + 1]);
    EXPECT_FLOAT_EQ(framed[3 * i + 2], in[3 * i + 2] - ground_z);
  }
  EXPECT_GT(std::abs(mean[2] - ground_z), 0.5) << "the test can tell the two frames apart";
  nn::Rng rng(3);
  augment_cluster(in, no_augmentation(), rng, out, ground_z);
  EXPECT_EQ(out, framed);
  ClusterAugmentConfig cfg = no_augmentation();
  cfg.scale_min = cfg.scale_max = 1.1f;
  augment_cluster(in, cfg, rng, out, ground_z);
  for (size_t i = 0; i < in.size() / 3; ++i) EXPECT_NEAR(out[3 * i + 2], 1.1f * framed[3 * i + 2], 1e-5f);
  // NaN: the former frame, every coordinate centred.
  augment_cluster(in, no_augmentation(), rng, out, std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(out, centred);
}

// The mirror image: y negated about the centroid, x and z kept; at 0.5 both
// the image and the original come out.
TEST(ClusterAugment, MirrorNegatesYAboutTheCentroid) {
  const auto in = box_cluster();
  std::vector<float> centred = in, out;
  centre_points(centred);
  ClusterAugmentConfig cfg = no_augmentation();
  cfg.mirror_prob = 1.0f;
  nn::Rng rng(5);
  augment_cluster(in, cfg, rng, out);
  ASSERT_EQ(out.size(), centred.size());
  bool changed = false;
  for (size_t i = 0; i < out.size() / 3; ++i) {
    EXPECT_EQ(out[3 * i], centred[3 * i]);
    EXPECT_EQ(out[3 * i + 1], -centred[3 * i + 1]);
    EXPECT_EQ(out[3 * i + 2], centred[3 * i + 2]);
    changed |= std::abs(centred[3 * i + 1]) > 1e-3f;
  }
  EXPECT_TRUE(changed);
  cfg.mirror_prob = 0.5f;
  int mirrored = 0;
  for (int k = 0; k < 200; ++k) {
    augment_cluster(in, cfg, rng, out);
    mirrored += out == centred ? 0 : 1;
  }
  EXPECT_GT(mirrored, 70);
  EXPECT_LT(mirrored, 130);
}

TEST(ClusterAugment, ScalingWithinItsRange) {
  const auto in = box_cluster();
  std::vector<float> centred = in, out;
  centre_points(centred);
  ClusterAugmentConfig cfg = no_augmentation();
  cfg.scale_min = 0.8f, cfg.scale_max = 1.2f;
  nn::Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    augment_cluster(in, cfg, rng, out);
    const float s = out[0] / centred[0];
    EXPECT_GE(s, 0.8f - 1e-5f);
    EXPECT_LE(s, 1.2f + 1e-5f);
    for (size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out[i], s * centred[i], 1e-4);
  }
}

TEST(ClusterAugment, CentredEvenAfterDropoutAndOcclusion) {
  const auto in = box_cluster();
  std::vector<float> out;
  ClusterAugmentConfig cfg;  // everything on
  cfg.occlusion_prob = 1.0f;
  cfg.jitter_sigma = 0.0f;
  nn::Rng rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    augment_cluster(in, cfg, rng, out);
    ASSERT_GE(out.size() / 3, static_cast<size_t>(cfg.min_points));
    EXPECT_LT(out.size(), in.size());
    for (double c : centroid(out)) EXPECT_NEAR(c, 0.0, 1e-4);
  }
}

TEST(ClusterAugment, OcclusionCutsOneAzimuthWedge) {
  const auto in = box_cluster();
  std::vector<float> out;
  ClusterAugmentConfig cfg = no_augmentation();
  cfg.occlusion_prob = 1.0f;
  cfg.occlusion_max = 0.5f;
  nn::Rng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    augment_cluster(in, cfg, rng, out);
    const size_t n = in.size() / 3, m = out.size() / 3;
    ASSERT_LT(m, n);
    std::vector<double> azimuth(n);
    for (size_t i = 0; i < n; ++i) azimuth[i] = std::atan2(in[3 * i + 1], in[3 * i]);
    // The output is the kept input points in order, shifted by their
    // centroid: find the shift from the first output point by trying every
    // input point (the grid's points are distinct).
    size_t kept_first = n;
    for (size_t i = 0; i < n && kept_first == n; ++i) {
      const double dx = in[3 * i] - out[0], dy = in[3 * i + 1] - out[1], dz = in[3 * i + 2] - out[2];
      size_t j = 0;
      for (size_t k = 0; k < n && j < m; ++k) {
        if (std::abs(in[3 * k] - out[3 * j] - dx) < 1e-4 && std::abs(in[3 * k + 1] - out[3 * j + 1] - dy) < 1e-4 &&
            std::abs(in[3 * k + 2] - out[3 * j + 2] - dz) < 1e-4)
          ++j;
      }
      if (j == m) kept_first = i;
    }
    ASSERT_LT(kept_first, n) << "output is not an ordered subset of the shifted input";
    const double dx = in[3 * kept_first] - out[0], dy = in[3 * kept_first + 1] - out[1],
                 dz = in[3 * kept_first + 2] - out[2];
    std::vector<bool> kept(n, false);
    for (size_t k = 0, j = 0; k < n && j < m; ++k)
      if (std::abs(in[3 * k] - out[3 * j] - dx) < 1e-4 && std::abs(in[3 * k + 1] - out[3 * j + 1] - dy) < 1e-4 &&
          std::abs(in[3 * k + 2] - out[3 * j + 2] - dz) < 1e-4)
        kept[k] = true, ++j;
    // The removed points' azimuths form an interval that holds no kept point.
    double lo = 1e9, hi = -1e9;
    for (size_t i = 0; i < n; ++i)
      if (!kept[i]) lo = std::min(lo, azimuth[i]), hi = std::max(hi, azimuth[i]);
    for (size_t i = 0; i < n; ++i)
      if (kept[i]) {
        EXPECT_FALSE(azimuth[i] > lo && azimuth[i] < hi) << "kept point inside the cut wedge";
      }
    const double span = *std::max_element(azimuth.begin(), azimuth.end()) -
                        *std::min_element(azimuth.begin(), azimuth.end());
    EXPECT_LE(hi - lo, 0.5 * span + 1e-6);
  }
}

TEST(ClusterAugment, NeverBelowMinPoints) {
  std::vector<float> tiny;
  for (int i = 0; i < 10; ++i) tiny.insert(tiny.end(), {10.0f, 0.05f * i, 0.0f});
  ClusterAugmentConfig cfg;
  cfg.dropout_max = 0.99f;
  cfg.occlusion_prob = 1.0f;
  cfg.min_points = 8;
  nn::Rng rng(6);
  std::vector<float> out;
  for (int trial = 0; trial < 100; ++trial) {
    augment_cluster(tiny, cfg, rng, out);
    EXPECT_GE(out.size() / 3, 8u);
  }
}

// The input cap: at most max_points of the cluster's own points, a fresh
// subset on every draw (over the draws every point is used), and a cluster
// within the cap keeps every point. The points stand on a vertical line,
// each at its own height, and z is measured from the ground (0), so each
// output point's z names the input point it is.
TEST(ClusterAugment, InputCapDrawsAFreshSubsetOfTheClustersPoints) {
  std::vector<float> in;
  for (int i = 0; i < 300; ++i) in.insert(in.end(), {10.0f, 2.0f, 0.01f * static_cast<float>(i)});
  ClusterAugmentConfig cfg = no_augmentation();
  cfg.max_points = 64;
  nn::Rng rng(7);
  std::vector<float> out, first;
  std::vector<int> times_used(300, 0);
  for (int draw = 0; draw < 100; ++draw) {
    augment_cluster(in, cfg, rng, out, 0.0f);
    ASSERT_EQ(out.size(), 3u * 64);
    std::vector<bool> in_draw(300, false);
    for (size_t k = 0; k < out.size(); k += 3) {
      const int index = static_cast<int>(std::lround(out[k + 2] / 0.01f));
      ASSERT_TRUE(index >= 0 && index < 300) << out[k + 2];
      EXPECT_NEAR(out[k + 2], 0.01f * index, 1e-5f) << "a point of the input";
      EXPECT_FALSE(in_draw[index]) << "point " << index << " drawn twice";
      in_draw[index] = true;
      ++times_used[index];
    }
    if (draw == 0) first = out;
  }
  EXPECT_NE(out, first) << "each draw takes another subset";
  // 100 draws of 64 in 300: each point is expected about 21 times.
  for (int i = 0; i < 300; ++i) EXPECT_GT(times_used[i], 0) << "point " << i << " never drawn";
  // Within the cap: every point, only centred.
  cfg.max_points = 300;
  augment_cluster(in, cfg, rng, out, 0.0f);
  std::vector<float> want = in;
  centre_points(want, 0.0f);
  EXPECT_EQ(out, want);
}
