#pragma once
// The adaptive correspondence threshold of KISS-ICP (Sec. III-C of Vizzo et
// al., RA-L 2023): sigma is the RMS of how far each registration moved the
// scan away from the constant-velocity prediction, as a point at max_range
// would see it; before any motion it is initial_threshold.
#include "odometry/se3.hpp"

namespace roctomap::odometry {

class AdaptiveThreshold {
 public:
  AdaptiveThreshold(double initial_threshold, double min_motion, double max_range)
      : initial_(initial_threshold), min_motion_(min_motion), max_range_(max_range) {}

  // `deviation` = prediction^-1 * registered pose.
  void update(const Pose& deviation);
  double sigma() const;

 private:
  double initial_, min_motion_, max_range_;
  double sse_ = 0;
  int samples_ = 0;
};

}  // namespace roctomap::odometry
