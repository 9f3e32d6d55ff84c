// Pose lookup between odometry poses (the bag importer's odometry mode).
#include <gtest/gtest.h>

#include "data/trajectory.hpp"

using namespace roctomap;

TEST(Trajectory, InterpolatesBetweenNeighboursAndNeverExtrapolates) {
  std::vector<data::StampedPose> t = {{1.0, data::pose_from_xyz_rpy(0, 0, 0, 0, 0, 0)},
                                      {3.0, data::pose_from_xyz_rpy(2, 4, 0, 0, 0, 1.0)}};
  const auto mid = data::interpolate_pose(t, 1.5);
  ASSERT_TRUE(mid);
  EXPECT_LT((mid->translation() - Eigen::Vector3d(0.5, 1.0, 0)).norm(), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(mid->rotation()).angle(), 0.25, 1e-12);
  EXPECT_FALSE(data::interpolate_pose(t, 0.999));
  EXPECT_FALSE(data::interpolate_pose(t, 3.001));
  EXPECT_TRUE(data::interpolate_pose(t, 3.0));
}

