// The odometry library: SE(3), the voxel hash map against brute force, one
// ICP step by hand, a known rigid transform recovered, the adaptive
// threshold, deskew, the whole pipeline on a ray-cast drive, and the metrics
// against hand-computed cases.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "odometry/adaptive_threshold.hpp"
#include "odometry/lidar_odometry.hpp"
#include "odometry/metrics.hpp"
#include "odometry/preprocess.hpp"
#include "odometry/registration.hpp"
#include "odometry/se3.hpp"
#include "odometry/voxel_hash_map.hpp"
#include "odometry/yaw_search.hpp"
#include "odometry/synthetic_scene.hpp"

namespace roctomap::odometry {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Pose make_pose(double x, double y, double z, double yaw_deg, double pitch_deg = 0, double roll_deg = 0) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  T.linear() = (Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

TEST(Se3, ExpLogRoundTrip) {
  for (const Pose& T : {make_pose(1, -2, 0.5, 30, 5, -3), make_pose(0, 0, 0, 0), make_pose(0.1, 0, 0, 179)}) {
    const Pose back = se3_exp(se3_log(T));
    EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-9);
  }
  // A pure translation's log is the translation itself.
  const Vector6d xi = se3_log(make_pose(1, 2, 3, 0));
  EXPECT_NEAR(xi[0], 1, 1e-12);
  EXPECT_NEAR(xi[2], 3, 1e-12);
  EXPECT_NEAR(xi.tail<3>().norm(), 0, 1e-12);
  EXPECT_NEAR(rotation_angle(make_pose(0, 0, 0, 40)), 40 * kDeg, 1e-12);
}

TEST(VoxelHashMap, NearestNeighbourMatchesBruteForceWithinAVoxel) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5, 5);
  std::vector<Eigen::Vector3d> pts(2000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  VoxelHashMap map(1.0, 100.0, 1000);
  map.add_points(pts);
  EXPECT_EQ(map.points().size(), pts.size());
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d query(u(rng), u(rng), u(rng));
    double best = 1e9;
    for (const auto& p : pts) best = std::min(best, (p - query).norm());
    const Neighbor n = map.closest_neighbor(query);
    if (best <= 1.0) {
      EXPECT_NEAR(n.distance, best, 1e-12) << "query " << query.transpose();  // exact within a voxel
    }
    EXPECT_GE(n.distance, best - 1e-12);
  }
  EXPECT_TRUE(std::isinf(map.closest_neighbor({50, 50, 50}).distance));
}

TEST(VoxelHashMap, CapsPointsPerVoxelAndDropsFarVoxels) {
  VoxelHashMap map(1.0, 10.0, 3);
  std::vector<Eigen::Vector3d> same(10, Eigen::Vector3d(0.5, 0.5, 0.5));
  map.add_points(same);
  EXPECT_EQ(map.points().size(), 3u);
  const std::vector<Eigen::Vector3d> far{{20.5, 0, 0}, {5.5, 0, 0}};
  map.update(far, Pose::Identity());  // sensor at the origin: the voxel at 20 m goes
  EXPECT_EQ(map.num_voxels(), 2u);
  EXPECT_TRUE(std::isinf(map.closest_neighbor({20.5, 0, 0}).distance));
}

TEST(Preprocess, VoxelDownsampleAndCrop) {
  const std::vector<Eigen::Vector3d> pts{{0.1, 0.1, 0.1}, {0.2, 0.3, 0.4}, {1.5, 0, 0}, {0.2, 0, 0}, {200, 0, 0}};
  std::vector<Eigen::Vector3d> out;
  voxel_downsample(pts, 1.0, out);
  ASSERT_EQ(out.size(), 3u);  // first of voxel (0,0,0), (1,0,0), (200,0,0)
  EXPECT_EQ(out[0], pts[0]);
  crop_range(pts, 0.3, 100, out);
  EXPECT_EQ(out.size(), 2u);  // 0.54 m and 1.5 m
}

TEST(Preprocess, DeskewMovesEachPointByItsShareOfTheMotion) {
  const Pose delta = make_pose(1.0, 0, 0, 10);
  const std::vector<Eigen::Vector3d> pts{{5, 0, 0}, {0, 5, 0}, {-5, 0, 0}};
  const std::vector<double> times{0.0, 0.5, 1.0};
  std::vector<Eigen::Vector3d> out;
  deskew(pts, times, delta, out);
  EXPECT_LT((out[1] - pts[1]).norm(), 1e-12);  // the middle of the sweep stays
  const Pose half = se3_exp(0.5 * se3_log(delta));
  EXPECT_LT((out[2] - half * pts[2]).norm(), 1e-12);
  EXPECT_LT((out[0] - half.inverse() * pts[0]).norm(), 1e-12);
}

TEST(Registration, OneGaussNewtonStepUndoesAPureTranslation) {
  // Map points 0.8 m apart; the source is the map shifted by t (far less
  // than the spacing, so every pair is exact). All residuals equal t and
  // J (t, 0) = t, so the normal equations give dx = (-t, 0) in one step.
  std::vector<Eigen::Vector3d> grid;
  for (int x = 0; x < 6; ++x)
    for (int y = 0; y < 6; ++y)
      for (int z = 0; z < 3; ++z) grid.emplace_back(0.8 * x, 0.8 * y, 0.8 * z);
  const Eigen::Vector3d t(0.05, -0.03, 0.02);
  std::vector<Eigen::Vector3d> source;
  for (const auto& p : grid) source.push_back(p + t);
  VoxelHashMap map(1.0, 100, 20);
  map.add_points(grid);
  const VoxelHashMap* maps[] = {&map};
  std::vector<Eigen::Vector3d> buffer;
  IcpSettings one{1.0, 0.3, 1, 1e-4};
  const IcpResult r = align_points_to_map(source, maps, Pose::Identity(), one, buffer);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_EQ(r.correspondences, grid.size());
  EXPECT_NEAR(r.rms, t.norm(), 1e-12);
  EXPECT_LT((r.pose.translation() + t).norm(), 1e-9);
  EXPECT_LT(rotation_angle(r.pose), 1e-9);
  // The next step is zero: converged.
  IcpSettings more = one;
  more.max_iterations = 10;
  const IcpResult r2 = align_points_to_map(source, maps, Pose::Identity(), more, buffer);
  EXPECT_TRUE(r2.converged);
  EXPECT_LE(r2.iterations, 3);
}

TEST(Registration, RecoversAKnownRigidTransform) {
  // The map: the yard's surfaces, sampled every 5 cm.
  VoxelHashMap map(0.5, 100, 1000);
  map.add_points(testing::yard_surfaces(0.05));
  // The same place seen from a pose 0.4 m and 4 degrees away.
  const Pose truth = make_pose(0.3, -0.25, 0.05, 4, 1, -0.5);
  const std::vector<Eigen::Vector3d> scan = testing::yard_scan(truth);
  std::vector<Eigen::Vector3d> source;
  voxel_downsample(scan, 0.5, source);
  const VoxelHashMap* maps[] = {&map};
  std::vector<Eigen::Vector3d> buffer;
  const IcpResult r = align_points_to_map(source, maps, Pose::Identity(), {1.5, 0.3, 200, 1e-6}, buffer);
  EXPECT_TRUE(r.converged);
  const Pose err = truth.inverse() * r.pose;
  EXPECT_LT(err.translation().norm(), 0.02) << r.pose.matrix();
  EXPECT_LT(rotation_angle(err), 0.1 * kDeg);
}

TEST(AdaptiveThreshold, RmsOfTheModelDeviations) {
  AdaptiveThreshold th(2.0, 0.1, 100.0);
  EXPECT_DOUBLE_EQ(th.sigma(), 2.0);
  th.update(make_pose(0.05, 0, 0, 0));  // below min_motion: ignored
  EXPECT_DOUBLE_EQ(th.sigma(), 2.0);
  th.update(make_pose(0.3, 0, 0, 0));
  th.update(make_pose(0, 0.4, 0, 0));
  EXPECT_NEAR(th.sigma(), std::sqrt((0.09 + 0.16) / 2), 1e-12);
  // A rotation counts as the arc a point at max range moves: 2 r sin(theta / 2).
  AdaptiveThreshold rot(2.0, 0.1, 100.0);
  rot.update(make_pose(0, 0, 0, 1));
  EXPECT_NEAR(rot.sigma(), 200 * std::sin(0.5 * kDeg), 1e-9);
}

TEST(LidarOdometry, FollowsARayCastDrive) {
  OdometryConfig cfg;
  cfg.voxel_size = 0.5;
  cfg.max_range = 60;
  const Pose start = testing::yard_pose(0);
  LidarOdometry odom(cfg, start);
  std::vector<Pose> truth, est;
  for (int k = 0; k < 30; ++k) {
    truth.push_back(testing::yard_pose(k));
    const FrameResult& r = odom.register_frame(testing::yard_scan(truth.back()));
    if (k > 0) {
      EXPECT_TRUE(r.icp.converged) << "scan " << k;
      // The warm-up pairs its planar points only, and counts only them as pairable.
      EXPECT_LE(r.icp.correspondences, r.pairable_points) << "scan " << k;
      if (k <= cfg.plane_warmup_scans) {
        EXPECT_LT(r.pairable_points, r.source_points) << "scan " << k;
      } else {
        EXPECT_EQ(r.pairable_points, r.source_points) << "scan " << k;
      }
    }
    est.push_back(r.pose);
  }
  // From the first scan on (the point-to-plane warm-up keeps the ray-cast
  // ground's rings, which look the same from every pose, from holding the
  // start still): the motion from scan 0 to the last within 2 % of its
  // length and 1 degree, and every pose within a few centimetres.
  const Pose rel_true = truth[0].inverse() * truth.back(), rel_est = est[0].inverse() * est.back();
  const Pose err = rel_true.inverse() * rel_est;
  EXPECT_LT(err.translation().norm(), 0.02 * rel_true.translation().norm());
  EXPECT_LT(rotation_angle(err), 1.0 * kDeg);
  EXPECT_LT(absolute_trajectory_error(truth, est, false).rms, 0.1);
}

TEST(LidarOdometry, APriorMapPullsAWrongStartIntoItsFrame) {
  // The prior: the yard's surfaces. A new run starts
  // 0.6 m and 3 degrees off and registers its first scan to the prior.
  VoxelHashMap prior(0.5, 1e9, 1000);
  const Pose p0 = testing::yard_pose(0);
  prior.add_points(testing::yard_surfaces(0.1));
  const std::vector<double> distances{1.5, 1.0, 0.5};
  std::vector<Eigen::Vector3d> scan = testing::yard_scan(p0), source;
  voxel_downsample(scan, 0.5, source);
  const IcpResult r = align_coarse_to_fine(source, prior, p0 * make_pose(0.6, -0.3, 0, 3), distances, 100);
  const Pose err = p0.inverse() * r.pose;
  EXPECT_LT(err.translation().norm(), 0.03);
  EXPECT_LT(rotation_angle(err), 0.2 * kDeg);
  const Fit good = scan_fit(source, r.pose, prior, 0.3);
  const Fit bad = scan_fit(source, p0 * make_pose(4, 3, 0, 30), prior, 0.3);
  EXPECT_GT(good.inlier_fraction, 0.9);
  EXPECT_LT(bad.inlier_fraction, 0.5);
}

TEST(YawSearch, FindsATurnThePredictionMissed) {
  // The map: the yard seen from pose 0. The scan: from the same place, the
  // sensor turned 40 degrees; the prediction knows nothing of the turn.
  VoxelHashMap map(0.5, 1e9, 20);
  const Pose p0 = testing::yard_pose(0);
  std::vector<Eigen::Vector3d> frame;
  voxel_downsample(testing::yard_scan(p0), 0.25, frame);
  map.update(frame, p0);
  const Pose turned = p0 * make_pose(0, 0, 0, 40);
  std::vector<Eigen::Vector3d> source;
  voxel_downsample(testing::yard_scan(turned), 0.75, source);
  const VoxelHashMap* maps[1] = {&map};
  const YawGuess g = search_yaw(source, maps, p0, 90 * kDeg, 5 * kDeg, 0.5);
  EXPECT_NEAR(g.yaw, 40 * kDeg, 5.1 * kDeg);
  EXPECT_GT(g.inlier_fraction, 0.8);
  // ICP from there lands on the turn; from the prediction it does not.
  std::vector<Eigen::Vector3d> buffer;
  const IcpSettings s{1.5, 0.5, 100, 1e-4};
  const IcpResult from_search = align_points_to_map(source, maps, g.pose, s, buffer);
  EXPECT_LT(rotation_angle(turned.inverse() * from_search.pose), 0.5 * kDeg);
  const IcpResult from_prediction = align_points_to_map(source, maps, p0, s, buffer);
  EXPECT_GT(rotation_angle(turned.inverse() * from_prediction.pose), 5 * kDeg);
}

// ---------------------------------------------------------------- metrics

std::vector<Pose> straight_line(int n, double step, double scale = 1.0) {
  std::vector<Pose> out;
  for (int i = 0; i < n; ++i) out.push_back(make_pose(step * scale * i, 0, 0, 0));
  return out;
}

TEST(Metrics, RelativeErrorOfAScaledPathIsItsScaleError) {
  // 1 m per frame; the estimate goes 1.01 m: every subsequence of L metres
  // is off by 0.01 L, i.e. 1 %, and not rotated. Lengths L have 61 - L
  // first frames with a frame L metres on.
  const std::vector<Pose> truth = straight_line(61, 1.0), est = straight_line(61, 1.0, 1.01);
  const std::vector<double> lengths{10, 20, 50, 100};
  const std::vector<DriftError> e = relative_errors(truth, est, lengths);
  ASSERT_EQ(e.size(), 4u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(e[k].translation_pct, 1.0, 1e-9) << "L = " << lengths[k];
    EXPECT_NEAR(e[k].rotation_deg_per_m, 0.0, 1e-9);
    EXPECT_EQ(e[k].subsequences, static_cast<size_t>(61 - lengths[k]));
  }
  EXPECT_EQ(e[3].subsequences, 0u);  // longer than the path
  const DriftError m = mean_drift(e);
  EXPECT_NEAR(m.translation_pct, 1.0, 1e-9);
  EXPECT_EQ(m.subsequences, 51u + 41u + 11u);
  EXPECT_NEAR(end_point_error(truth, est), 0.6, 1e-9);
  EXPECT_NEAR(path_length(truth), 60.0, 1e-12);
}

TEST(Metrics, RelativeRotationErrorByHand) {
  // The estimate turns 0.1 degrees more per metre than the truth, about z,
  // in place (no translation): every L-metre subsequence is 0.1 L degrees off.
  std::vector<Pose> truth, est;
  for (int i = 0; i < 21; ++i) {
    truth.push_back(make_pose(i, 0, 0, 0));
    Pose e = make_pose(i, 0, 0, 0.1 * i);
    est.push_back(e);
  }
  const std::vector<double> lengths{10};
  const DriftError e = relative_errors(truth, est, lengths)[0];
  EXPECT_NEAR(e.rotation_deg_per_m, 0.1, 1e-9);
}

TEST(Metrics, AbsoluteErrorAfterAlignmentIgnoresARigidOffset) {
  std::vector<Pose> truth, est;
  const Pose offset = make_pose(3, -1, 0.5, 25);
  for (int k = 0; k < 20; ++k) {
    truth.push_back(testing::yard_pose(k));
    est.push_back(offset * truth.back());
  }
  const AbsoluteError aligned = absolute_trajectory_error(truth, est);
  EXPECT_LT(aligned.rms, 1e-9);
  EXPECT_LT((aligned.alignment * offset).translation().norm(), 1e-9);
  // Unaligned: one point 1 m off, the others exact -> RMS sqrt(1 / n).
  std::vector<Pose> one_off = truth;
  one_off[4].translation().x() += 1.0;
  const AbsoluteError raw = absolute_trajectory_error(truth, one_off, false);
  EXPECT_NEAR(raw.rms, std::sqrt(1.0 / 20.0), 1e-12);
  EXPECT_NEAR(raw.max, 1.0, 1e-12);
  EXPECT_THROW(absolute_trajectory_error(truth, std::vector<Pose>(3)), std::invalid_argument);
}

}  // namespace
}  // namespace roctomap::odometry
