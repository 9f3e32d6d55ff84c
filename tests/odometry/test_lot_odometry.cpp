// The odometry on the simulated lot's sparse scans (the small preset: one scan
// per 3.2 m): the point-to-plane refinement keeps the estimate on the ground
// along the first aisle, where point to point alone climbs metres. And, on
// the ray-cast yard, the re-anchoring of a day on its first scan and the fit
// of a scan to a prior map (the drift check of days aligned to earlier ones).
#include <gtest/gtest.h>

#include <cmath>

#include "common/sim_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "data/semantickitti.hpp"
#include "odometry/lidar_odometry.hpp"
#include "odometry/preprocess.hpp"
#include "odometry/prior_fit.hpp"
#include "odometry/synthetic_scene.hpp"
#include "pipeline/day_odometry.hpp"

namespace roctomap::odometry {
namespace {

class LotOdometry : public testing::TempDirTest {};

struct Errors {
  double max_z = 0, max_tilt_deg = 0;
};

// Scans 0..n-1 of the day from its true first pose: the largest height error
// and tilt (angle between the estimated and true up axes) on the way.
Errors track(const data::SemanticKittiSequence& seq, size_t n, const OdometryConfig& cfg) {
  LidarOdometry odom(cfg, seq.pose(0));
  Errors e;
  for (size_t i = 0; i < n; ++i) {
    const Pose err = seq.pose(i).inverse() * odom.register_frame(pipeline::scan_points(seq.scan(i))).pose;
    e.max_z = std::max(e.max_z, std::abs(err.translation().z()));
    const double up = (err.linear() * Eigen::Vector3d::UnitZ()).z();
    e.max_tilt_deg = std::max(e.max_tilt_deg, std::acos(std::min(1.0, up)) * 180.0 / M_PI);
  }
  return e;
}

TEST_F(LotOdometry, PlaneRefinementKeepsTheSparseScansOnTheGroundAlongAnAisle) {
  testing::simulate_tiny_lot(path("lot"), 1, 80, 512);  // the small preset's day 1
  const auto seq = data::SemanticKittiSequence::open(path("lot"), "01", data::default_semantickitti_class_map());
  // Scans 0-28: the start, the first corner and the 86 m of aisle 1.
  OdometryConfig point_to_point;
  point_to_point.plane_refinement = false;
  const Errors p2p = track(seq, 29, point_to_point);
  const Errors refined = track(seq, 29, OdometryConfig{});
  // Measured: point to point 2.5 m and 3.7 degrees, refined 0.10 m and 0.18 degrees.
  EXPECT_GT(p2p.max_z, 1.0);
  EXPECT_GT(p2p.max_tilt_deg, 1.5);
  EXPECT_LT(refined.max_z, 0.25);
  EXPECT_LT(refined.max_tilt_deg, 0.5);
}

TEST(Reanchor, TurnsADayTiltedAboutItsFirstScanBack) {
  // A drive through the yard whose scans after the first are all turned
  // a degree about the first pose (as a weak early registration leaves
  // them); the map of those scans is consistent, the first scan is not.
  pipeline::DayOdometryConfig cfg;
  cfg.odometry.voxel_size = 0.5;
  cfg.odometry.max_range = 60;
  std::vector<Pose> truth, poses;
  for (int k = 0; k < 30; ++k) truth.push_back(testing::yard_pose(k));
  Pose tilt = Pose::Identity();
  tilt.linear() = Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  const Pose turn = truth[0] * tilt * truth[0].inverse();
  VoxelHashMap rest(cfg.odometry.voxel_size, 1e9, cfg.odometry.max_points_per_voxel);
  std::vector<Eigen::Vector3d> cropped, frame;
  for (size_t i = 0; i < truth.size(); ++i) {
    poses.push_back(i == 0 ? truth[0] : turn * truth[i]);
    if (i == 0) continue;
    crop_range(testing::yard_scan(truth[i]), cfg.odometry.min_range, cfg.odometry.max_range, cropped);
    voxel_downsample(cropped, 0.5 * cfg.odometry.voxel_size, frame);
    rest.update(frame, poses.back());
  }
  const auto worst = [&] {
    double m = 0;
    for (size_t i = 0; i < truth.size(); ++i) m = std::max(m, (poses[i].translation() - truth[i].translation()).norm());
    return m;
  };
  const double before = worst();
  ASSERT_TRUE(pipeline::reanchor_on_first_scan(testing::yard_scan(truth[0]), rest, cfg, poses));
  EXPECT_GT(before, 0.2);  // a degree over the 15 m drive
  EXPECT_LT(worst(), 0.03);
  EXPECT_EQ(poses[0].matrix(), truth[0].matrix());  // the first scan stays where the day started
  EXPECT_LT(rotation_angle(truth.back().inverse() * poses.back()), 0.05 * M_PI / 180);
}

TEST(PriorFit, AScanFitsThePriorMapWhereItWasTakenNotMetresAwayAndOnlyWhereTheMapCoversIt) {
  // The prior map: the yard surveyed every 0.25 m; the scan from pose 4 of the drive.
  const std::vector<Eigen::Vector3d> survey = testing::yard_surfaces(0.25);
  VoxelHashMap prior(1.0, 1e9, 20);
  prior.add_points(survey);
  const VoxelHashMap coverage = coverage_map(survey, PriorFitConfig{}.coverage_voxel);
  const Pose pose = testing::yard_pose(4);
  std::vector<Eigen::Vector3d> cropped, frame, source, normals;
  crop_range(testing::yard_scan(pose), 5, 100, cropped);
  voxel_downsample(cropped, 0.5, frame);
  voxel_downsample(frame, 1.5, source);
  const PriorFit at = prior_fit(frame, source, pose, prior, coverage, {}, normals);
  EXPECT_NEAR(at.ground_z, -2.0, 0.05);  // the sensor at z ~ 0, the yard's floor at -2
  ASSERT_GT(at.structure, 100u);
  EXPECT_LT(at.structure, at.points * 3 / 4);  // the floor is left out
  EXPECT_GT(at.coverage(), 0.99);
  EXPECT_GT(at.fit(), 0.9);
  // 1.5 m off along both axes: the floor would still fit, the walls and boxes do not.
  Pose off = pose;
  off.translation() += Eigen::Vector3d(1.5, 1.5, 0);
  const PriorFit shifted = prior_fit(frame, source, off, prior, coverage, {}, normals);
  EXPECT_GT(shifted.coverage(), 0.95);  // still inside the map
  EXPECT_LT(shifted.fit(), 0.3);
  // A map of the yard west of x = 0 only: the scan's points east of it are
  // not covered and do not count against the fit.
  std::vector<Eigen::Vector3d> west;
  for (const Eigen::Vector3d& p : survey)
    if (p.x() < 0) west.push_back(p);
  VoxelHashMap half(1.0, 1e9, 20);
  half.add_points(west);
  const PriorFit part = prior_fit(frame, source, pose, half, coverage_map(west, 2.0), {}, normals);
  EXPECT_LT(part.coverage(), 0.9);
  EXPECT_GT(part.coverage(), 0.2);
  EXPECT_GT(part.fit(), 0.9);
}

}  // namespace
}  // namespace roctomap::odometry
