// Training samples from the real KITTI object frames: objects from the label
// boxes after the HDL-32E conversion, background only from clusters that lie
// in the camera's view and touch no labelled object.
#include <gtest/gtest.h>

#include <algorithm>

#include "common/data_testing.hpp"
#include "data/kitti_object.hpp"
#include "core/classes.hpp"
#include "train/kitti_samples.hpp"

using namespace roctomap;

TEST(KittiSamples, ObjectsFromBoxesBackgroundFromCleanClusters) {
  SKIP_WITHOUT_KITTI();
  KittiSampleStats st;
  const std::vector<ObjectSample> samples = kitti_object_samples(roctomap::testing::kKittiTraining, {}, 1, 0, &st);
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
