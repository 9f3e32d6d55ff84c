// The Recurrent-OctoMap (Sec. III-C, III-D) through SemanticMap::integrate:
// Eq. 7 pooling against a per-point mean, napping against FusionLstm::step
// run by hand, occupancy against plain OctoMap, and the HDF5 round trip.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>
#include <vector>

#include "common/temp_dir_test.hpp"
#include "data/types.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"

namespace roctomap::mapping {
namespace {

using nn::Shape;
using nn::Tensor;

struct TinyLstm {
  nn::ParamStore store;
  nn::FusionLstm lstm;
  explicit TinyLstm(const nn::FusionLstmConfig& config = {}) : lstm(store, config) {
    nn::Rng rng(1);
    lstm.init(rng);
  }
};

Tensor randn(const Shape& s, nn::Rng& rng, float sd = 1.0f) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = sd * rng.normal();
  return t;
}

data::Scan make_scan(const std::vector<Eigen::Vector3f>& points) {
  data::Scan s;
  for (const auto& p : points) s.xyz.insert(s.xyz.end(), {p.x(), p.y(), p.z()});
  return s;
}

// A detection by hand: S clusters, cluster_of given, random features and
// normalised random probabilities per row.
ScanDetection make_detection(const std::vector<int32_t>& cluster_of, int S, nn::Rng& rng) {
  ScanDetection d;
  d.clusters.resize(S);
  d.cluster_of = cluster_of;
  d.ground.assign(cluster_of.size(), 0);
  d.features = randn(Shape{S + 1, 256}, rng);
  d.probs = Tensor::empty(Shape{S + 1, 4});
  for (int r = 0; r <= S; ++r) {
    float z = 0;
    for (int k = 0; k < 4; ++k) z += (d.probs.at(r * 4 + k) = 0.05f + rng.uniform());
    for (int k = 0; k < 4; ++k) d.probs.at(r * 4 + k) /= z;
  }
  return d;
}

// The world point exactly as integrate computes it.
Eigen::Vector3f to_world(const data::Pose& pose, const Eigen::Vector3f& p) {
  return (pose.linear() * p.cast<double>() + pose.translation()).cast<float>();
}

data::Pose make_pose(double yaw, const Eigen::Vector3d& t) {
  data::Pose pose = data::Pose::Identity();
  pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = t;
  return pose;
}

// n random points around the sensor, 2..r m away, z in [-1.5, 1.5].
std::vector<Eigen::Vector3f> random_points(size_t n, float r, nn::Rng& rng) {
  std::vector<Eigen::Vector3f> pts;
  for (size_t i = 0; i < n; ++i) {
    const float a = rng.uniform(0, 6.2831853f), d = rng.uniform(2, r);
    pts.emplace_back(d * std::cos(a), d * std::sin(a), rng.uniform(-1.5f, 1.5f));
  }
  return pts;
}

std::vector<float> row(const Tensor& t, int64_t r) {
  return std::vector<float>(t.data() + r * t.cols(), t.data() + (r + 1) * t.cols());
}

// One cell's FusionLstm step computed alone.
void lstm_step(const nn::FusionLstm& lstm, const std::vector<float>& x, std::vector<float>& h, std::vector<float>& c,
               std::vector<float>* probs = nullptr) {
  const auto& cfg = lstm.config();
  Tensor tx = Tensor::from(x, Shape{1, cfg.input});
  Tensor th = Tensor::from(h, Shape{cfg.num_layers, 1, cfg.hidden});
  Tensor tc = Tensor::from(c, Shape{cfg.num_layers, 1, cfg.hidden});
  Tensor tp = Tensor::zeros(Shape{1, cfg.num_classes});
  lstm.step(tx, th, tc, tp);
  h.assign(th.data(), th.data() + th.numel());
  c.assign(tc.data(), tc.data() + tc.numel());
  if (probs) probs->assign(tp.data(), tp.data() + tp.numel());
}

void expect_near(const std::vector<float>& a, const std::vector<float>& b, float tol, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  float worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  EXPECT_LE(worst, tol) << what << ": largest difference";
}

// Every leaf of a is in b with the same log-odds, and b has no other leaves.
void expect_same_tree(const octomap::OcTree& a, const octomap::OcTree& b) {
  EXPECT_EQ(a.getNumLeafNodes(), b.getNumLeafNodes());
  EXPECT_EQ(a.size(), b.size());
  size_t checked = 0;
  for (auto it = a.begin_leafs(); it != a.end_leafs(); ++it, ++checked) {
    const octomap::OcTreeNode* n = b.search(it.getKey(), it.getDepth());
    ASSERT_NE(n, nullptr) << "leaf " << it.getCoordinate();
    ASSERT_EQ(n->getLogOdds(), it->getLogOdds()) << "leaf " << it.getCoordinate();
  }
  EXPECT_GT(checked, 0u);
}

// ---------------------------------------------------------------- Eq. 7 pooling

TEST(SemanticMap, PoolingIsTheMeanOfEachCellsPointFeatures) {
  TinyLstm m;
  nn::Rng rng(2);
  SemanticMapConfig config;
  config.occupancy.max_range = 20.0;
  SemanticMap map(config, &m.lstm);
  // 3000 points in a 2 m cube (about 16 per cell), some in clusters, one NaN
  // and one beyond max_range.
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 3000; ++i) pts.emplace_back(6 + rng.uniform(0, 2), -1 + rng.uniform(0, 2), rng.uniform(-1, 1));
  pts.emplace_back(NAN, 1, 1);
  pts.emplace_back(30, 0, 0);
  std::vector<int32_t> cluster_of(pts.size());
  for (auto& c : cluster_of) c = static_cast<int32_t>(rng.below(4)) - 1;  // -1 (background), 0, 1, 2
  const ScanDetection det = make_detection(cluster_of, 3, rng);
  const data::Pose pose = make_pose(0.3, {1.0, -2.0, 0.5});
  const data::Scan scan = make_scan(pts);
  const ScanObservations& obs = map.integrate(scan, pose, det, 10.0, 7);

  // Reference: per cell key, the sum of the points' rows.
  octomap::OcTree ref(config.occupancy.resolution);
  std::map<uint64_t, std::pair<std::vector<double>, int>> sums;
  for (size_t i = 0; i < pts.size() - 2; ++i) {
    const Eigen::Vector3f w = to_world(pose, pts[i]);
    const uint64_t k = OccupancyMap::pack(ref.coordToKey(octomap::point3d(w.x(), w.y(), w.z())));
    auto& [sum, count] = sums[k];
    sum.resize(260, 0.0);
    const int32_t r = det.row(i);
    for (int j = 0; j < 256; ++j) sum[j] += det.features.at(r * 256 + j);
    for (int j = 0; j < 4; ++j) sum[256 + j] += det.probs.at(r * 4 + j);
    ++count;
  }
  ASSERT_EQ(obs.keys.size(), sums.size()) << "one observation per observed cell";
  EXPECT_EQ(std::accumulate(obs.points.begin(), obs.points.end(), 0), 3000);
  EXPECT_EQ(obs.time, 10.0);
  EXPECT_EQ(obs.frame, 7);
  float worst = 0;
  for (size_t c = 0; c < obs.keys.size(); ++c) {
    const auto it = sums.find(OccupancyMap::pack(obs.keys[c]));
    ASSERT_NE(it, sums.end());
    const auto& [sum, count] = it->second;
    EXPECT_EQ(obs.points[c], count);
    for (int j = 0; j < 256; ++j) worst = std::max(worst, float(std::abs(obs.features.at(c * 256 + j) - sum[j] / count)));
    for (int j = 0; j < 4; ++j) worst = std::max(worst, float(std::abs(obs.probs.at(c * 4 + j) - sum[256 + j] / count)));
  }
  EXPECT_LT(worst, 1e-5f);
  EXPECT_EQ(map.num_cells(), sums.size());
}

// ---------------------------------------------------------------- napping inside integrate

// Three points in one cell (and nothing else), observed by cluster 0.
struct OneCell {
  data::Scan scan = make_scan({{5.05f, 0.05f, 0.05f}, {5.1f, 0.1f, 0.1f}, {5.15f, 0.15f, 0.12f}});
  data::Scan elsewhere = make_scan({{-5.1f, 3.1f, 0.1f}});
  octomap::OcTreeKey key = octomap::OcTree(0.4).coordToKey(octomap::point3d(5.1f, 0.1f, 0.1f));
};

// The state of the cell after observations at frames 0 and f (scans of other
// cells in between), and the two references: continued and reset.
struct NapCase {
  std::vector<float> h, c, h_kept, c_kept, h_reset, c_reset;
};

NapCase run_nap_case(FusionType type, const Mntd& mntd, int64_t f) {
  TinyLstm m;
  nn::Rng rng(11);
  SemanticMapConfig config;
  config.fusion = type;
  config.mntd = mntd;
  config.state_precision = StatePrecision::kF32;  // against fp32 references (16 bits: test_map_precision.cpp)
  SemanticMap map(config, &m.lstm);
  OneCell cell;
  const ScanDetection d0 = make_detection({0, 0, 0}, 1, rng), df = make_detection({0, 0, 0}, 1, rng);
  const ScanDetection other = make_detection({-1}, 0, rng);
  const data::Pose I = data::Pose::Identity();
  map.integrate(cell.scan, I, d0, 0.0, 0);
  for (int64_t g = 1; g < f; ++g) map.integrate(cell.elsewhere, I, other, 0.1 * g, g);
  map.integrate(cell.scan, I, df, 0.1 * f, f);
  NapCase r;
  EXPECT_TRUE(map.cell_state(cell.key, &r.h, &r.c));
  const std::vector<float> zero(2 * 128, 0.0f);
  r.h_kept = zero, r.c_kept = zero;
  lstm_step(m.lstm, row(d0.features, 0), r.h_kept, r.c_kept);
  lstm_step(m.lstm, row(df.features, 0), r.h_kept, r.c_kept);
  r.h_reset = zero, r.c_reset = zero;
  lstm_step(m.lstm, row(df.features, 0), r.h_reset, r.c_reset);
  return r;
}

TEST(SemanticMap, NapResetsBeyondMntdFrames) {
  const NapCase r = run_nap_case(FusionType::kNap, Mntd::frames(1), 3);  // napped 2 > 1
  expect_near(r.h, r.h_reset, 1e-6f, "h");
  expect_near(r.c, r.c_reset, 1e-6f, "c");
}

TEST(SemanticMap, NapKeepsWithinMntdFrames) {
  const NapCase r = run_nap_case(FusionType::kNap, Mntd::frames(2), 3);  // napped 2 <= 2
  expect_near(r.h, r.h_kept, 1e-6f, "h");
  expect_near(r.c, r.c_kept, 1e-6f, "c");
  // The two references really differ.
  float d = 0;
  for (size_t i = 0; i < r.h.size(); ++i) d = std::max(d, std::abs(r.h_kept[i] - r.h_reset[i]));
  EXPECT_GT(d, 1e-3f);
}

TEST(SemanticMap, NapBySecondsUsesTheScanTimes) {
  // Frames 0 and 3 at 0.0 s and 0.3 s.
  const NapCase keep = run_nap_case(FusionType::kNap, Mntd::seconds(0.3), 3);
  expect_near(keep.h, keep.h_kept, 1e-6f, "h (0.3 s)");
  const NapCase reset = run_nap_case(FusionType::kNap, Mntd::seconds(0.25), 3);
  expect_near(reset.h, reset.h_reset, 1e-6f, "h (0.25 s)");
}

TEST(SemanticMap, PlainLstmResetsAfterOneMissedFrame) {
  const NapCase next = run_nap_case(FusionType::kLstm, Mntd::infinite(), 1);
  expect_near(next.h, next.h_kept, 1e-6f, "h (consecutive frames)");
  expect_near(next.c, next.c_kept, 1e-6f, "c (consecutive frames)");
  const NapCase missed = run_nap_case(FusionType::kLstm, Mntd::infinite(), 2);
  expect_near(missed.h, missed.h_reset, 1e-6f, "h (one frame missed)");
  expect_near(missed.c, missed.c_reset, 1e-6f, "c (one frame missed)");
}

TEST(SemanticMap, CellsReportProbsLabelTimesAndOccupancy) {
  TinyLstm m;
  nn::Rng rng(12);
  SemanticMap map(SemanticMapConfig{}, &m.lstm);
  OneCell cell;
  const ScanDetection d = make_detection({0, 0, 0}, 1, rng);
  map.integrate(cell.scan, data::Pose::Identity(), d, 5.5, 3);
  std::vector<float> h(256, 0.0f), c(256, 0.0f), probs;
  lstm_step(m.lstm, row(d.features, 0), h, c, &probs);
  const auto cells = map.cells();
  ASSERT_EQ(cells.size(), 1u);
  const CellView& v = cells[0];
  EXPECT_EQ(v.key, cell.key);
  EXPECT_NEAR(v.centre.x(), 5.0, 1e-6);
  EXPECT_NEAR(v.centre.y(), 0.2, 1e-6);
  EXPECT_NEAR(v.centre.z(), 0.2, 1e-6);
  EXPECT_NEAR(v.occupancy, 0.7, 1e-6);  // one hit
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(v.probs[k], probs[k], 1e-6);
  EXPECT_EQ(v.label, std::max_element(probs.begin(), probs.end()) - probs.begin());
  EXPECT_EQ(v.last_time, 5.5);
  EXPECT_EQ(v.last_frame, 3);
  EXPECT_EQ(v.observations, 1);
}

// A cell freed by later rays keeps its payload; its occupancy drops.
TEST(SemanticMap, FreedCellsKeepTheirPayload) {
  TinyLstm m;
  nn::Rng rng(13);
  SemanticMapConfig config;
  config.occupancy.retention_s = 0;
  SemanticMap map(config, &m.lstm);
  OneCell cell;
  map.integrate(cell.scan, data::Pose::Identity(), make_detection({0, 0, 0}, 1, rng), 0.0, 0);
  const data::Scan behind = make_scan({{9.1f, 0.1f, 0.1f}});  // the ray passes through the cell
  for (int i = 1; i <= 5; ++i) map.integrate(behind, data::Pose::Identity(), make_detection({-1}, 0, rng), i, i);
  bool found = false;
  for (const auto& v : map.cells()) {
    if (v.key != cell.key) continue;
    found = true;
    EXPECT_LT(v.occupancy, 0.5f);
    EXPECT_EQ(v.observations, 1);
    EXPECT_EQ(v.last_frame, 0);
  }
  EXPECT_TRUE(found);
  std::vector<float> h;
  EXPECT_TRUE(map.cell_state(cell.key, &h, nullptr));
}

TEST(SemanticMap, BayesFusesTheAveragedProbabilities) {
  nn::Rng rng(14);
  SemanticMapConfig config;
  config.fusion = FusionType::kBayes;
  SemanticMap map(config, nullptr);
  OneCell cell;
  // Points from two clusters: the observation is the mean of their probabilities.
  const ScanDetection d0 = make_detection({0, 1, 1}, 2, rng), d1 = make_detection({-1, -1, 0}, 1, rng);
  map.integrate(cell.scan, data::Pose::Identity(), d0, 0, 0);
  map.integrate(cell.scan, data::Pose::Identity(), d1, 1e6, 1000);
  double post[4], z = 0;
  for (int k = 0; k < 4; ++k) {
    const double o0 = (d0.probs.at(k) + 2 * d0.probs.at(4 + k)) / 3;
    const double o1 = (2 * d1.probs.at(4 + k) + d1.probs.at(k)) / 3;
    z += (post[k] = o0 * o1);
  }
  const auto cells = map.cells();
  ASSERT_EQ(cells.size(), 1u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(cells[0].probs[k], post[k] / z, 1e-6);
  EXPECT_FALSE(map.cell_state(cell.key, nullptr, nullptr));
}

TEST(SemanticMap, BatchedFusionEqualsPerCellSteps) {
  TinyLstm m;
  nn::Rng rng(15);
  SemanticMapConfig config;
  config.state_precision = StatePrecision::kF32;
  SemanticMap map(config, &m.lstm);
  const auto pts = random_points(4000, 15, rng);
  std::vector<int32_t> cluster_of(pts.size());
  for (auto& c : cluster_of) c = static_cast<int32_t>(rng.below(9)) - 1;
  const ScanDetection det = make_detection(cluster_of, 8, rng);
  const ScanObservations& obs = map.integrate(make_scan(pts), data::Pose::Identity(), det, 0, 0);
  ASSERT_GT(obs.keys.size(), 300u);  // more than one block of the batched step
  float worst = 0;
  for (size_t c = 0; c < obs.keys.size(); ++c) {
    std::vector<float> h(256, 0.0f), cs(256, 0.0f), mh, mc;
    lstm_step(m.lstm, row(obs.features, c), h, cs);
    ASSERT_TRUE(map.cell_state(obs.keys[c], &mh, &mc));
    for (int j = 0; j < 256; ++j) worst = std::max({worst, std::abs(h[j] - mh[j]), std::abs(cs[j] - mc[j])});
  }
  EXPECT_LT(worst, 1e-5f);
}

TEST(SemanticMap, RefusesADetectionOfAnotherScanAndAMissingLstm) {
  TinyLstm m;
  nn::Rng rng(18);
  SemanticMap map(SemanticMapConfig{}, &m.lstm);
  OneCell cell;
  EXPECT_THROW(map.integrate(cell.scan, data::Pose::Identity(), make_detection({0, 0}, 1, rng), 0, 0),
               std::invalid_argument);  // 2 points for 3
  ScanDetection wide = make_detection({0, 0, 0}, 1, rng);
  wide.features = Tensor::zeros(Shape{2, 128});
  EXPECT_THROW(map.integrate(cell.scan, data::Pose::Identity(), wide, 0, 0), std::invalid_argument);
  EXPECT_EQ(map.num_cells(), 0u);
  SemanticMapConfig lstm_config;
  lstm_config.fusion = FusionType::kLstm;
  EXPECT_THROW(SemanticMap(lstm_config, nullptr), std::invalid_argument);
}

// ---------------------------------------------------------------- occupancy against OctoMap

TEST(SemanticMap, OccupancyWithoutRetentionEqualsOctomapInsertPointCloud) {
  TinyLstm m;
  nn::Rng rng(16);
  SemanticMapConfig config;
  config.occupancy.retention_s = 0;
  config.occupancy.max_range = 12.0;
  SemanticMap map(config, &m.lstm);
  octomap::OcTree ref(config.occupancy.resolution);
  for (int s = 0; s < 4; ++s) {
    auto pts = random_points(3000, 15, rng);  // some beyond max_range
    pts.emplace_back(NAN, 0, 0);
    const data::Pose pose = make_pose(0.4 * s, {0.7 * s, -0.3 * s, 0.1 * s});
    const ScanDetection det = make_detection(std::vector<int32_t>(pts.size(), -1), 0, rng);
    map.integrate(make_scan(pts), pose, det, s, s);
    octomap::Pointcloud cloud;
    for (const auto& p : pts) {
      if (!std::isfinite(p.x())) continue;
      const Eigen::Vector3f w = to_world(pose, p);
      cloud.push_back(w.x(), w.y(), w.z());
    }
    const auto& t = pose.translation();
    ref.insertPointCloud(cloud, octomap::point3d(t.x(), t.y(), t.z()), config.occupancy.max_range, false, false);
  }
  expect_same_tree(ref, map.occupancy().tree());
  for (const auto& v : map.cells()) {
    const octomap::OcTreeNode* n = ref.search(v.key);
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(v.occupancy, static_cast<float>(n->getOccupancy()));
  }
}

// ---------------------------------------------------------------- save / load

class SemanticMapFile : public testing::TempDirTest {};

struct Scans {
  std::vector<data::Scan> scans;
  std::vector<ScanDetection> detections;
  std::vector<data::Pose> poses;
};

Scans make_scans(int n, uint64_t seed) {
  nn::Rng rng(seed);
  Scans s;
  for (int i = 0; i < n; ++i) {
    const auto pts = random_points(1500, 12, rng);
    std::vector<int32_t> cluster_of(pts.size());
    for (auto& c : cluster_of) c = static_cast<int32_t>(rng.below(5)) - 1;
    s.scans.push_back(make_scan(pts));
    s.detections.push_back(make_detection(cluster_of, 4, rng));
    s.poses.push_back(make_pose(0.2 * i, {0.5 * i, 0.2 * i, 0}));
  }
  return s;
}

void expect_same_map(const SemanticMap& a, const SemanticMap& b) {
  const auto ca = a.cells(), cb = b.cells();
  ASSERT_EQ(ca.size(), cb.size());
  for (size_t i = 0; i < ca.size(); ++i) {
    ASSERT_EQ(ca[i].key, cb[i].key);
    EXPECT_EQ(ca[i].centre, cb[i].centre);
    EXPECT_EQ(ca[i].occupancy, cb[i].occupancy);
    EXPECT_EQ(ca[i].label, cb[i].label);
    EXPECT_EQ(ca[i].probs, cb[i].probs);  // bit-exact
    EXPECT_EQ(ca[i].last_time, cb[i].last_time);
    EXPECT_EQ(ca[i].last_frame, cb[i].last_frame);
    EXPECT_EQ(ca[i].observations, cb[i].observations);
    std::vector<float> ha, ca_, hb, cb_;
    const bool sa = a.cell_state(ca[i].key, &ha, &ca_), sb = b.cell_state(cb[i].key, &hb, &cb_);
    ASSERT_EQ(sa, sb);
    EXPECT_EQ(ha, hb);
    EXPECT_EQ(ca_, cb_);
  }
  expect_same_tree(a.occupancy().tree(), b.occupancy().tree());
}

void round_trip(const std::string& path, FusionType type) {
  TinyLstm m;
  SemanticMapConfig config;
  config.fusion = type;
  config.mntd = Mntd::parse("3f");
  config.occupancy.retention_s = 0.5;
  config.occupancy.resolution = 0.5;
  config.bayes_min_prob = 1e-3f;
  const nn::FusionLstm* lstm = type == FusionType::kBayes ? nullptr : &m.lstm;
  SemanticMap map(config, lstm);
  const Scans s = make_scans(4, 21);
  for (int i = 0; i < 3; ++i) map.integrate(s.scans[i], s.poses[i], s.detections[i], 0.2 * i, i);
  map.save(path);
  std::unique_ptr<SemanticMap> loaded = SemanticMap::load(path, lstm);
  EXPECT_EQ(loaded->config().fusion, type);
  EXPECT_EQ(loaded->config().mntd.str(), "3f");
  EXPECT_EQ(loaded->config().bayes_min_prob, 1e-3f);
  EXPECT_EQ(loaded->occupancy().config().resolution, 0.5);
  EXPECT_EQ(loaded->occupancy().config().retention_s, 0.5);
  EXPECT_EQ(loaded->num_cells(), map.num_cells());
  expect_same_map(map, *loaded);
  // Both continue identically, retention included.
  const ScanObservations& oa = map.integrate(s.scans[3], s.poses[3], s.detections[3], 0.6, 3);
  const ScanObservations& ob = loaded->integrate(s.scans[3], s.poses[3], s.detections[3], 0.6, 3);
  EXPECT_EQ(oa.keys, ob.keys);
  expect_same_map(map, *loaded);
}

TEST_F(SemanticMapFile, RoundTripIsBitExactNap) { round_trip(path("nap.h5"), FusionType::kNap); }
TEST_F(SemanticMapFile, RoundTripIsBitExactLstm) { round_trip(path("lstm.h5"), FusionType::kLstm); }
TEST_F(SemanticMapFile, RoundTripIsBitExactBayes) { round_trip(path("bayes.h5"), FusionType::kBayes); }

TEST_F(SemanticMapFile, EmptyMapRoundTrips) {
  TinyLstm m;
  SemanticMap map(SemanticMapConfig{}, &m.lstm);
  map.save(path("empty.h5"));
  const auto loaded = SemanticMap::load(path("empty.h5"), &m.lstm);
  EXPECT_EQ(loaded->num_cells(), 0u);
  EXPECT_EQ(loaded->config().mntd.str(), "1d");
}

// load() refuses `file` (`what` describes it) with a DataError naming the
// file and, when given, saying `phrase`.
void expect_data_error(const std::string& file, const nn::FusionLstm* lstm, const std::string& what,
                       const std::string& phrase = "") {
  try {
    SemanticMap::load(file, lstm);
    ADD_FAILURE() << "loaded " << what;
  } catch (const data::DataError& e) {
    EXPECT_EQ(e.path(), file) << what;
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << what << ": " << e.what();
  }
}

// A map of two scans (seed picks them) with fp32 states, saved to `file`.
std::unique_ptr<SemanticMap> saved_map(const nn::FusionLstm* lstm, uint64_t seed, const std::string& file) {
  SemanticMapConfig config;
  config.state_precision = StatePrecision::kF32;
  auto map = std::make_unique<SemanticMap>(config, lstm);
  const Scans s = make_scans(2, seed);
  for (int i = 0; i < 2; ++i) map->integrate(s.scans[i], s.poses[i], s.detections[i], i, i);
  map->save(file);
  return map;
}

TEST_F(SemanticMapFile, RefusesBadFilesNamingThem) {
  TinyLstm m;
  const std::string good = path("good.h5");
  const auto map = saved_map(&m.lstm, 22, good);

  expect_data_error(path("missing.h5"), &m.lstm, "a missing file");

  // Truncated: the first half of a good file.
  const auto size = std::filesystem::file_size(good);
  std::filesystem::copy_file(good, path("truncated.h5"));
  std::filesystem::resize_file(path("truncated.h5"), size / 2);
  expect_data_error(path("truncated.h5"), &m.lstm, "a truncated file");

  // Not HDF5 at all.
  std::ofstream(path("text.h5")) << "format_version: 1\n";
  expect_data_error(path("text.h5"), &m.lstm, "a text file");

  // Another program's HDF5 file.
  {
    const hid_t f = H5Fcreate(path("foreign.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(f, "format_version", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    const int64_t one = 1;
    H5Awrite(a, H5T_NATIVE_INT64, &one);
    H5Aclose(a);
    H5Sclose(space);
    H5Fclose(f);
  }
  expect_data_error(path("foreign.h5"), &m.lstm, "a foreign HDF5 file");

  // Another format version.
  std::filesystem::copy_file(good, path("version.h5"));
  {
    const hid_t f = H5Fopen(path("version.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Adelete(f, "format_version");
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(f, "format_version", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    const int64_t v = 99;
    H5Awrite(a, H5T_NATIVE_INT64, &v);
    H5Aclose(a);
    H5Sclose(space);
    H5Fclose(f);
  }
  expect_data_error(path("version.h5"), &m.lstm, "format version 99");

  // A fusion LSTM of another architecture.
  nn::FusionLstmConfig small;
  small.hidden = 64;
  TinyLstm other(small);
  expect_data_error(good, &other.lstm, "another LSTM");

  // The good file still loads.
  EXPECT_EQ(SemanticMap::load(good, &m.lstm)->num_cells(), map->num_cells());
}

// A damaged value in an otherwise well-formed map file is refused naming the
// cell, rather than loaded as a wrong map.
TEST_F(SemanticMapFile, RefusesDamagedValues) {
  TinyLstm m;
  const std::string good = path("good.h5");
  saved_map(&m.lstm, 23, good);
  // Overwrites element 0 of a dataset in a copy of the good file.
  auto damaged = [&](const std::string& name, const char* dataset, hid_t type, const void* value) {
    const std::string p = path(name);
    std::filesystem::copy_file(good, p);
    const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    const hsize_t start[4] = {0, 0, 0, 0}, one[4] = {1, 1, 1, 1};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, one, nullptr);
    const hid_t mem = H5Screate(H5S_SCALAR);
    EXPECT_GE(H5Dwrite(d, type, mem, space, H5P_DEFAULT, value), 0) << dataset;
    H5Sclose(mem);
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
    return p;
  };
  const uint64_t big_key = uint64_t{1} << 50;
  const float two = 2.0f, nan = std::numeric_limits<float>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const int64_t negative = -1;
  const uint8_t junk = 'X';
  expect_data_error(damaged("key.h5", "/cells/keys", H5T_NATIVE_UINT64, &big_key), &m.lstm, "key", "is not an OcTree key");
  expect_data_error(damaged("prob.h5", "/cells/probs", H5T_NATIVE_FLOAT, &two), &m.lstm, "prob", "are not in [0, 1]");
  expect_data_error(damaged("time.h5", "/cells/last_time", H5T_NATIVE_DOUBLE, &inf), &m.lstm, "time", "non-finite time");
  expect_data_error(damaged("count.h5", "/cells/observations", H5T_NATIVE_INT64, &negative), &m.lstm, "count",
                    "negative observation count");
  expect_data_error(damaged("state.h5", "/cells/state", H5T_NATIVE_FLOAT, &nan), &m.lstm, "state", "is not finite");
  expect_data_error(damaged("tree.h5", "/occupancy/tree", H5T_NATIVE_UINT8, &junk), &m.lstm, "tree", "bad occupancy tree");
  expect_data_error(damaged("retention.h5", "/occupancy/retention_keys", H5T_NATIVE_UINT64, &big_key), &m.lstm,
                    "retention key", "is not an OcTree key");
}

// ---------------------------------------------------------------- memory and time

// A 32-beam scan of 57,600 points (a ring of walls at 18-25 m and the ground),
// 20 clusters: prints the payload per cell, the map's bytes and the timings.
TEST(SemanticMap, ReportsMemoryAndTimings) {
  TinyLstm m;
  nn::Rng rng(17);
  SemanticMap map(SemanticMapConfig{}, &m.lstm);
  std::vector<Eigen::Vector3f> pts;
  std::vector<int32_t> cluster_of;
  for (int b = 0; b < 32; ++b) {
    const float elev = (-30.67f + 1.33f * b) * 3.14159265f / 180;
    for (int a = 0; a < 1800; ++a) {
      const float az = a * 6.2831853f / 1800;
      const float wall = 18 + 7 * std::abs(std::sin(3 * az));
      float r = wall;
      if (elev < 0) r = std::min(wall, 1.8f / std::sin(-elev));
      pts.emplace_back(r * std::cos(elev) * std::cos(az), r * std::cos(elev) * std::sin(az), r * std::sin(elev));
      cluster_of.push_back(a % 90 < 4 ? a / 90 : -1);
    }
  }
  ScanTimings t, sum;
  const int scans = 5;
  size_t observed = 0;
  for (int s = 0; s < scans; ++s) {
    const ScanDetection det = make_detection(cluster_of, 20, rng);
    observed = map.integrate(make_scan(pts), make_pose(0.01 * s, {0.3 * s, 0, 0}), det, 0.1 * s, s, &t).keys.size();
    if (s == 0) continue;  // first scan warms the buffers
    sum.transform_ms += t.transform_ms, sum.insert_ms += t.insert_ms, sum.pooling_ms += t.pooling_ms;
    sum.fusion_ms += t.fusion_ms, sum.total_ms += t.total_ms;
  }
  const double k = 1.0 / (scans - 1);
  std::cout << "cells " << map.num_cells() << ", observed per scan " << observed << ", payload "
            << map.payload_bytes_per_cell() << " B/cell, memory_bytes " << map.memory_bytes() << " ("
            << map.memory_bytes() / map.num_cells() << " B/cell, tree " << map.occupancy().memory_bytes() << ")\n"
            << "per scan (ms): transform " << sum.transform_ms * k << ", insert " << sum.insert_ms * k << ", pooling "
            << sum.pooling_ms * k << ", fusion " << sum.fusion_ms * k << ", total " << sum.total_ms * k << "\n";
  // State 2 x 2 x 128 values in the default precision, then probs, key, time, frame, count.
  EXPECT_EQ(map.payload_bytes_per_cell(), 512u * state_value_bytes(SemanticMapConfig{}.state_precision) + 16u + 32u);
  EXPECT_GT(map.memory_bytes(), map.num_cells() * map.payload_bytes_per_cell());
  EXPECT_EQ(t.insertion.point_key.size(), 0u);
  EXPECT_GT(t.insertion.occupied_updates, 0);
}

// A follower map fed another map's observations ends with the same payload as
// a map that integrates the scans itself with the follower's fusion.
TEST(SemanticMap, FuseOfAnotherMapsObservationsEqualsIntegrate) {
  TinyLstm m;
  const Scans s = make_scans(4, 5);
  for (const FusionType type : {FusionType::kNap, FusionType::kLstm, FusionType::kBayes}) {
    SemanticMapConfig lead_config, own_config;
    lead_config.fusion = FusionType::kBayes;  // the lead's fusion does not matter
    own_config.fusion = type;
    own_config.mntd = Mntd::parse("1f");
    SemanticMap lead(lead_config, nullptr), own(own_config, &m.lstm), follower(own_config, &m.lstm);
    lead.pool_input_gates_for(&m.lstm);  // as run_infer does when an LSTM map follows a Bayes map
    for (int i = 0; i < 4; ++i) {
      const int64_t frame = i == 3 ? 5 : i;  // a gap: frames 3 and 4 unobserved
      const ScanObservations& obs = lead.integrate(s.scans[i], s.poses[i], s.detections[i], 0.1 * frame, frame);
      follower.fuse(obs);
      own.integrate(s.scans[i], s.poses[i], s.detections[i], 0.1 * frame, frame);
    }
    const auto a = own.cells(), b = follower.cells();
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].key, b[i].key);
      EXPECT_EQ(a[i].probs, b[i].probs) << fusion_type_name(type);
      EXPECT_EQ(a[i].last_frame, b[i].last_frame);
      EXPECT_EQ(a[i].observations, b[i].observations);
    }
    EXPECT_EQ(follower.occupancy().tree().size(), 0u);  // the follower keeps no occupancy
  }
}

// The mixtures integrate hands the fusion: per cell its distinct detector
// rows, weights summing to one, and mixing the detector's features with them
// gives the cell's pooled feature.
TEST(SemanticMap, RowMixturesRebuildThePooledFeatures) {
  TinyLstm m;
  const Scans s = make_scans(2, 9);
  SemanticMapConfig config;
  SemanticMap map(config, &m.lstm);
  for (int i = 0; i < 2; ++i) {
    const ScanObservations& obs = map.integrate(s.scans[i], s.poses[i], s.detections[i], 0.1 * i, i);
    const Tensor& f = s.detections[i].features;
    ASSERT_EQ(obs.mix_count.size(), obs.keys.size());
    ASSERT_EQ(obs.row_gates.rows(), f.rows());
    size_t mixed_cells = 0;
    for (size_t c = 0; c < obs.keys.size(); ++c) {
      std::vector<float> x(256, 0.0f);
      float total = 0;
      const int32_t k0 = obs.mix_begin[c];
      ASSERT_GE(obs.mix_count[c], 1);
      mixed_cells += obs.mix_count[c] > 1;
      for (int32_t k = k0; k < k0 + obs.mix_count[c]; ++k) {
        if (k > k0) {
          EXPECT_LT(obs.mix_row[k - 1], obs.mix_row[k]);  // distinct rows, in order
        }
        total += obs.mix_weight[k];
        for (int j = 0; j < 256; ++j) x[j] += obs.mix_weight[k] * f.at(obs.mix_row[k] * 256 + j);
      }
      EXPECT_NEAR(total, 1.0f, 1e-6f);
      expect_near(x, row(obs.features, static_cast<int64_t>(c)), 1e-5f, "cell feature");
    }
    EXPECT_GT(mixed_cells, 10u);  // cells holding several clusters are tested too
  }
}

// A lead that pools no input products for the follower's LSTM: the follower
// steps from the pooled features instead, which is the same up to rounding.
TEST(SemanticMap, FollowerStepsFromFeaturesWhenNoInputGatesWerePooledForItsLstm) {
  TinyLstm m;
  const Scans s = make_scans(4, 5);
  SemanticMapConfig lead_config, own_config;
  lead_config.fusion = FusionType::kBayes;
  own_config.fusion = FusionType::kNap;
  own_config.state_precision = StatePrecision::kF32;
  SemanticMap lead(lead_config, nullptr), own(own_config, &m.lstm), follower(own_config, &m.lstm);
  for (int i = 0; i < 4; ++i) {
    const ScanObservations& obs = lead.integrate(s.scans[i], s.poses[i], s.detections[i], 0.1 * i, i);
    EXPECT_EQ(obs.input_gates_of, nullptr);
    follower.fuse(obs);
    const ScanObservations& own_obs = own.integrate(s.scans[i], s.poses[i], s.detections[i], 0.1 * i, i);
    EXPECT_EQ(own_obs.input_gates_of, &m.lstm);
    EXPECT_EQ(own_obs.mix_count.size(), own_obs.keys.size());
  }
  const auto a = own.cells(), b = follower.cells();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 100u);
  float worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].key, b[i].key);
    for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(a[i].probs[k] - b[i].probs[k]));
    std::vector<float> ha, ca, hb, cb;
    ASSERT_TRUE(own.cell_state(a[i].key, &ha, &ca));
    ASSERT_TRUE(follower.cell_state(b[i].key, &hb, &cb));
    expect_near(ha, hb, 1e-4f, "h");
    expect_near(ca, cb, 1e-4f, "c");
  }
  EXPECT_LT(worst, 1e-5f);
}

}  // namespace
}  // namespace roctomap::mapping
