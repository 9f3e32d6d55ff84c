// The bootstrap over frames of a cluster classifier's scores: its interval
// matches the binomial one where that is known, it treats a frame's clusters
// as one unit, and it refuses inconsistent input.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "train/frame_bootstrap.hpp"

using namespace roctomap;

namespace {

// `frames` frames of `per_frame` clusters of class 0, all right in the first
// `right` frames and all called class 1 in the others.
struct Set {
  std::vector<int64_t> frame;
  std::vector<int> truth, predicted;
};
Set frames_of(int frames, int per_frame, int right) {
  Set s;
  for (int f = 0; f < frames; ++f)
    for (int k = 0; k < per_frame; ++k) {
      s.frame.push_back(100 + f);
      s.truth.push_back(0);
      s.predicted.push_back(f < right ? 0 : 1);
    }
  return s;
}

}  // namespace

// 100 frames of one cluster, half of them right: the accuracy is a binomial
// proportion, whose 95 % interval is 0.5 +- 1.96 sqrt(0.25 / 100) = 0.402-0.598.
TEST(FrameBootstrap, BinomialProportion) {
  const Set s = frames_of(100, 1, 50);
  const FrameBootstrap b = bootstrap_by_frame(s.frame, s.truth, s.predicted, 4, 4000);
  EXPECT_NEAR(b.overall_accuracy.low, 0.402, 0.02);
  EXPECT_NEAR(b.overall_accuracy.high, 0.598, 0.02);
  // One class present: its recall is the accuracy, and so is the mean.
  EXPECT_NEAR(b.recall[0].low, b.overall_accuracy.low, 1e-12);
  EXPECT_NEAR(b.mean_accuracy.high, b.overall_accuracy.high, 1e-12);
  // Absent classes have no interval.
  EXPECT_EQ(b.recall[2].low, 0.0);
  EXPECT_EQ(b.recall[2].high, 0.0);
}

// The same 100 clusters in 10 frames of 10 alike clusters carry the
// information of 10 frames: 0.5 +- 1.96 sqrt(0.25 / 10) = 0.19-0.81, not the
// 0.40-0.60 that resampling clusters would claim.
TEST(FrameBootstrap, AFramesClustersAreOneUnit) {
  const Set s = frames_of(10, 10, 5);
  const FrameBootstrap b = bootstrap_by_frame(s.frame, s.truth, s.predicted, 4, 4000);
  EXPECT_GT(b.overall_accuracy.high - b.overall_accuracy.low, 0.45);
  EXPECT_LT(b.overall_accuracy.low, 0.3);
  EXPECT_GT(b.overall_accuracy.high, 0.7);
}

TEST(FrameBootstrap, PerfectAndMixedScores) {
  const Set perfect = frames_of(20, 3, 20);
  const FrameBootstrap p = bootstrap_by_frame(perfect.frame, perfect.truth, perfect.predicted, 4);
  EXPECT_EQ(p.overall_accuracy.low, 1.0);
  EXPECT_EQ(p.mean_accuracy.high, 1.0);

  // Two classes: class 0 always right (40 clusters), class 1 right in 2 of
  // 8 frames. The interval holds the point estimates, and the mean
  // accuracy's is the mean of the recalls' scale, not the overall one.
  Set s = frames_of(20, 2, 20);
  for (int f = 0; f < 8; ++f) {
    s.frame.push_back(200 + f);
    s.truth.push_back(1);
    s.predicted.push_back(f < 2 ? 1 : 0);
  }
  const FrameBootstrap b = bootstrap_by_frame(s.frame, s.truth, s.predicted, 4, 2000, 0.95, 7);
  const double overall = 42.0 / 48.0, mean = (1.0 + 0.25) / 2;
  EXPECT_LE(b.overall_accuracy.low, overall);
  EXPECT_GE(b.overall_accuracy.high, overall);
  EXPECT_LE(b.mean_accuracy.low, mean);
  EXPECT_GE(b.mean_accuracy.high, mean);
  EXPECT_EQ(b.recall[0].low, 1.0);
  EXPECT_LT(b.recall[1].low, 0.1);
  EXPECT_GT(b.recall[1].high, 0.5);
  // Deterministic for a seed; a wider level gives a wider interval.
  const FrameBootstrap again = bootstrap_by_frame(s.frame, s.truth, s.predicted, 4, 2000, 0.95, 7);
  EXPECT_EQ(again.mean_accuracy.low, b.mean_accuracy.low);
  EXPECT_EQ(again.mean_accuracy.high, b.mean_accuracy.high);
  const FrameBootstrap wide = bootstrap_by_frame(s.frame, s.truth, s.predicted, 4, 2000, 0.99, 7);
  EXPECT_LE(wide.mean_accuracy.low, b.mean_accuracy.low);
  EXPECT_GE(wide.mean_accuracy.high, b.mean_accuracy.high);
  const nlohmann::json j = frame_bootstrap_json(b);
  EXPECT_EQ(j["resamples"], 2000);
  EXPECT_EQ(j["recall"]["car"][1].get<double>(), b.recall[1].high);
}

TEST(FrameBootstrap, BadInput) {
  EXPECT_THROW(bootstrap_by_frame({}, {}, {}, 4), std::invalid_argument);
  EXPECT_THROW(bootstrap_by_frame({1, 2}, {0}, {0}, 4), std::invalid_argument);
  EXPECT_THROW(bootstrap_by_frame({1}, {4}, {0}, 4), std::invalid_argument);
  EXPECT_THROW(bootstrap_by_frame({1}, {0}, {-1}, 4), std::invalid_argument);
  EXPECT_THROW(bootstrap_by_frame({1}, {0}, {0}, 4, 0), std::invalid_argument);
  EXPECT_THROW(bootstrap_by_frame({1}, {0}, {0}, 4, 10, 1.0), std::invalid_argument);
}
