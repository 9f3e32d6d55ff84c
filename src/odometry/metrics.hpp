#pragma once
// Trajectory metrics: the KITTI odometry benchmark's relative errors over
// subsequences of given lengths (Geiger et al., CVPR 2012; its devkit's
// evaluate_odometry.cpp), the absolute trajectory error after a rigid
// alignment (Umeyama, 1991), and the end-point error.
#include <span>
#include <vector>

#include "odometry/se3.hpp"

namespace roctomap::odometry {

struct DriftError {
  double length = 0;           // m, the subsequence length
  double translation_pct = 0;  // mean of |t_err| / length, in %
  double rotation_deg_per_m = 0;
  size_t subsequences = 0;     // pairs evaluated (0: the trajectory is shorter)
};

// For each length L and every first frame i: j the first frame at least L
// metres of ground-truth path after i; the error of the relative motion
// E = (G_i^-1 G_j)^-1 (P_i^-1 P_j), as |t(E)| / L and angle(E) / L. The means
// over all first frames (KITTI steps 10 frames; we take every frame).
// std::invalid_argument when the trajectories differ in length.
std::vector<DriftError> relative_errors(std::span<const Pose> truth, std::span<const Pose> estimate,
                                        std::span<const double> lengths);

// The mean of the per-length errors, weighting each length by its subsequence count.
DriftError mean_drift(std::span<const DriftError> errors);

struct AbsoluteError {
  double rms = 0, max = 0;  // m, translation
  Pose alignment = Pose::Identity();  // applied to the estimate: truth ~ alignment * estimate
};

// The rigid transform (no scale) that best maps the estimate's positions on
// the truth's (least squares), then the RMS / max of the remaining position
// differences. With align = false, the errors as they are.
AbsoluteError absolute_trajectory_error(std::span<const Pose> truth, std::span<const Pose> estimate,
                                        bool align = true);

// |t| of (G_0^-1 G_n)^-1 (P_0^-1 P_n): where the estimate ends, relative to
// its start, against the truth.
double end_point_error(std::span<const Pose> truth, std::span<const Pose> estimate);

// Path length of a trajectory, m.
double path_length(std::span<const Pose> poses);

}  // namespace roctomap::odometry
