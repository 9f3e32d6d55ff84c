// The odometry on a real drive: the first 20 scans of KITTI raw drive 0001
// (the car already at 13 m/s in its first scan) against the oxts poses, and
// the two faults that made it fail before: the zero-velocity start locking
// onto the ground's scan lines, and rotations drifting off SO(3) through the
// constant-velocity prediction.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "data/kitti_raw.hpp"
#include "odometry/lidar_odometry.hpp"
#include "odometry/metrics.hpp"
#include "odometry/preprocess.hpp"
#include "odometry/se3.hpp"
#include "pipeline/day_odometry.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define ROCTOMAP_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROCTOMAP_UNDER_ASAN 1
#endif
#endif

namespace roctomap::odometry {
namespace {
namespace fs = std::filesystem;

const fs::path kDay = fs::path(ROCTOMAP_SHARED_DATA_DIR) / "kitti_raw" / "2011_09_26";
const char* kDrive = "2011_09_26_drive_0001_sync";

double orthonormality_error(const Pose& T) {
  return (T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm();
}

TEST(Se3, OrthonormalizedProjectsARotationBackOntoSO3) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() << 1, 2, 3;
  Pose bent = T;
  bent.linear() *= 1.0 + 1e-6;
  bent.linear()(0, 1) += 1e-6;
  const Pose fixed = orthonormalized(bent);
  EXPECT_GT(orthonormality_error(bent), 1e-6);
  EXPECT_LT(orthonormality_error(fixed), 1e-14);
  EXPECT_LT((fixed.linear() - T.linear()).norm(), 1e-5);
  EXPECT_EQ(fixed.translation(), T.translation());
}

TEST(Preprocess, KittiVerticalAngleCorrectionTurnsPointsUpKeepingTheirRange) {
  std::vector<Eigen::Vector3d> p{{10, 0, 0}, {0, -20, -1.7}, {0, 0, 5}};
  const std::vector<Eigen::Vector3d> before = p;
  correct_vertical_angle(p, 0.205 * M_PI / 180);
  EXPECT_NEAR(p[0].z(), 10 * std::sin(0.205 * M_PI / 180), 1e-12);
  EXPECT_NEAR(p[0].y(), 0, 1e-12);
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i].norm(), before[i].norm(), 1e-12) << i;
  // Up by the angle: the elevation grows by 0.205 degrees.
  const double el0 = std::atan2(before[1].z(), 20), el1 = std::atan2(p[1].z(), std::hypot(p[1].x(), p[1].y()));
  EXPECT_NEAR(el1 - el0, 0.205 * M_PI / 180, 1e-12);
  EXPECT_EQ(p[2], before[2]);  // on the axis: unchanged
}

TEST(KittiDrift, FirstTwentyScansOfARealDriveWithinTwoPercent) {
#ifdef ROCTOMAP_UNDER_ASAN
  GTEST_SKIP() << "about a minute under AddressSanitizer; the odometry's code is covered by the synthetic tests";
#endif
  if (!fs::is_directory(kDay / kDrive)) GTEST_SKIP() << "no KITTI raw drive at " << (kDay / kDrive);
  const data::KittiRawDrive drive = data::KittiRawDrive::open(kDay.string(), kDrive);
  ASSERT_GE(drive.size(), 20u);
  LidarOdometry odom{OdometryConfig{}};
  std::vector<Pose> truth, est;
  for (size_t i = 0; i < 20; ++i) {
    const FrameResult& r = odom.register_frame(pipeline::scan_points(drive.scan(i)));
    est.push_back(r.pose);
    truth.push_back(drive.pose(0).inverse() * drive.pose(i));
    if (i > 0) {
      EXPECT_TRUE(r.icp.converged) << "scan " << i;
    }
    EXPECT_LT(orthonormality_error(r.pose), 1e-12) << "scan " << i;
  }
  // The second scan: the car moved about 1.4 m (oxts); before the warm-up
  // the estimate was 0.04 m.
  const double first_step = (est[0].inverse() * est[1]).translation().norm();
  const double first_true = (truth[0].inverse() * truth[1]).translation().norm();
  EXPECT_NEAR(first_step, first_true, 0.15) << "the second scan's motion";
  const std::vector<double> lengths{10.0, 20.0};
  const std::vector<DriftError> errors = relative_errors(truth, est, lengths);
  const DriftError mean = mean_drift(errors);
  ASSERT_GT(mean.subsequences, 0u);
  // Measured 0.5 % over the 50 scans (bench_odometry kitti_drift); 2 % here.
  EXPECT_LT(mean.translation_pct, 2.0);
  EXPECT_LT(mean.rotation_deg_per_m, 0.05);
  EXPECT_LT(end_point_error(truth, est), 0.02 * path_length(truth));
}

}  // namespace
}  // namespace roctomap::odometry
