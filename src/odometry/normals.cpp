#include "odometry/normals.hpp"

#include <Eigen/Eigenvalues>
#include <unordered_map>

#include "odometry/parallel.hpp"
#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

void estimate_normals(std::span<const Eigen::Vector3d> cloud, std::span<const Eigen::Vector3d> queries, double radius,
                      std::vector<Eigen::Vector3d>& normals, double min_planarity) {
  std::unordered_map<Voxel, std::vector<uint32_t>, VoxelHash> grid;
  grid.reserve(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) grid[voxel_of(cloud[i], radius)].push_back(static_cast<uint32_t>(i));
  normals.assign(queries.size(), Eigen::Vector3d::Zero());
  const double r2 = radius * radius;
  const auto n = static_cast<int64_t>(queries.size());
  // Parallel: one normal per query, written to its own slot.
#pragma omp parallel for schedule(static) if (n >= kParallelMinPoints)
  for (int64_t q = 0; q < n; ++q) {
    const Eigen::Vector3d& x = queries[static_cast<size_t>(q)];
    const Voxel c = voxel_of(x, radius);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    int count = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(Voxel(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it == grid.end()) continue;
          for (const uint32_t k : it->second) {
            const Eigen::Vector3d d = cloud[k] - x;
            if (d.squaredNorm() > r2) continue;
            sum += d;
            outer.noalias() += d * d.transpose();
            ++count;
          }
        }
    if (count < 6) continue;
    const Eigen::Vector3d mean = sum / count;
    const Eigen::Matrix3d cov = outer / count - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    const Eigen::Vector3d l = eig.eigenvalues();  // ascending
    if (l(1) < min_planarity * l(2) || l(0) > 0.1 * l(1)) continue;
    normals[static_cast<size_t>(q)] = eig.eigenvectors().col(0);
  }
}

}  // namespace roctomap::odometry
