#include "data/trajectory.hpp"

#include <algorithm>

namespace roctomap::data {

std::optional<Pose> interpolate_pose(const std::vector<StampedPose>& poses, double time) {
  if (poses.empty() || time < poses.front().time || time > poses.back().time) return std::nullopt;
  const auto hi = std::lower_bound(poses.begin(), poses.end(), time,
                                   [](const StampedPose& p, double t) { return p.time < t; });
  if (hi->time == time || hi == poses.begin()) return hi->pose;
  const StampedPose& a = *(hi - 1);
  const StampedPose& b = *hi;
  const double s = (time - a.time) / (b.time - a.time);
  Pose out = Pose::Identity();
  out.translation() = (1 - s) * a.pose.translation() + s * b.pose.translation();
  out.linear() = Eigen::Quaterniond(a.pose.rotation()).slerp(s, Eigen::Quaterniond(b.pose.rotation())).toRotationMatrix();
  return out;
}

Pose pose_from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw) {
  Pose T = Pose::Identity();
  T.translation() << x, y, z;
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

}  // namespace roctomap::data
