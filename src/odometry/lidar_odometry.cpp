#include "odometry/lidar_odometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "odometry/normals.hpp"
#include "odometry/parallel.hpp"
#include "odometry/preprocess.hpp"
#include "odometry/yaw_search.hpp"

namespace roctomap::odometry {

LidarOdometry::LidarOdometry(const OdometryConfig& config, const Pose& start, const VoxelHashMap* prior)
    : config_(config),
      map_(config.voxel_size, config.max_range, config.max_points_per_voxel),
      prior_(prior),
      threshold_(config.initial_threshold, config.min_motion, config.max_range),
      start_(start) {
  if (!(config.min_range >= 0 && config.min_range < config.max_range))
    throw std::invalid_argument("odometry: need 0 <= min_range < max_range");
}

const FrameResult& LidarOdometry::register_frame(std::span<const Eigen::Vector3d> points,
                                                 std::span<const double> times) {
  // Deskew, with the last scan's motion as the velocity.
  std::span<const Eigen::Vector3d> scan = points;
  if (config_.deskew && !times.empty()) {
    deskew(points, times, last_delta_, deskewed_);
    scan = deskewed_;
  }
  // Voxelize: the map takes the fine frame, registration the coarse source.
  crop_range(scan, config_.min_range, config_.max_range, cropped_);
  voxel_downsample(cropped_, 0.5 * config_.voxel_size, frame_);
  voxel_downsample(frame_, 1.5 * config_.voxel_size, source_);

  // Constant-velocity prediction.
  const Pose last_pose = poses_.empty() ? start_ : poses_.back();
  const Pose prediction = poses_.empty() ? start_ : orthonormalized(last_pose * last_delta_);

  // Run ICP with the adaptive threshold: correspondences within 3 sigma, kernel sigma / 3.
  last_ = FrameResult{};
  last_.sigma = threshold_.sigma();
  last_.source_points = source_.size();
  const VoxelHashMap* maps[2] = {&map_, prior_};
  // The warm-up registers to the day's own scans only: point to plane from a
  // zero-velocity guess metres off pairs with the wrong faces of a full prior
  // map (a simulated day aligned to five earlier ones went 6 m off).
  const bool own_only = !poses_.empty() && poses_.size() <= static_cast<size_t>(config_.plane_warmup_scans);
  const size_t num_maps = prior_ && !own_only ? 2 : 1;
  const bool have_map = !map_.empty() || (prior_ && !prior_->empty());
  Pose guess = prediction;  // where ICP started from
  if (have_map) {
    const IcpSettings icp{3.0 * last_.sigma, last_.sigma / 3.0, config_.max_iterations, config_.convergence};
    IcpSettings coarse = icp;  // point to point, when the refinement finishes it
    if (config_.plane_refinement) coarse.convergence = config_.coarse_convergence;
    normals_.clear();
    const bool warmup = !poses_.empty() && poses_.size() <= static_cast<size_t>(config_.plane_warmup_scans);
    if (warmup) estimate_normals(frame_, source_, 1.5 * config_.voxel_size, normals_);
    last_.icp = align_points_to_map(source_, std::span(maps, num_maps), prediction,
                                    normals_.empty() ? coarse : icp, icp_buffer_, normals_);
    last_.pairable_points = source_.size();
    if (!normals_.empty() && last_.icp.converged)  // the warm-up's point to plane: the planar points only
      last_.pairable_points = static_cast<size_t>(
          std::count_if(normals_.begin(), normals_.end(), [](const Eigen::Vector3d& v) { return !v.isZero(); }));
    // A warm-up that wanders along a direction its planes leave free: point to point from where it got.
    if (!normals_.empty() && !last_.icp.converged)
      last_.icp = align_points_to_map(source_, std::span(maps, num_maps), last_.icp.pose, icp, icp_buffer_);
    // Yaw search where the prediction was far off (not in the warm-up: only planar points pair there).
    const double paired = source_.empty() ? 1.0 : double(last_.icp.correspondences) / double(source_.size());
    if (normals_.empty() && !poses_.empty() && paired < config_.yaw_search_below) {
      constexpr double kDeg = 3.14159265358979323846 / 180.0;
      const YawGuess g = search_yaw(source_, std::span(maps, num_maps), prediction, config_.yaw_search_deg * kDeg,
                                    config_.yaw_step_deg * kDeg, config_.voxel_size);
      if (g.yaw != 0) {
        const IcpResult r = align_points_to_map(source_, std::span(maps, num_maps), g.pose, coarse, icp_buffer_);
        if (r.converged && r.correspondences > last_.icp.correspondences) {
          last_.icp = r;
          guess = g.pose;
        }
      }
    }
    if (config_.plane_refinement && normals_.empty() && last_.icp.converged)
      refine_point_to_plane(std::span(maps, num_maps), icp);
    last_.pose = last_.icp.pose;
  } else {
    last_.pose = prediction;
    last_.icp.pose = prediction;
    last_.icp.converged = true;
  }

  // Update step.
  if (!poses_.empty()) threshold_.update(guess.inverse() * last_.pose);
  map_.update(frame_, last_.pose);
  last_delta_ = poses_.empty() ? Pose::Identity() : orthonormalized(last_pose.inverse() * last_.pose);
  poses_.push_back(last_.pose);
  return last_;
}

void LidarOdometry::refine_point_to_plane(std::span<const VoxelHashMap* const> maps, const IcpSettings& icp) {
  estimate_normals(frame_, source_, 1.5 * config_.voxel_size, normals_);
  IcpSettings fine = icp;
  fine.max_iterations = config_.refinement_iterations;
  const IcpResult r = align_points_to_map(source_, maps, last_.icp.pose, fine, icp_buffer_, normals_);
  const bool cycle = r.iterations == fine.max_iterations && r.last_step < config_.limit_cycle_step;
  if (!r.converged && !cycle) return;
  last_.icp.pose = r.pose;
  last_.icp.iterations += r.iterations;
  last_.refined = true;
}

Fit scan_fit(std::span<const Eigen::Vector3d> points, const Pose& pose, const VoxelHashMap& map,
             double inlier_distance) {
  Fit fit;
  if (points.empty()) return fit;
  size_t inliers = 0;
  double sq = 0;
  const auto n = static_cast<int64_t>(points.size());
#pragma omp parallel for reduction(+ : inliers, sq) schedule(static) if (n >= kParallelMinPoints)
  for (int64_t i = 0; i < n; ++i) {
    const Neighbor q = map.closest_neighbor(pose * points[static_cast<size_t>(i)]);
    if (q.distance <= inlier_distance) {
      ++inliers;
      sq += q.distance * q.distance;
    }
  }
  fit.inlier_fraction = static_cast<double>(inliers) / static_cast<double>(points.size());
  fit.inlier_rms = inliers ? std::sqrt(sq / static_cast<double>(inliers)) : 0.0;
  return fit;
}

IcpResult align_coarse_to_fine(std::span<const Eigen::Vector3d> points, const VoxelHashMap& map,
                               const Pose& guess, std::span<const double> distances, int max_iterations) {
  IcpResult r;
  r.pose = guess;
  std::vector<Eigen::Vector3d> buffer;
  const VoxelHashMap* maps[1] = {&map};
  for (const double d : distances) {
    const IcpSettings s{d, d / 3.0, max_iterations, 1e-4};
    r = align_points_to_map(points, maps, r.pose, s, buffer);
  }
  return r;
}

}  // namespace roctomap::odometry
