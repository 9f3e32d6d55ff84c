#include "odometry/registration.hpp"

#include <omp.h>

#include <cmath>
#include <limits>

#include "odometry/parallel.hpp"

namespace roctomap::odometry {
namespace {

struct NormalEquations {
  Eigen::Matrix<double, 6, 6> JTJ = Eigen::Matrix<double, 6, 6>::Zero();
  Vector6d JTr = Vector6d::Zero();
  double sq = 0;
  size_t n = 0;
  void add(const NormalEquations& o) {
    JTJ += o.JTJ;
    JTr += o.JTr;
    sq += o.sq;
    n += o.n;
  }
};

// One linearisation at the current source: the weighted normal equations.
NormalEquations build_system(std::span<const Eigen::Vector3d> source, std::span<const Eigen::Vector3d> normals,
                             std::span<const VoxelHashMap* const> maps, const IcpSettings& s) {
  NormalEquations total;
  const auto n = static_cast<int64_t>(source.size());
  // Parallel: correspondences and per-thread sums, added in thread order.
#pragma omp parallel if (n >= kParallelMinPoints)
  {
    NormalEquations local;
#pragma omp for schedule(static) nowait
    for (int64_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = source[static_cast<size_t>(i)];
      if (!normals.empty() && normals[static_cast<size_t>(i)].isZero()) continue;  // no plane at this point
      const Neighbor q = closest_in(maps, p);
      if (!(q.distance < s.max_correspondence)) continue;
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>().setIdentity();
      J.rightCols<3>() = -skew(p);
      if (normals.empty()) {
        const Eigen::Vector3d r = p - q.point;
        const double r2 = r.squaredNorm();
        const double w = s.kernel * s.kernel / ((s.kernel + r2) * (s.kernel + r2));  // Geman-McClure
        local.JTJ.noalias() += w * J.transpose() * J;
        local.JTr.noalias() += w * J.transpose() * r;
        local.sq += r2;
      } else {
        // Point to plane: e = n^T (p - q), de/dx = n^T J.
        const Eigen::Vector3d& nrm = normals[static_cast<size_t>(i)];
        const double e = nrm.dot(p - q.point);
        const Eigen::Matrix<double, 1, 6> Jn = nrm.transpose() * J;
        const double w = s.kernel * s.kernel / ((s.kernel + e * e) * (s.kernel + e * e));
        local.JTJ.noalias() += w * Jn.transpose() * Jn;
        local.JTr.noalias() += (w * e) * Jn.transpose();
        local.sq += e * e;
      }
      ++local.n;
    }
#pragma omp for ordered schedule(static, 1)
    for (int t = 0; t < omp_get_num_threads(); ++t) {
#pragma omp ordered
      total.add(local);
    }
  }
  return total;
}

}  // namespace

Neighbor closest_in(std::span<const VoxelHashMap* const> maps, const Eigen::Vector3d& query) {
  Neighbor best{Eigen::Vector3d::Zero(), std::numeric_limits<double>::infinity()};
  for (const VoxelHashMap* m : maps) {
    if (m->empty()) continue;
    const Neighbor n = m->closest_neighbor(query);
    if (n.distance < best.distance) best = n;
  }
  return best;
}

IcpResult align_points_to_map(std::span<const Eigen::Vector3d> source, std::span<const VoxelHashMap* const> maps,
                              const Pose& initial_guess, const IcpSettings& settings,
                              std::vector<Eigen::Vector3d>& buffer, std::span<const Eigen::Vector3d> normals) {
  IcpResult result;
  result.pose = initial_guess;
  buffer.resize(source.size());
  for (size_t i = 0; i < source.size(); ++i) buffer[i] = initial_guess * source[i];
  std::vector<Eigen::Vector3d> world_normals(normals.begin(), normals.end());  // the warm-up only
  for (Eigen::Vector3d& nrm : world_normals) nrm = initial_guess.linear() * nrm;
  for (int it = 0; it < settings.max_iterations; ++it) {
    const NormalEquations eq = build_system(buffer, world_normals, maps, settings);
    result.iterations = it + 1;
    result.correspondences = eq.n;
    result.rms = eq.n ? std::sqrt(eq.sq / static_cast<double>(eq.n)) : 0.0;
    if (eq.n < 6) break;  // nothing to align to: not converged
    const Vector6d dx = eq.JTJ.ldlt().solve(-eq.JTr);
    // A step no scan can take between two iterations: a degenerate system, not a motion.
    if (!dx.allFinite() || dx.head<3>().norm() > 2.0 * settings.max_correspondence + 1.0 || dx.tail<3>().norm() > 1.0)
      break;
    result.last_step = dx.norm();
    const Pose step = se3_exp(dx);
    for (Eigen::Vector3d& p : buffer) p = step * p;
    for (Eigen::Vector3d& nrm : world_normals) nrm = step.linear() * nrm;
    result.pose = orthonormalized(step * result.pose);
    if (dx.norm() < settings.convergence) {
      result.converged = true;
      break;
    }
  }
  return result;
}

}  // namespace roctomap::odometry
