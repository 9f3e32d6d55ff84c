#pragma once
// SE(3) and SO(3) exponential and logarithm on Eigen types: the tangent
// vector is (rho, phi), translation part first, as in the ICP Jacobian.
#include <Eigen/Geometry>

namespace roctomap::odometry {

using Pose = Eigen::Isometry3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix3d skew(const Eigen::Vector3d& v);
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi);
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);
Pose se3_exp(const Vector6d& xi);
Vector6d se3_log(const Pose& T);

// T with its rotation projected back onto SO(3) (through the normalised
// quaternion). Isometry3d::inverse() takes R^T for R^-1, so a rotation that is
// not quite orthonormal makes the constant-velocity prediction
// T_k (T_k^-1 T_k+1) carry twice its error on: without this the error grows
// about 2.4-fold per scan and the odometry diverges after ~35 scans.
Pose orthonormalized(const Pose& T);

// Rotation angle of T (radians, in [0, pi]).
double rotation_angle(const Pose& T);

}  // namespace roctomap::odometry
