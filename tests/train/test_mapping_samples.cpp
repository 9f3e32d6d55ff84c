// Fine-tuning samples from mapping days: the run-time detector's clusters,
// each labelled by the majority of its points' labels, against a plain
// reference (ground_mask + cluster_scan + a vote count) on a tiny simulated
// dataset; background subsampling; unlabelled days refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "data/semantickitti.hpp"
#include "mapping/clustering.hpp"
#include "mapping/detector.hpp"
#include "mapping/ground.hpp"
#include "sim/simulate.hpp"
#include "core/classes.hpp"
#include "train/detector_eval.hpp"
#include "train/mapping_samples.hpp"
#include "train/synthetic_objects.hpp"
#include "common/sim_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap;

namespace {

// The reference label: a vote count over the non-ignored points, the top
// class when it has more than half of them.
int reference_label(const data::Scan& scan, const std::vector<int32_t>& indices) {
  std::map<int, int> votes;
  int voting = 0;
  for (int32_t i : indices)
    if (scan.label[i] != kIgnoreLabel) {
      ++votes[scan.label[i]];
      ++voting;
    }
  for (const auto& [c, v] : votes)
    if (2 * v > voting) return c;
  return kIgnoreLabel;
}

struct Reference {
  std::vector<ObjectSample> samples;
  int64_t clusters = 0;
};

Reference reference_samples(const std::string& root, const std::vector<std::string>& days, int stride) {
  Reference ref;
  const data::ClassMap cm = data::default_semantickitti_class_map();
  for (const std::string& day : days) {
    const auto seq = data::SemanticKittiSequence::open(root, day, cm);
    for (size_t i = 0; i < seq.size(); i += stride) {
      const data::Scan scan = seq.scan(i);
      const auto clusters = mapping::cluster_scan(scan, mapping::ground_mask(scan));
      ref.clusters += static_cast<int64_t>(clusters.size());
      for (const mapping::Cluster& c : clusters) {
        const int y = reference_label(scan, c.indices);
        if (y == kIgnoreLabel) continue;
        ObjectSample s;
        s.label = y;
        // At most the detector's input cap, at an even stride.
        const size_t n = c.indices.size(),
                     m = std::min<size_t>(n, static_cast<size_t>(mapping::DetectorConfig{}.max_points_per_cluster));
        for (size_t k = 0; k < m; ++k) {
          const int32_t p = c.indices[k * n / m];
          s.points.insert(s.points.end(), {scan.xyz[3 * p], scan.xyz[3 * p + 1], scan.xyz[3 * p + 2]});
        }
        ref.samples.push_back(std::move(s));
      }
    }
  }
  return ref;
}

class MappingSamples : public roctomap::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    roctomap::testing::simulate_tiny_lot(path("lot"), 2, 4, 256);
  }
};

}  // namespace

TEST(MajorityLabel, StrictMajorityOfTheVotingPoints) {
  const std::vector<int32_t> labels{kCar, kCar, kBackground, kIgnoreLabel, kIgnoreLabel, kIgnoreLabel,
                                    kPedestrian, kCyclist};
  EXPECT_EQ(majority_label(labels, {0, 1, 2}), kCar);
  EXPECT_EQ(majority_label(labels, {0, 2}), kIgnoreLabel) << "50 % is no majority";
  EXPECT_EQ(majority_label(labels, {0, 3, 4, 5}), kCar) << "do-not-care points do not vote";
  EXPECT_EQ(majority_label(labels, {3, 4, 5}), kIgnoreLabel) << "no voting point";
  EXPECT_EQ(majority_label(labels, {0, 1, 6, 7}), kIgnoreLabel);
  EXPECT_EQ(majority_label(labels, {0, 1, 6}), kCar);
  EXPECT_EQ(majority_label(labels, {}), kIgnoreLabel);
}

TEST_F(MappingSamples, ClustersLabelledByMajorityAsTheReference) {
  const std::vector<std::string> days{"01", "02"};
  MappingSampleConfig cfg;
  cfg.scan_stride = 2;
  cfg.max_background_ratio = 0;  // all
  MappingSampleStats st;
  const std::vector<ObjectSample> samples = mapping_cluster_samples(path("lot"), days, cfg, &st);
  const Reference ref = reference_samples(path("lot"), days, 2);

  EXPECT_EQ(st.scans, 4);
  EXPECT_EQ(st.clusters, ref.clusters);
  ASSERT_EQ(samples.size(), ref.samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(samples[i].label, ref.samples[i].label) << "sample " << i;
    EXPECT_EQ(samples[i].points, ref.samples[i].points) << "sample " << i;
  }
  EXPECT_EQ(st.clusters, static_cast<int64_t>(samples.size()) + st.skipped_no_majority + st.skipped_unlabelled);
  int64_t per_class[kNumClasses] = {};
  for (const ObjectSample& s : samples) ++per_class[s.label];
  for (int c = 0; c < kNumClasses; ++c) EXPECT_EQ(st.samples_per_class[c], per_class[c]) << class_names()[c];
  EXPECT_GT(per_class[kBackground], 0);
  EXPECT_GT(per_class[kCar], 0) << "the parking lot has parked cars";

  // Background at most 1x the objects; the objects are all kept, in order.
  cfg.max_background_ratio = 1.0f;
  MappingSampleStats st1;
  const std::vector<ObjectSample> sub = mapping_cluster_samples(path("lot"), days, cfg, &st1);
  const int64_t objects = static_cast<int64_t>(samples.size()) - per_class[kBackground];
  EXPECT_EQ(st1.samples_per_class[kBackground], std::min(objects, per_class[kBackground]));
  EXPECT_EQ(st1.background_dropped, per_class[kBackground] - st1.samples_per_class[kBackground]);
  std::vector<const ObjectSample*> objs_all, objs_sub;
  for (const ObjectSample& s : samples)
    if (s.label != kBackground) objs_all.push_back(&s);
  int64_t bg = 0;
  for (const ObjectSample& s : sub) {
    if (s.label != kBackground) objs_sub.push_back(&s);
    else ++bg;
  }
  EXPECT_EQ(bg, st1.samples_per_class[kBackground]);
  ASSERT_EQ(objs_sub.size(), objs_all.size());
  for (size_t i = 0; i < objs_all.size(); ++i) EXPECT_EQ(objs_sub[i]->points, objs_all[i]->points);
}

TEST_F(MappingSamples, EvaluationOnDaysCountsEveryLabelledCluster) {
  // An untrained detector: its scores are whatever they are, but the
  // confusion matrix holds exactly the majority-labelled clusters.
  const mapping::Detector det({}, 5);
  MappingSampleConfig cfg;
  cfg.scan_stride = 2;
  MappingSampleStats st;
  const ClusterEval ev = evaluate_detector_on_days(det, path("lot"), {"01", "02"}, cfg, &st);
  const Reference ref = reference_samples(path("lot"), {"01", "02"}, 2);
  std::vector<int64_t> truth(kNumClasses, 0), rows(kNumClasses, 0);
  for (const ObjectSample& s : ref.samples) ++truth[s.label];
  for (int t = 0; t < kNumClasses; ++t)
    for (int p = 0; p < kNumClasses; ++p) rows[t] += ev.confusion[t][p];
  EXPECT_EQ(rows, truth);
  const nlohmann::json j = detector_eval_json(ev);
  EXPECT_EQ(j["per_class"]["car"]["support"].get<int64_t>(), truth[kCar]);
  EXPECT_EQ(j["clusters"].get<int64_t>(), static_cast<int64_t>(ref.samples.size()));
  for (const char* key : {"overall_accuracy", "mean_accuracy"}) {
    EXPECT_GE(j[key].get<double>(), 0.0) << key;
    EXPECT_LE(j[key].get<double>(), 1.0) << key;
  }
}

TEST(DetectorEvalJson, PrecisionRecallFromTheConfusionMatrix) {
  ClusterEval ev;
  // rows truth, columns predicted
  ev.confusion = {{8, 2, 0, 0}, {1, 3, 0, 0}, {0, 0, 0, 0}, {0, 0, 1, 1}};
  finish_cluster_eval(ev, 0.0, 16);
  EXPECT_DOUBLE_EQ(ev.accuracy, 12.0 / 16.0);
  EXPECT_DOUBLE_EQ(ev.mean_accuracy, (0.8 + 0.75 + 0.5) / 3.0) << "classes without clusters do not count";
  const nlohmann::json j = detector_eval_json(ev);
  EXPECT_DOUBLE_EQ(j["per_class"]["background"]["precision"].get<double>(), 8.0 / 9.0);
  EXPECT_DOUBLE_EQ(j["per_class"]["car"]["precision"].get<double>(), 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(j["per_class"]["car"]["recall"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(j["per_class"]["pedestrian"]["precision"].get<double>(), 0.0) << "one wrong prediction";
  EXPECT_DOUBLE_EQ(j["per_class"]["pedestrian"]["recall"].get<double>(), 0.0) << "no support";
  EXPECT_EQ(j["per_class"]["cyclist"]["support"].get<int64_t>(), 2);
  EXPECT_EQ(j["confusion"][0][1].get<int64_t>(), 2);
  EXPECT_EQ(j["classes"][3].get<std::string>(), "cyclist");
  const std::string table = detector_eval_table(ev);
  EXPECT_NE(table.find("pedestrian"), std::string::npos);
  EXPECT_NE(table.find("0.750"), std::string::npos) << table;
}

TEST_F(MappingSamples, DayWithoutLabelsIsRefused) {
  fs::remove_all(fs::path(path("lot")) / "sequences" / "02" / "labels");
  roctomap::testing::expect_data_error(
      [&] { mapping_cluster_samples(path("lot"), {"01", "02"}, MappingSampleConfig{}); }, "02/labels", "missing");
}

// Training sees what the mapper feeds the network: the training clusters'
// cap is the detector's input cap, and a simulated wall larger than the cap
// is cut to it.
TEST(TrainingCap, TrainingClustersAreCutToTheDetectorsInputCap) {
  const int cap = mapping::DetectorConfig{}.max_points_per_cluster;
  ASSERT_GT(cap, 0);
  EXPECT_EQ(SyntheticObjectConfig{}.max_points, cap);
  SyntheticObjectConfig cfg;
  cfg.min_range = cfg.max_range = 5.0f;  // near: many points
  nn::Rng rng(3);
  bool cut = false;
  for (int i = 0; i < 20; ++i) {
    const ObjectSample s = simulate_object(kBackground, cfg, rng);
    EXPECT_LE(static_cast<int>(s.points.size() / 3), cap);
    cut = cut || static_cast<int>(s.points.size() / 3) == cap;
  }
  EXPECT_TRUE(cut) << "near background clusters should reach the cap";
}
