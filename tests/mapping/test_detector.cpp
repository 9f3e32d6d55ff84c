// The run-time detector: its per-cluster probabilities are those of
// PointNet::infer on each cluster alone, centred as the training batches are
// (make_batch); every point observes the right row; ground, empty scans,
// non-finite points and weight files of another architecture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "common/temp_dir_test.hpp"
#include "mapping/detector.hpp"
#include "nn/weights_io.hpp"
#include "core/classes.hpp"
#include "train/detector_training.hpp"

using namespace roctomap;
using namespace roctomap::mapping;

namespace {

// Flat ground (z = -1.7, 0.25 m grid over 30 x 30 m), the sensor-facing side
// of a car at 7 m, a pole at 7 m and a wall at 12 m (3,025 points: more than
// the network's 512). Returns the number of ground points, which come first.
size_t make_scene(data::Scan& scan) {
  auto add = [&](float x, float y, float z) { scan.xyz.insert(scan.xyz.end(), {x, y, z}); };
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 120; ++j) add(-15.0f + 0.25f * i, -15.0f + 0.25f * j, -1.7f);
  const size_t ground = scan.size();
  for (int i = 0; i <= 20; ++i)  // car side: y in [-1, 1], z in [-1.3, -0.1]
    for (int k = 0; k <= 12; ++k) add(7.0f, -1.0f + 0.1f * i, -1.3f + 0.1f * k);
  for (int k = 0; k < 62; ++k) add(-5.0f, 5.0f, -1.3f + 0.05f * k);  // pole
  for (int i = 0; i <= 120; ++i)  // wall: x in [-6, 6], z in [-1.3, 1.1]
    for (int k = 0; k < 25; ++k) add(-6.0f + 0.1f * i, 12.0f, -1.3f + 0.1f * k);
  return ground;
}

float max_abs_diff(const float* a, const float* b, int64_t n) {
  float d = 0;
  for (int64_t i = 0; i < n; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

// The reference: one cluster through make_batch (x, y centred on its
// centroid, z from its ground level) and PointNet::infer alone.
void infer_alone(const Detector& det, const data::Scan& scan, const Cluster& c, nn::Tensor* features,
                 nn::Tensor* probs) {
  ObjectSample s;
  for (int32_t i : Detector::network_points(c, det.config().max_points_per_cluster))
    s.points.insert(s.points.end(), {scan.xyz[3 * i], scan.xyz[3 * i + 1], scan.xyz[3 * i + 2]});
  s.ground_z = c.ground_z;
  const ClusterBatch b = make_batch({s}, {0}, 0, 1, nullptr, {}, det.config().z_from_ground);
  det.model().infer(b.points, b.segment, 1, features, probs);
}

}  // namespace

TEST(Detector, ClusterProbabilitiesAreThoseOfTheClusterAlone) {
  data::Scan scan;
  make_scene(scan);
  const Detector det({}, /*seed=*/7);
  const ScanDetection d = det.detect(scan);
  const int64_t S = d.num_clusters();
  ASSERT_EQ(S, 3) << "car side, pole and wall";
  ASSERT_EQ(d.features.shape(), nn::Shape({S + 1, 256}));
  ASSERT_EQ(d.probs.shape(), nn::Shape({S + 1, kNumClasses}));
  bool strided = false;
  for (int64_t s = 0; s < S; ++s) {
    nn::Tensor f, p;
    infer_alone(det, scan, d.clusters[s], &f, &p);
    EXPECT_LT(max_abs_diff(p.data(), d.probs.data() + s * kNumClasses, kNumClasses), 1e-5f) << "cluster " << s;
    EXPECT_LT(max_abs_diff(f.data(), d.features.data() + s * 256, 256), 1e-4f) << "cluster " << s;
    float sum = 0;
    for (int c = 0; c < kNumClasses; ++c) sum += d.probs.data()[s * kNumClasses + c];
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
    strided = strided || d.clusters[s].indices.size() > static_cast<size_t>(det.config().max_points_per_cluster);
  }
  EXPECT_TRUE(strided) << "the wall should exceed max_points_per_cluster";
  EXPECT_GE(d.timings.ground_ms, 0);
  EXPECT_GE(d.timings.total_ms, d.timings.ground_ms + d.timings.cluster_ms + d.timings.network_ms - 1e-6);
}

TEST(Detector, CentringIsOnTheClusterNotTheSensorFrame) {
  // The same cluster moved by 10 m gets the same probabilities (the input is
  // centred); an uncentred input would not.
  data::Scan a, b;
  for (int i = 0; i <= 20; ++i)
    for (int k = 0; k <= 12; ++k) {
      a.xyz.insert(a.xyz.end(), {7.0f, -1.0f + 0.1f * i, -1.4f + 0.1f * k});
      b.xyz.insert(b.xyz.end(), {7.0f, 10.0f - 1.0f + 0.1f * i, -1.4f + 0.1f * k});
    }
  DetectorConfig cfg;
  cfg.ground.min_cell_points = 1000000;  // no plane anywhere: no ground removed
  const Detector det(cfg, 3);
  const ScanDetection da = det.detect(a), db = det.detect(b);
  ASSERT_EQ(da.num_clusters(), 1);
  ASSERT_EQ(db.num_clusters(), 1);
  EXPECT_LT(max_abs_diff(da.probs.data(), db.probs.data(), kNumClasses), 1e-5f);
  // The test can tell: uncentred, the two inputs give other probabilities.
  const std::vector<int32_t> seg(a.size(), 0);
  nn::Tensor fa, pa, fb, pb;
  det.model().infer(nn::Tensor::from(a.xyz, nn::Shape{static_cast<int64_t>(a.size()), 3}), seg, 1, &fa, &pa);
  det.model().infer(nn::Tensor::from(b.xyz, nn::Shape{static_cast<int64_t>(b.size()), 3}), seg, 1, &fb, &pb);
  EXPECT_GT(max_abs_diff(pa.data(), pb.data(), kNumClasses), 1e-3f);
}

// z_from_ground: the network sees how high a cluster stands above the ground
// under it. The whole scene raised by 0.7 m (ground too) changes nothing; the
// pole alone raised by 1 m (floating above the same ground) changes its
// probabilities, except with every coordinate centred.
TEST(Detector, HeightIsMeasuredFromTheGround) {
  data::Scan scan;
  const size_t ground = make_scene(scan);
  auto pole_of = [](const ScanDetection& d) {
    for (int64_t s = 0; s < d.num_clusters(); ++s)
      if (std::abs(d.clusters[s].centroid.x() + 5.0f) < 0.5f && std::abs(d.clusters[s].centroid.y() - 5.0f) < 0.5f)
        return s;
    return int64_t{-1};
  };
  data::Scan raised = scan, floating = scan;
  for (size_t i = 0; i < scan.size(); ++i) raised.xyz[3 * i + 2] += 0.7f;
  for (size_t i = ground; i < scan.size(); ++i)
    if (std::abs(scan.xyz[3 * i] + 5.0f) < 0.01f && std::abs(scan.xyz[3 * i + 1] - 5.0f) < 0.01f)
      floating.xyz[3 * i + 2] += 1.0f;
  for (bool from_ground : {true, false}) {
    DetectorConfig cfg;
    cfg.z_from_ground = from_ground;
    const Detector det(cfg, 7);
    const ScanDetection d = det.detect(scan), dr = det.detect(raised), df = det.detect(floating);
    const int64_t p = pole_of(d), pr = pole_of(dr), pf = pole_of(df);
    ASSERT_GE(p, 0);
    ASSERT_GE(pr, 0);
    ASSERT_GE(pf, 0);
    EXPECT_NEAR(d.clusters[p].ground_z, -1.7f, 0.02f);
    EXPECT_NEAR(dr.clusters[pr].ground_z, -1.0f, 0.02f);
    EXPECT_NEAR(df.clusters[pf].ground_z, -1.7f, 0.02f) << "the ground under the floating pole is the same";
    EXPECT_LT(max_abs_diff(d.probs.data() + p * kNumClasses, dr.probs.data() + pr * kNumClasses, kNumClasses), 1e-4f);
    const float moved = max_abs_diff(d.probs.data() + p * kNumClasses, df.probs.data() + pf * kNumClasses, kNumClasses);
    if (from_ground)
      EXPECT_GT(moved, 1e-3f) << "a pole 1 m above the ground should look different";
    else
      EXPECT_LT(moved, 1e-5f) << "centred, the floating pole is the same cluster";
  }
}

TEST(Detector, NetworkPointsAtAnEvenStride) {
  Cluster c;
  for (int i = 0; i < 10; ++i) c.indices.push_back(100 + i);
  EXPECT_EQ(Detector::network_points(c, 0), c.indices);
  EXPECT_EQ(Detector::network_points(c, 10), c.indices);
  EXPECT_EQ(Detector::network_points(c, 4), (std::vector<int32_t>{100, 102, 105, 107}));
}

TEST(Detector, EveryPointObservesItsRow) {
  data::Scan scan;
  const size_t n_ground = make_scene(scan);
  DetectorConfig cfg;
  cfg.unclustered_background_prob = 0.91f;
  const Detector det(cfg, 7);
  const ScanDetection d = det.detect(scan);
  const int64_t S = d.num_clusters();
  ASSERT_EQ(d.ground.size(), scan.size());
  ASSERT_EQ(d.cluster_of.size(), scan.size());
  std::vector<int> member(scan.size(), -1);
  for (int64_t s = 0; s < S; ++s)
    for (int32_t i : d.clusters[s].indices) {
      EXPECT_EQ(member[i], -1) << "point " << i << " in two clusters";
      member[i] = static_cast<int>(s);
      EXPECT_EQ(d.ground[i], 0) << "ground point " << i << " clustered";
    }
  size_t ground = 0;
  for (size_t i = 0; i < scan.size(); ++i) {
    EXPECT_EQ(d.cluster_of[i], member[i]) << "point " << i;
    EXPECT_EQ(d.row(i), member[i] >= 0 ? member[i] : S) << "point " << i;
    if (i < n_ground) {
      ground += d.ground[i];
      EXPECT_EQ(d.row(i), S) << "ground-plane point " << i;
    } else {
      EXPECT_GE(d.cluster_of[i], 0) << "object point " << i << " not clustered";
    }
  }
  EXPECT_EQ(ground, n_ground) << "every point of the flat ground is ground";
  // The background observation: zero feature, fixed probabilities.
  for (int k = 0; k < 256; ++k) ASSERT_EQ(d.features.data()[S * 256 + k], 0.0f);
  EXPECT_FLOAT_EQ(d.probs.data()[S * kNumClasses + kBackground], 0.91f);
  for (int c = 1; c < kNumClasses; ++c) EXPECT_FLOAT_EQ(d.probs.data()[S * kNumClasses + c], 0.03f);
}

TEST(Detector, EmptyScan) {
  const Detector det;
  const ScanDetection d = det.detect(data::Scan{});
  EXPECT_EQ(d.num_clusters(), 0);
  EXPECT_TRUE(d.ground.empty());
  EXPECT_TRUE(d.cluster_of.empty());
  ASSERT_EQ(d.features.shape(), nn::Shape({1, 256}));
  ASSERT_EQ(d.probs.shape(), nn::Shape({1, kNumClasses}));
  EXPECT_FLOAT_EQ(d.probs.data()[kBackground], det.config().unclustered_background_prob);
}

TEST(Detector, NonFinitePointsAreInNoClusterAndChangeNothingElse) {
  data::Scan clean;
  make_scene(clean);
  // Insert NaN / inf points at every 97th position.
  data::Scan dirty;
  std::vector<int32_t> clean_to_dirty;
  std::set<int32_t> bad;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < clean.size(); ++i) {
    if (i % 97 == 0) {
      bad.insert(static_cast<int32_t>(dirty.size()));
      if (i % 2 == 0) dirty.xyz.insert(dirty.xyz.end(), {nan, 1.0f, 0.0f});
      else dirty.xyz.insert(dirty.xyz.end(), {5.0f, -inf, inf});
    }
    clean_to_dirty.push_back(static_cast<int32_t>(dirty.size()));
    dirty.xyz.insert(dirty.xyz.end(), &clean.xyz[3 * i], &clean.xyz[3 * i] + 3);
  }
  dirty.xyz.insert(dirty.xyz.end(), {nan, nan, nan});
  bad.insert(static_cast<int32_t>(dirty.size() - 1));

  const Detector det({}, 7);
  const ScanDetection dc = det.detect(clean), dd = det.detect(dirty);
  ASSERT_EQ(dd.num_clusters(), dc.num_clusters());
  for (int32_t i : bad) {
    EXPECT_EQ(dd.cluster_of[i], -1);
    EXPECT_EQ(dd.row(i), dd.num_clusters());
    EXPECT_EQ(dd.ground[i], 0);
  }
  for (int64_t s = 0; s < dc.num_clusters(); ++s) {
    std::vector<int32_t> mapped;
    for (int32_t i : dc.clusters[s].indices) mapped.push_back(clean_to_dirty[i]);
    EXPECT_EQ(dd.clusters[s].indices, mapped) << "cluster " << s;
  }
  for (size_t i = 0; i < clean.size(); ++i) ASSERT_EQ(dd.ground[clean_to_dirty[i]], dc.ground[i]) << "point " << i;
  EXPECT_LT(max_abs_diff(dd.probs.data(), dc.probs.data(), dc.probs.numel()), 1e-6f);
  // Only non-finite points: no cluster, no crash.
  data::Scan all_bad;
  all_bad.xyz = {nan, 0, 0, inf, inf, inf};
  const ScanDetection db = det.detect(all_bad);
  EXPECT_EQ(db.num_clusters(), 0);
  EXPECT_EQ(db.row(0), 0);
  EXPECT_EQ(db.row(1), 0);
}

using DetectorFiles = roctomap::testing::TempDirTest;

// A weight file records the input frame it was trained with, and the
// detector runs in that frame; a file without the record runs in the
// configured one; an unknown record is an error naming the file.
TEST_F(DetectorFiles, TheWeightFileSetsTheInputFrame) {
  Detector trained({}, 11);
  nn::WeightsMeta meta;
  meta.architecture = trained.model().architecture();
  const std::string f = path("detector.h5");
  for (bool from_ground : {false, true}) {
    meta.attributes["input_normalisation"] = detector_input_attribute(from_ground);
    nn::save_weights(f, trained.store(), meta);
    EXPECT_EQ(Detector(f).config().z_from_ground, from_ground);
    DetectorConfig other;
    other.z_from_ground = !from_ground;
    EXPECT_EQ(Detector(f, other).config().z_from_ground, from_ground) << "the file wins over the configuration";
  }
  meta.attributes.erase("input_normalisation");
  nn::save_weights(f, trained.store(), meta);
  DetectorConfig centred;
  centred.z_from_ground = false;
  EXPECT_FALSE(Detector(f, centred).config().z_from_ground);
  EXPECT_TRUE(Detector(f).config().z_from_ground);
  meta.attributes["input_normalisation"] = "points in the sensor frame";
  nn::save_weights(f, trained.store(), meta);
  try {
    Detector d(f);
    ADD_FAILURE() << "loaded a detector of an unknown input frame";
  } catch (const nn::WeightsError& e) {
    EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("points in the sensor frame"), std::string::npos) << e.what();
  }
}

TEST_F(DetectorFiles, LoadsItsOwnWeightsAndRefusesAnotherArchitecture) {
  data::Scan scan;
  make_scene(scan);
  // Round trip: a detector loaded from another's weights detects the same.
  Detector trained({}, 11);
  const std::string good = path("detector.h5");
  nn::WeightsMeta meta;
  meta.architecture = trained.model().architecture();
  nn::save_weights(good, trained.store(), meta);
  const Detector loaded(good);
  const ScanDetection a = trained.detect(scan), b = loaded.detect(scan);
  EXPECT_EQ(max_abs_diff(a.probs.data(), b.probs.data(), a.probs.numel()), 0.0f);
  const Detector fresh({}, 12);
  EXPECT_GT(max_abs_diff(fresh.detect(scan).probs.data(), a.probs.data(), a.probs.numel()), 1e-4f)
      << "another seed should give another network";

  // A PointNet of other layer widths.
  nn::ParamStore store;
  nn::PointNetConfig other;
  other.point_mlp = {3, 64, 1024};
  nn::PointNet small(store, other);
  nn::Rng rng(1);
  small.init(rng);
  const std::string bad = path("small_pointnet.h5");
  meta.architecture = small.architecture();
  nn::save_weights(bad, store, meta);
  try {
    Detector d(bad);
    ADD_FAILURE() << "loaded weights of " << small.architecture();
  } catch (const nn::WeightsError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("architecture"), std::string::npos) << e.what();
  }
  // A missing file names itself too.
  try {
    Detector d(path("missing.h5"));
    ADD_FAILURE() << "loaded a missing file";
  } catch (const nn::WeightsError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5"), std::string::npos) << e.what();
  }
}
