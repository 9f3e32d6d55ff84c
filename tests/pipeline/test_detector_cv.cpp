// Frame-level cross-validation of KITTI pretraining: the folds partition the
// frames, no fold's frames train its model, the pooled confusion is the sum
// of the folds', and cv.json says the same; and the shipped KITTI sample is
// what its README says: 30 labelled frames cropped to the camera's view.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "core/classes.hpp"
#include "data/kitti_object.hpp"
#include "pipeline/train_detector_job.hpp"

namespace roctomap {
namespace {

class DetectorCv : public roctomap::testing::TempDirTest {};

TEST_F(DetectorCv, FoldsPartitionTheFramesAndPoolTheirScores) {
  SKIP_WITHOUT_KITTI();
  pipeline::TrainDetectorJob job;
  job.kitti_dir = roctomap::testing::kKittiTraining;
  job.kitti_frames = 6;
  job.train.epochs = 1;
  job.train.steps_per_epoch = 2;
  job.train.batch = 8;
  job.train.progress = false;
  job.sim.max_points = 64;
  job.train.out_dir = path("cv");
  const pipeline::DetectorCvResult r = pipeline::run_detector_cv(job, 3);
  ASSERT_EQ(r.folds.size(), 3u);
  std::set<int> seen;
  for (const auto& f : r.fold_frames) {
    EXPECT_EQ(f.size(), 2u);
    for (int frame : f) EXPECT_TRUE(seen.insert(frame).second) << "frame " << frame << " in two folds";
  }
  const std::vector<int> frames = data::list_labelled_kitti_frames(job.kitti_dir);
  EXPECT_EQ(seen, std::set<int>(frames.begin(), frames.begin() + 6));
  int64_t pooled_total = 0;
  for (int t = 0; t < kNumClasses; ++t)
    for (int p = 0; p < kNumClasses; ++p) {
      int64_t sum = 0;
      for (const auto& f : r.folds) sum += f.confusion[t][p];
      EXPECT_EQ(r.pooled.confusion[t][p], sum);
      pooled_total += sum;
    }
  EXPECT_GT(pooled_total, 50) << "every fold scores its frames' clusters";
  // Every test cluster is in the records (as its fold's model saw it), and
  // every frame has its image.
  ASSERT_EQ(static_cast<int64_t>(r.clusters.size()), pooled_total);
  std::vector<std::vector<int64_t>> recorded(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
  for (const KittiClusterRecord& c : r.clusters) ++recorded[c.truth][c.predicted];
  EXPECT_EQ(recorded, r.pooled.confusion);
  for (int frame : seen)
    EXPECT_TRUE(std::filesystem::exists(path("cv") + "/images/" + data::kitti_frame_name(frame) + ".png")) << frame;
  std::ifstream csv(path("cv") + "/images/clusters.csv");
  std::string line;
  int64_t lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, pooled_total + 1);
  // The interval over frames holds the pooled scores.
  EXPECT_LE(r.bootstrap.overall_accuracy.low, r.pooled.accuracy);
  EXPECT_GE(r.bootstrap.overall_accuracy.high, r.pooled.accuracy);
  EXPECT_LE(r.bootstrap.mean_accuracy.low, r.pooled.mean_accuracy);
  EXPECT_GE(r.bootstrap.mean_accuracy.high, r.pooled.mean_accuracy);
  EXPECT_LT(r.bootstrap.mean_accuracy.low, r.bootstrap.mean_accuracy.high) << "6 frames leave room for doubt";
  std::ifstream in(path("cv") + "/cv.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frame_bootstrap"]["mean_accuracy"][0].get<double>(), r.bootstrap.mean_accuracy.low);
  EXPECT_EQ(j["folds"].size(), 3u);
  EXPECT_EQ(j["confusion"], nlohmann::json(r.pooled.confusion));
  EXPECT_DOUBLE_EQ(j["overall_accuracy"].get<double>(), r.pooled.accuracy);
  // Each fold's per-cluster labels and probabilities give back its confusion.
  for (size_t k = 0; k < 3; ++k) {
    const nlohmann::json& f = j["folds"][k];
    const auto labels = f["labels"].get<std::vector<int>>();
    const auto probs = f["probs"].get<std::vector<float>>();
    ASSERT_EQ(probs.size(), labels.size() * kNumClasses) << "fold " << k;
    std::vector<std::vector<int64_t>> confusion(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
    for (size_t i = 0; i < labels.size(); ++i) {
      const float* p = probs.data() + i * kNumClasses;
      ++confusion[labels[i]][std::max_element(p, p + kNumClasses) - p];
    }
    EXPECT_EQ(confusion, r.folds[k].confusion) << "fold " << k;
  }
  for (int k = 1; k <= 3; ++k)
    EXPECT_TRUE(std::filesystem::exists(path("cv") + "/fold-" + std::to_string(k) + "/detector.h5"));
  EXPECT_THROW(pipeline::run_detector_cv(job, 7), std::invalid_argument) << "more folds than frames";

  // Initial weights: every fold starts from them (the folds once ignored
  // them and trained from the seed's initialisation alone, bit for bit).
  pipeline::TrainDetectorJob from_init = job;
  from_init.init = path("cv") + "/fold-1/detector.h5";
  from_init.train.out_dir = path("cv-init");
  const pipeline::DetectorCvResult ri = pipeline::run_detector_cv(from_init, 3);
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_EQ(ri.folds[k].probs.size(), r.folds[k].probs.size());
    EXPECT_NE(ri.folds[k].probs, r.folds[k].probs) << "fold " << k << " ignored the initial weights";
  }
  from_init.init = path("no-such.h5");
  EXPECT_ANY_THROW(pipeline::run_detector_cv(from_init, 3));
}

// The sample in the repository (no ../shared needed): 30 frames with labels
// and calibration, every point in front of the sensor and in the image (the
// 5-pixel margin of the crop), its licence note beside it.
TEST(ShippedKittiSample, CameraViewCropsWithLicence) {
  const std::string dir = std::string(ROCTOMAP_SOURCE_DIR) + "/data/kitti_object_sample/training";
  const std::vector<int> frames = data::list_labelled_kitti_frames(dir);
  ASSERT_EQ(frames.size(), 30u);
  int64_t points = 0;
  for (int f : frames) {
    const data::KittiObjectFrame frame = data::read_kitti_object_frame(dir, f);
    points += static_cast<int64_t>(frame.scan.size());
    EXPECT_LT(frame.scan.size(), 25000u) << "frame " << f << " is not cropped";
    size_t outside = 0;
    for (size_t i = 0; i < frame.scan.size(); ++i) outside += frame.scan.xyz[3 * i] <= 0.0f;
    EXPECT_EQ(outside, 0u) << "frame " << f;
  }
  EXPECT_GT(points, 500000);
  for (const char* note : {"/../LICENSE", "/../README.md"}) {
    std::ifstream in(dir + note);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("BY-NC-SA 3.0"), std::string::npos) << note;
  }
}

}  // namespace
}  // namespace roctomap
