#include "odometry/yaw_search.hpp"

#include <cmath>

#include "odometry/parallel.hpp"
#include "odometry/registration.hpp"

namespace roctomap::odometry {

YawGuess search_yaw(std::span<const Eigen::Vector3d> source, std::span<const VoxelHashMap* const> maps,
                    const Pose& prediction, double max_yaw, double step, double inlier_distance) {
  YawGuess best;
  best.pose = prediction;
  best.inlier_fraction = -1;
  if (source.empty() || !(step > 0)) return best;
  const int k_max = static_cast<int>(std::floor(max_yaw / step + 1e-9));
  const auto n = static_cast<int64_t>(source.size());
  // Offsets in the order 0, +-1, +-2, ... so that ties keep the smaller one.
  for (int a = 0; a <= 2 * k_max; ++a) {
    const int k = (a % 2 == 1) ? (a + 1) / 2 : -(a / 2);
    const double yaw = k * step;
    Pose guess = prediction;
    guess.linear() = prediction.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    int64_t inliers = 0;
    // Parallel: one nearest-neighbour query per point.
#pragma omp parallel for reduction(+ : inliers) schedule(static) if (n >= kParallelMinPoints)
    for (int64_t i = 0; i < n; ++i)
      inliers += closest_in(maps, guess * source[static_cast<size_t>(i)]).distance <= inlier_distance;
    const double f = static_cast<double>(inliers) / static_cast<double>(n);
    if (f > best.inlier_fraction) best = {guess, yaw, f};
  }
  return best;
}

}  // namespace roctomap::odometry
