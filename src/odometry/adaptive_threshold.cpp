#include "odometry/adaptive_threshold.hpp"

#include <cmath>

namespace roctomap::odometry {

void AdaptiveThreshold::update(const Pose& deviation) {
  // Eq. (4)-(6) of KISS-ICP: delta_rot = 2 r_max sin(theta / 2), delta_trans = |t|.
  const double theta = rotation_angle(deviation);
  const double error = 2.0 * max_range_ * std::sin(theta / 2.0) + deviation.translation().norm();
  if (error > min_motion_) {
    sse_ += error * error;
    ++samples_;
  }
}

double AdaptiveThreshold::sigma() const { return samples_ < 1 ? initial_ : std::sqrt(sse_ / samples_); }

}  // namespace roctomap::odometry
