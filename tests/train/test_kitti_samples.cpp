// Training samples from the real KITTI object frames: objects from the label
// boxes after the HDL-32E conversion, background only from clusters that lie
// in the camera's view and touch no labelled object.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>

#include "common/data_testing.hpp"
#include "nn/rng.hpp"
#include "data/kitti_object.hpp"
#include "core/classes.hpp"
#include "train/kitti_samples.hpp"

using namespace roctomap;

TEST(KittiSamples, ObjectsFromBoxesBackgroundFromCleanClusters) {
  SKIP_WITHOUT_KITTI();
  KittiSampleStats st;
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::Boxes;
  const std::vector<ObjectSample> samples = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0, &st);
  std::printf("frames %d: background %ld car %ld pedestrian %ld cyclist %ld (skipped clusters %ld)\n", st.frames,
              static_cast<long>(st.samples_per_class[0]), static_cast<long>(st.samples_per_class[1]),
              static_cast<long>(st.samples_per_class[2]), static_cast<long>(st.samples_per_class[3]),
              static_cast<long>(st.skipped_clusters));
  EXPECT_EQ(st.frames, 30);
  // 81 Car, 20 Pedestrian, 9 Cyclist boxes; after the HDL-32E conversion the
  // far or occluded ones keep fewer than 10 points (measured: 58, 18, 6).
  EXPECT_GE(st.samples_per_class[kCar], 40);
  EXPECT_LE(st.samples_per_class[kCar], 81);
  EXPECT_GE(st.samples_per_class[kPedestrian], 12);
  EXPECT_LE(st.samples_per_class[kPedestrian], 20);
  EXPECT_GE(st.samples_per_class[kCyclist], 3);
  EXPECT_LE(st.samples_per_class[kCyclist], 9);
  // Background clusters in the camera's view: walls, poles, vegetation.
  EXPECT_GE(st.samples_per_class[kBackground], 30);
  EXPECT_GT(st.skipped_clusters, 0) << "clusters touching objects or outside the view must be left out";
  const std::vector<int> frames = data::list_kitti_object_frames(roctomap::testing::kKittiTraining);
  for (const ObjectSample& s : samples) {
    // Each sample names the frame it was cut from (the frame-level validation split).
    EXPECT_TRUE(std::find(frames.begin(), frames.end(), s.source) != frames.end()) << s.source;
    EXPECT_GE(s.points.size() / 3, 10u);
    EXPECT_LE(s.points.size() / 3, 512u);
  }
}

// The run-time view: the detector's clusters, each labelled by the majority
// of its points. Every object cluster lies mostly inside a box of its class,
// there are no more object clusters than boxes can explain by splitting, and
// the clusters-and-boxes set is the union of the two sets.
TEST(KittiSamples, ClustersLabelledByMajority) {
  SKIP_WITHOUT_KITTI();
  KittiSampleStats boxes_st, clusters_st, both_st;
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::Boxes;
  const auto boxes = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0, &boxes_st);
  cfg.samples = KittiSamples::Clusters;
  const auto clusters = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0, &clusters_st);
  cfg.samples = KittiSamples::ClustersAndBoxes;
  const auto both = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0, &both_st);
  std::printf("clusters: background %ld car %ld pedestrian %ld cyclist %ld (skipped %ld)\n",
              static_cast<long>(clusters_st.samples_per_class[0]), static_cast<long>(clusters_st.samples_per_class[1]),
              static_cast<long>(clusters_st.samples_per_class[2]), static_cast<long>(clusters_st.samples_per_class[3]),
              static_cast<long>(clusters_st.skipped_clusters));
  EXPECT_EQ(both.size(), boxes.size() - boxes_st.samples_per_class[kBackground] + clusters.size());
  for (int c = kCar; c <= kCyclist; ++c) {
    // A box's points form one cluster or a few (a car split by occlusion);
    // a far object may be in no cluster of 10 points.
    EXPECT_GT(clusters_st.samples_per_class[c], 0) << class_names()[c];
    EXPECT_LE(clusters_st.samples_per_class[c], 2 * boxes_st.samples_per_class[c]) << class_names()[c];
    EXPECT_EQ(both_st.samples_per_class[c], boxes_st.samples_per_class[c] + clusters_st.samples_per_class[c]);
  }
  // Majority labelling keeps the clean background clusters and adds those
  // with a few do-not-care points.
  EXPECT_GE(clusters_st.samples_per_class[kBackground], boxes_st.samples_per_class[kBackground]);
  // Every sample has the minimum number of points.
  for (const ObjectSample& s : clusters) ASSERT_GE(s.points.size() / 3, 10u);
}

// Every sample knows the ground under it (the network's z is measured from
// it). KITTI's lidar is 1.73 m above a mostly flat road: the objects' ground
// levels lie around -1.73 m in the sensor frame (measured medians: cars
// -1.66, pedestrians -1.56 (sidewalks), cyclists -1.70 m).
TEST(KittiSamples, EverySampleKnowsTheGroundUnderIt) {
  SKIP_WITHOUT_KITTI();
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::ClustersAndBoxes;
  const auto samples = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0);
  std::vector<std::vector<float>> levels(kNumClasses);
  for (const ObjectSample& s : samples) {
    ASSERT_TRUE(std::isfinite(s.ground_z));
    levels[s.label].push_back(s.ground_z);
  }
  for (int c = kCar; c <= kCyclist; ++c) {
    std::vector<float>& v = levels[c];
    ASSERT_FALSE(v.empty());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    std::printf("%s: median ground level %.3f m (%zu samples)\n", class_names()[c].c_str(), v[v.size() / 2], v.size());
    EXPECT_NEAR(v[v.size() / 2], -1.73f, 0.25f) << class_names()[c];
  }
}

namespace {

// A flat ground (z = -1.73 m, 0.1 m grid, x 4..16 m, y -6..6 m) and two
// blobs of 0.5 m x 0.5 m x 1 m standing on it at (8, -3) and (8, 3), 121
// points each; the blobs' points carry `left` and `right` labels per point.
data::Scan two_blob_scan(const std::function<int32_t(int)>& left, const std::function<int32_t(int)>& right) {
  data::Scan s;
  for (int i = 0; i <= 120; ++i)
    for (int j = 0; j <= 120; ++j) {
      s.xyz.insert(s.xyz.end(), {4.0f + 0.1f * i, -6.0f + 0.1f * j, -1.73f});
      s.label.push_back(kBackground);
    }
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < 121; ++k) {
      const float u = 0.05f * (k % 11), v = 0.1f * (k / 11);
      s.xyz.insert(s.xyz.end(), {8.0f + (k % 2 ? u : 0.5f - u) * 0.98f, (side ? 3.0f : -3.0f) + 0.05f * ((k * 7) % 11),
                                 -1.5f + v});
      s.label.push_back(side ? right(k) : left(k));
    }
  s.instance.assign(s.size(), 0);
  return s;
}

std::vector<ObjectSample> blob_samples(const data::Scan& scan, bool skip_mostly_dont_care) {
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::Clusters;
  cfg.to_hdl32 = false;
  cfg.skip_mostly_dont_care = skip_mostly_dont_care;
  std::vector<ObjectSample> out;
  KittiSampleStats st;
  nn::Rng rng(1);
  labelled_scan_samples(scan, std::vector<int32_t>(scan.size(), -1), {}, cfg, 7, rng, out, st);
  return out;
}

}  // namespace

// A cluster lies mostly in a region nobody labelled (a DontCare image
// region, another vehicle's box): its few background points must not make it
// a background sample. Here the left blob is 100 do-not-care points and 21
// background ones, the right blob all background.
TEST(KittiSamples, ClustersMostlyDoNotCareAreSkipped) {
  const data::Scan scan = two_blob_scan([](int k) { return k < 100 ? kIgnoreLabel : kBackground; },
                                        [](int) { return kBackground; });
  const std::vector<ObjectSample> skipped = blob_samples(scan, true), kept = blob_samples(scan, false);
  // Without the rule both blobs are background samples; with it only the right one.
  ASSERT_EQ(kept.size(), 2u);
  ASSERT_EQ(skipped.size(), 1u);
  for (const ObjectSample& s : kept) EXPECT_EQ(s.label, kBackground);
  EXPECT_GT(skipped[0].points[1], 0.0f) << "the kept blob is the labelled one (y = +3 m)";
  EXPECT_EQ(skipped[0].source, 7);
  // A blob with a few do-not-care points (its rim) keeps its class.
  const data::Scan rim = two_blob_scan([](int k) { return k < 30 ? kIgnoreLabel : kCar; }, [](int) { return kBackground; });
  const std::vector<ObjectSample> with_rim = blob_samples(rim, true);
  ASSERT_EQ(with_rim.size(), 2u);
  EXPECT_EQ(std::count_if(with_rim.begin(), with_rim.end(), [](const ObjectSample& s) { return s.label == kCar; }), 1);
}

// On the real frames the rule leaves out a few background clusters (parked
// cars half inside a DontCare region) and nothing else changes class.
TEST(KittiSamples, RealClustersMostlyDoNotCareAreFew) {
  SKIP_WITHOUT_KITTI();
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::Clusters;
  KittiSampleStats on, off;
  kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0, &on);
  cfg.skip_mostly_dont_care = false;
  kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 0, &off);
  std::printf("background %ld -> %ld, car %ld -> %ld\n", static_cast<long>(off.samples_per_class[0]),
              static_cast<long>(on.samples_per_class[0]), static_cast<long>(off.samples_per_class[1]),
              static_cast<long>(on.samples_per_class[1]));
  EXPECT_LT(on.samples_per_class[kBackground], off.samples_per_class[kBackground]);
  EXPECT_GT(on.samples_per_class[kBackground], off.samples_per_class[kBackground] * 8 / 10);
  for (int c = kCar; c <= kCyclist; ++c) {
    EXPECT_LE(on.samples_per_class[c], off.samples_per_class[c]);
    EXPECT_GE(on.samples_per_class[c], off.samples_per_class[c] - 3);
  }
  EXPECT_EQ(on.skipped_clusters - off.skipped_clusters,
            (off.samples_per_class[0] + off.samples_per_class[1] + off.samples_per_class[2] + off.samples_per_class[3]) -
                (on.samples_per_class[0] + on.samples_per_class[1] + on.samples_per_class[2] + on.samples_per_class[3]));
}

// The extra ring phases: the first conversion's samples are exactly those of
// a single conversion, and the others are cut from other HDL-64E rings of
// the same frames (about as many samples, few points in common).
TEST(KittiSamples, RingPhasesCutOtherRingsOfTheSameFrames) {
  SKIP_WITHOUT_KITTI();
  EXPECT_DOUBLE_EQ(ring_phase_offset_deg(0, 3), 0.0);
  EXPECT_NEAR(ring_phase_offset_deg(1, 3), 4.0 / 9.0, 1e-12);
  EXPECT_NEAR(ring_phase_offset_deg(2, 3), -4.0 / 9.0, 1e-12);
  EXPECT_NEAR(ring_phase_offset_deg(1, 2), 2.0 / 3.0, 1e-12);
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::ClustersAndBoxes;
  KittiSampleStats one_st, three_st;
  const auto one = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 6, &one_st);
  cfg.ring_phases = 3;
  const auto three = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 6, &three_st);
  EXPECT_EQ(three_st.frames, one_st.frames);
  std::vector<ObjectSample> first;
  std::vector<int64_t> per_view(3, 0);
  std::vector<std::vector<int64_t>> per_view_class(3, std::vector<int64_t>(4, 0));
  for (const ObjectSample& s : three) {
    ASSERT_TRUE(s.view >= 0 && s.view < 3);
    ++per_view[s.view];
    ++per_view_class[s.view][s.label];
    if (s.view == 0) first.push_back(s);
  }
  ASSERT_EQ(first.size(), one.size());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(first[i].label, one[i].label);
    EXPECT_EQ(first[i].source, one[i].source);
    EXPECT_EQ(first[i].points, one[i].points);
  }
  for (int v = 1; v < 3; ++v) {
    std::printf("view %d: %ld samples (%ld car) against %ld (%ld car)\n", v, static_cast<long>(per_view[v]),
                static_cast<long>(per_view_class[v][kCar]), static_cast<long>(per_view[0]),
                static_cast<long>(per_view_class[0][kCar]));
    EXPECT_GT(per_view[v], per_view[0] * 7 / 10);
    EXPECT_LT(per_view[v], per_view[0] * 13 / 10);
    EXPECT_GT(per_view_class[v][kCar], 0);
  }
  // Points of the extra views are other HDL-64E points: the first view's
  // points are almost never among them.
  std::vector<std::array<float, 3>> seen;
  for (const ObjectSample& s : first)
    for (size_t k = 0; k + 2 < s.points.size(); k += 3) seen.push_back({s.points[k], s.points[k + 1], s.points[k + 2]});
  std::sort(seen.begin(), seen.end());
  int64_t shared = 0, total = 0;
  for (const ObjectSample& s : three) {
    if (s.view == 0) continue;
    for (size_t k = 0; k + 2 < s.points.size(); k += 3, ++total)
      shared += std::binary_search(seen.begin(), seen.end(), std::array<float, 3>{s.points[k], s.points[k + 1], s.points[k + 2]});
  }
  std::printf("%ld of %ld points of the extra views are in the first\n", static_cast<long>(shared), static_cast<long>(total));
  EXPECT_GT(total, 1000);
  EXPECT_LT(shared, total / 10);
  cfg.ring_phases = 0;
  EXPECT_THROW(kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 1), std::invalid_argument);
}
