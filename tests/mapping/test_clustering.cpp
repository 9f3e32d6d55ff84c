// Adaptive clustering: the fast grid clustering against PCL's Euclidean
// cluster extraction (same partition), simulated objects that must each be
// one cluster, and the recall of the labelled objects of the real KITTI
// frames by the clusters of their non-ground points.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>

#include "data/hdl32.hpp"
#include "data/kitti_object.hpp"
#include "mapping/clustering.hpp"
#include "mapping/ground.hpp"
#include "core/classes.hpp"
#include "common/data_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::mapping;

namespace {

const std::string& kTraining = roctomap::testing::kKittiTraining;

// A partition as a sorted set of sorted index sets.
std::vector<std::vector<int32_t>> partition(const std::vector<Cluster>& clusters) {
  std::vector<std::vector<int32_t>> p;
  for (const Cluster& c : clusters) {
    std::vector<int32_t> s = c.indices;
    std::sort(s.begin(), s.end());
    p.push_back(std::move(s));
  }
  std::sort(p.begin(), p.end());
  return p;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Gaussian blobs of random size and spread plus uniform clutter, out to 70 m.
data::Scan random_cloud(uint32_t seed, int n_blobs, int n_clutter) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  data::Scan scan;
  for (int b = 0; b < n_blobs; ++b) {
    const Eigen::Vector3f c(60 * u(rng), 60 * u(rng), 2 * u(rng));
    std::normal_distribution<float> g(0.0f, 0.2f + 0.5f * (u(rng) + 1));
    const int n = 20 + static_cast<int>(200 * (u(rng) + 1));
    for (int k = 0; k < n; ++k) scan.xyz.insert(scan.xyz.end(), {c.x() + g(rng), c.y() + g(rng), c.z() + g(rng)});
  }
  for (int k = 0; k < n_clutter; ++k) scan.xyz.insert(scan.xyz.end(), {70 * u(rng), 70 * u(rng), 3 * u(rng)});
  return scan;
}

void expect_boxes_consistent(const data::Scan& scan, const std::vector<Cluster>& clusters) {
  for (const Cluster& c : clusters) {
    Eigen::Vector3f lo = scan.point(c.indices[0]), hi = lo, sum = Eigen::Vector3f::Zero();
    for (int32_t i : c.indices) {
      lo = lo.cwiseMin(scan.point(i));
      hi = hi.cwiseMax(scan.point(i));
      sum += scan.point(i);
    }
    EXPECT_EQ(c.min, lo);
    EXPECT_EQ(c.max, hi);
    EXPECT_LT((c.centroid - sum / float(c.indices.size())).norm(), 1e-3f);
  }
}

}  // namespace

TEST(Clustering, BandsAndTolerances) {
  const ClusterConfig config;
  EXPECT_NEAR(band_tolerance(config, 0), 0.1, 1e-6);
  EXPECT_NEAR(band_tolerance(config, 13), 1.4, 1e-6);
  data::Scan scan;
  scan.xyz = {1, 0, 0, 2, 0, 0, 2.01f, 0, 0, 0, 4.5f, 0, 0, 0, 39.9f, 69.9f, 0, 0, 70.1f, 0, 0};
  EXPECT_EQ(range_bands(scan, {}, config), (std::vector<int32_t>{0, 0, 1, 1, 13, 16, -1}));
  EXPECT_EQ(range_bands(scan, {1, 0, 0, 0, 0, 0, 0}, config)[0], -1);
  EXPECT_TRUE(cluster_scan(data::Scan{}, {}, config).empty());
  EXPECT_TRUE(cluster_reference(data::Scan{}, {}, config).empty());
  EXPECT_EQ(cluster_ids({}, 3), (std::vector<int32_t>{-1, -1, -1}));
}

TEST(Clustering, SamePartitionAsPclOnRandomClouds) {
  std::vector<ClusterConfig> configs(5);
  configs[1].min_cluster_size = 1;
  configs[2].min_cluster_size = 15;
  configs[2].max_cluster_size = 120;
  configs[2].base_tolerance = 0.3f;
  configs[2].tolerance_step = 0.05f;
  // The published per-band scheme (no merge across band boundaries).
  configs[3].merge_across_bands = false;
  configs[4] = configs[2];
  configs[4].merge_across_bands = false;
  for (uint32_t seed = 1; seed <= 4; ++seed)
    for (size_t c = 0; c < configs.size(); ++c) {
      const data::Scan scan = random_cloud(seed, 60, 4000);
      std::vector<uint8_t> skip(scan.size(), 0);
      if (seed % 2 == 0)
        for (size_t i = 0; i < skip.size(); i += 3) skip[i] = 1;
      const std::vector<Cluster> fast = cluster_scan(scan, skip, configs[c]);
      const std::vector<Cluster> ref = cluster_reference(scan, skip, configs[c]);
      EXPECT_FALSE(ref.empty());
      EXPECT_EQ(partition(fast), partition(ref)) << "seed " << seed << ", config " << c;
      expect_boxes_consistent(scan, fast);
      const std::vector<int32_t> ids = cluster_ids(fast, scan.size());
      for (size_t k = 0; k < fast.size(); ++k)
        for (int32_t i : fast[k].indices) {
          EXPECT_EQ(ids[i], static_cast<int32_t>(k));
          EXPECT_FALSE(skip[i]);
        }
    }
}

// Boxes of 0.6 x 0.6 x 1.2 m with surfaces sampled every 10 cm (below the
// smallest tolerance from 5 m on, 0.3 m), three per
// band from 5 to 40 m, each inside one band and farther than the band's
// tolerance from the others: each box is exactly one cluster.
TEST(Clustering, SimulatedObjectsAreOneClusterEach) {
  const ClusterConfig config;
  data::Scan scan;
  std::vector<int32_t> object;  // [n] truth
  float outer = 0.0f;
  int id = 0;
  for (size_t band = 0; band < 14; ++band) {
    const float inner = outer;
    outer += config.band_widths[band];
    if (inner < 5.0f) continue;
    const float r = 0.5f * (inner + outer);
    for (int k = 0; k < 3; ++k, ++id) {
      const float a = (0.3f * band + 0.5f * k) * 1.0f;  // radians apart: > 2.5 m at 5 m and beyond
      const Eigen::Vector3f c(r * std::cos(a), r * std::sin(a), 0.0f);
      const float h[3] = {0.3f, 0.3f, 0.6f};  // half sizes
      for (float x = -h[0]; x <= h[0] + 1e-4f; x += 0.1f)
        for (float y = -h[1]; y <= h[1] + 1e-4f; y += 0.1f)
          for (float z = -h[2]; z <= h[2] + 1e-4f; z += 0.1f) {
            const bool surface = std::abs(std::abs(x) - h[0]) < 1e-3f || std::abs(std::abs(y) - h[1]) < 1e-3f ||
                                 std::abs(std::abs(z) - h[2]) < 1e-3f;
            if (!surface) continue;
            scan.xyz.insert(scan.xyz.end(), {c.x() + x, c.y() + y, c.z() + z});
            object.push_back(id);
          }
    }
  }
  const std::vector<Cluster> clusters = cluster_scan(scan, {}, config);
  ASSERT_EQ(clusters.size(), static_cast<size_t>(id));
  std::vector<int> seen(id, 0);
  for (const Cluster& c : clusters) {
    for (int32_t i : c.indices) EXPECT_EQ(object[i], object[c.indices[0]]);
    ++seen[object[c.indices[0]]];
  }
  for (int o = 0; o < id; ++o) EXPECT_EQ(seen[o], 1) << "object " << o;
  EXPECT_EQ(partition(clusters), partition(cluster_reference(scan, {}, config)));
}

namespace {

// The surface of an axis-aligned box of half sizes h, sampled every 10 cm.
void add_box(data::Scan& scan, const Eigen::Vector3f& c, const Eigen::Vector3f& h) {
  for (float x = -h.x(); x <= h.x() + 1e-4f; x += 0.1f)
    for (float y = -h.y(); y <= h.y() + 1e-4f; y += 0.1f)
      for (float z = -h.z(); z <= h.z() + 1e-4f; z += 0.1f) {
        const bool surface = std::abs(std::abs(x) - h.x()) < 1e-3f || std::abs(std::abs(y) - h.y()) < 1e-3f ||
                             std::abs(std::abs(z) - h.z()) < 1e-3f;
        if (surface) scan.xyz.insert(scan.xyz.end(), {c.x() + x, c.y() + y, c.z() + z});
      }
}

}  // namespace

// A car-sized box across the 8 m band boundary (bands 5-8 m and 8-11 m,
// tolerances 0.3 and 0.4 m) is one cluster with the merge and two without;
// two boxes 0.5 m apart across the same boundary (more than the inner band's
// tolerance) stay two clusters with it.
TEST(Clustering, AnObjectAcrossABandBoundaryIsOneClusterWithTheMerge) {
  ClusterConfig merged;
  ClusterConfig per_band;
  per_band.merge_across_bands = false;
  data::Scan car;
  add_box(car, {8.0f, 0.0f, 0.0f}, {2.0f, 0.8f, 0.7f});
  const std::vector<Cluster> one = cluster_scan(car, {}, merged);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].indices.size(), car.size());
  const std::vector<Cluster> two = cluster_scan(car, {}, per_band);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].indices.size() + two[1].indices.size(), car.size());
  for (const Cluster& c : two) EXPECT_TRUE(c.max.x() <= 8.0f + 0.1f || c.min.x() >= 8.0f - 0.1f);
  EXPECT_EQ(partition(one), partition(cluster_reference(car, {}, merged)));
  EXPECT_EQ(partition(two), partition(cluster_reference(car, {}, per_band)));

  data::Scan pair;
  add_box(pair, {7.5f, 0.0f, 0.0f}, {0.3f, 0.3f, 0.6f});   // 7.2 .. 7.8 m
  add_box(pair, {8.6f, 0.0f, 0.0f}, {0.3f, 0.3f, 0.6f});   // 8.3 .. 8.9 m: 0.5 m behind
  EXPECT_EQ(cluster_scan(pair, {}, merged).size(), 2u);
  // Closer than the inner tolerance (0.2 m < 0.3 m): joined.
  data::Scan touching;
  add_box(touching, {7.5f, 0.0f, 0.0f}, {0.3f, 0.3f, 0.6f});   // .. 7.8 m
  add_box(touching, {8.3f, 0.0f, 0.0f}, {0.3f, 0.3f, 0.6f});   // 8.0 .. 8.6 m
  EXPECT_EQ(cluster_scan(touching, {}, merged).size(), 1u);
  EXPECT_EQ(cluster_scan(touching, {}, per_band).size(), 2u);
}

// A full HDL-64E frame (ground removed) and its HDL-32E conversion: the
// same partition as PCL, and the time of each.
TEST(Clustering, SamePartitionAsPclOnKitti) {
  SKIP_WITHOUT_KITTI();
  const data::KittiObjectFrame frame = data::read_kitti_object_frame(kTraining, 0);
  const data::Scan hdl32 = data::convert_to_hdl32(frame.scan);
  for (const data::Scan* scan : {&frame.scan, &hdl32}) {
    auto t0 = std::chrono::steady_clock::now();
    const std::vector<uint8_t> ground = ground_mask(*scan);
    const double ground_ms = ms_since(t0);
    double fast_ms = 1e30;
    std::vector<Cluster> fast;
    for (int rep = 0; rep < 3; ++rep) {
      t0 = std::chrono::steady_clock::now();
      fast = cluster_scan(*scan, ground, {});
      fast_ms = std::min(fast_ms, ms_since(t0));
    }
    t0 = std::chrono::steady_clock::now();
    const std::vector<Cluster> ref = cluster_reference(*scan, ground, {});
    const double ref_ms = ms_since(t0);
    ClusterConfig per_band;
    per_band.merge_across_bands = false;
    const std::vector<Cluster> banded = cluster_scan(*scan, ground, per_band);
    std::printf("%s: %zu points, ground %.1f ms; cluster_scan %.1f ms, cluster_reference (PCL) %.1f ms; %zu clusters "
                "(%zu band by band)\n",
                scan == &hdl32 ? "HDL-32E" : "HDL-64E", scan->size(), ground_ms, fast_ms, ref_ms, fast.size(),
                banded.size());
    EXPECT_EQ(partition(fast), partition(ref));
    EXPECT_EQ(partition(banded), partition(cluster_reference(*scan, ground, per_band)));
    EXPECT_LT(fast.size(), banded.size());
    expect_boxes_consistent(*scan, fast);
  }
}

namespace {

struct ClassStats {
  int objects = 0, recalled = 0, merged = 0;
};

// Recall and merges of the labelled Car, Pedestrian and Cyclist objects in
// the camera view. An object's points are the non-ground points in its box;
// it counts with at least `min_points[class]` of them. It is recalled when
// one cluster holds >= 50% of them, merged when the cluster holding most of
// them also holds >= 10 points of another labelled box.
std::map<int, ClassStats> kitti_recall(bool to_hdl32, const std::map<int, int>& min_points) {
  std::map<int, ClassStats> stats;
  for (int index : data::list_kitti_object_frames(kTraining)) {
    data::KittiObjectFrame frame = data::read_kitti_object_frame(kTraining, index);
    if (to_hdl32) frame.scan = data::convert_to_hdl32(frame.scan);
    const data::Scan& scan = frame.scan;
    const std::vector<uint8_t> ground = ground_mask(scan);
    const std::vector<int32_t> ids = cluster_ids(cluster_scan(scan, ground, {}), scan.size());
    std::vector<std::vector<int32_t>> box_points(frame.boxes.size());
    for (size_t b = 0; b < frame.boxes.size(); ++b)
      if (data::has_3d_box(frame.labels[b]))
        for (int32_t i : data::points_in_box(scan, frame.boxes[b]))
          if (!ground[i]) box_points[b].push_back(i);
    for (size_t b = 0; b < frame.boxes.size(); ++b) {
      const int cls = frame.box_class[b];
      if (!min_points.count(cls) || static_cast<int>(box_points[b].size()) < min_points.at(cls)) continue;
      if (!data::in_camera_view(frame.calib, frame.boxes[b].center.cast<float>())) continue;
      std::map<int32_t, int> count;
      for (int32_t i : box_points[b])
        if (ids[i] >= 0) ++count[ids[i]];
      int32_t best = -1;
      int best_n = 0;
      for (const auto& [c, n] : count)
        if (n > best_n) best = c, best_n = n;
      ClassStats& s = stats[cls];
      ++s.objects;
      if (2 * best_n >= static_cast<int>(box_points[b].size())) ++s.recalled;
      bool merged = false;
      for (size_t o = 0; o < frame.boxes.size() && best >= 0 && !merged; ++o) {
        if (o == b) continue;
        int shared = 0;
        for (int32_t i : box_points[o]) shared += ids[i] == best ? 1 : 0;
        merged = shared >= 10;
      }
      if (merged) ++s.merged;
    }
  }
  return stats;
}

void print_stats(const char* sensor, const std::map<int, ClassStats>& stats) {
  for (const auto& [cls, s] : stats)
    std::printf("%s %-10s: %2d objects, recall %.3f, merge rate %.3f\n", sensor, class_names()[cls].c_str(),
                s.objects, double(s.recalled) / s.objects, double(s.merged) / s.objects);
}

}  // namespace

TEST(Clustering, KittiObjectRecall) {
  SKIP_WITHOUT_KITTI();
  const std::map<int, int> min_points{{kCar, 50}, {kPedestrian, 20}, {kCyclist, 20}};
  const auto hdl64 = kitti_recall(false, min_points);
  print_stats("HDL-64E", hdl64);
  const auto hdl32 = kitti_recall(true, {{kCar, 50}, {kPedestrian, 10}, {kCyclist, 10}});
  print_stats("HDL-32E", hdl32);
  // Measured: HDL-64E cars 23/23 recalled (merge 0), pedestrians 14/14
  // (merge 2/14: people walking side by side), cyclists 2/2; HDL-32E cars
  // 16/17, pedestrians 13/13, cyclists 1/1. The floors allow two more misses
  // or merges per class than measured.
  auto rate = [](const std::map<int, ClassStats>& s, int cls, int ClassStats::*field) {
    return s.count(cls) ? double(s.at(cls).*field) / s.at(cls).objects : -1.0;
  };
  ASSERT_TRUE(hdl64.count(kCar) && hdl64.count(kPedestrian) && hdl32.count(kCar));
  EXPECT_GE(rate(hdl64, kCar, &ClassStats::recalled), 0.9);
  EXPECT_LE(rate(hdl64, kCar, &ClassStats::merged), 0.1);
  EXPECT_GE(rate(hdl64, kPedestrian, &ClassStats::recalled), 0.85);
  EXPECT_LE(rate(hdl64, kPedestrian, &ClassStats::merged), 0.3);
  EXPECT_GE(rate(hdl32, kCar, &ClassStats::recalled), 0.8);
}
