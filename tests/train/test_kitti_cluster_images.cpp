// The per-frame images and cluster records of a detector on KITTI frames:
// the records are exactly the clusters `eval detector --kitti` scores, and
// each frame's image shows them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/data_testing.hpp"
#include "core/classes.hpp"
#include "core/image.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/rng.hpp"
#include "train/detector_eval.hpp"
#include "train/detector_training.hpp"
#include "train/kitti_cluster_images.hpp"

using namespace roctomap;
namespace fs = std::filesystem;

TEST(KittiClusterImages, RecordsAreTheScoredClusters) {
  SKIP_WITHOUT_KITTI();
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(3);
  model.init(rng);  // untrained: it makes mistakes to draw
  KittiSampleConfig cfg;
  cfg.samples = KittiSamples::Clusters;
  cfg.max_points = 64;
  const fs::path out = fs::temp_directory_path() / ("roctomap_test_cluster_images_" + std::to_string(::getpid()));
  ClusterEval pooled;
  KittiSampleStats st;
  const std::vector<KittiClusterRecord> records = write_kitti_cluster_images(
      model, roctomap::testing::kKittiTraining, cfg, true, out.string(), 2, {}, 1, {}, &pooled, &st);

  // The same clusters and predictions as the evaluation of the first two frames.
  const std::vector<ObjectSample> samples = kitti_object_samples(roctomap::testing::kKittiTraining, cfg, 1, 2);
  const ClusterEval ev = evaluate_clusters(model, samples, 32, true);
  ASSERT_EQ(records.size(), samples.size());
  std::vector<std::vector<int64_t>> confusion(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
  int wrong = 0;
  for (size_t i = 0; i < records.size(); ++i) {
    const KittiClusterRecord& r = records[i];
    EXPECT_EQ(r.frame, samples[i].source);
    EXPECT_EQ(r.truth, samples[i].label);
    EXPECT_EQ(r.points * 3, static_cast<int>(samples[i].points.size()));
    EXPECT_GE(r.confidence, 0.25f);
    EXPECT_LE(r.confidence, 1.0f);
    ++confusion[r.truth][r.predicted];
    wrong += r.truth != r.predicted;
  }
  EXPECT_EQ(confusion, ev.confusion);
  // The pooled evaluation of the image pass is the evaluation itself.
  EXPECT_EQ(pooled.confusion, ev.confusion);
  EXPECT_EQ(pooled.labels, ev.labels);
  EXPECT_EQ(pooled.sources, ev.sources);
  EXPECT_NEAR(pooled.loss, ev.loss, 1e-9);
  EXPECT_DOUBLE_EQ(pooled.mean_accuracy, ev.mean_accuracy);
  EXPECT_EQ(st.frames, 2);
  // The evaluation knows each cluster's frame (for the bootstrap over frames).
  ASSERT_EQ(ev.sources.size(), samples.size());
  for (size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(ev.sources[i], samples[i].source);
  const FrameBootstrap b = bootstrap_cluster_evals({&ev}, 500);
  EXPECT_LE(b.overall_accuracy.low, ev.accuracy);
  EXPECT_GE(b.overall_accuracy.high, ev.accuracy);
  ASSERT_GT(wrong, 0);

  // One image a frame, 80 m x 80 m at 8 px/m, with the mistakes circled in red.
  for (const char* name : {"000000.png", "000001.png"}) {
    const Image img = read_png((out / name).string());
    EXPECT_EQ(img.width(), 640);
    EXPECT_EQ(img.height(), 640);
  }
  int red = 0;
  for (const char* name : {"000000.png", "000001.png"}) {
    const Image img = read_png((out / name).string());
    for (const Rgb& p : img.pixels()) red += p.r > 200 && p.g < 60 && p.b < 60;
  }
  EXPECT_GT(red, 20 * wrong) << "every mistake is circled";

  write_cluster_csv((out / "clusters.csv").string(), records);
  std::ifstream csv(out / "clusters.csv");
  std::string line;
  size_t lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, records.size() + 1);

  // A frame the folder does not have is named.
  roctomap::testing::expect_data_error(
      [&] { write_kitti_cluster_images(model, roctomap::testing::kKittiTraining, cfg, true, out.string(), 0, {999}); },
      "kitti_object/training", "has no labelled frame 000999");
  fs::remove_all(out);
}
