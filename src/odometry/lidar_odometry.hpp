#pragma once
// The KISS-ICP pipeline (Vizzo et al., RA-L 2023) as one class: every scan is
// deskewed, downsampled, registered to the local map from the
// constant-velocity prediction with the adaptive threshold, and added to the
// map. An optional prior map (the previous days', in the world frame) is
// searched beside the local map and never changed, which keeps a new day in
// the frame of the old ones.
#include <Eigen/Core>
#include <optional>
#include <span>
#include <vector>

#include "odometry/adaptive_threshold.hpp"
#include "odometry/registration.hpp"
#include "odometry/voxel_hash_map.hpp"

namespace roctomap::odometry {

struct OdometryConfig {
  // Map
  double voxel_size = 1.0;   // m: the local map's voxels; the scan is downsampled at 0.5 and 1.5 times it
  double max_range = 100.0;  // m: points beyond it are dropped, and so are map voxels farther from the sensor
  double min_range = 5.0;    // m: returns off the vehicle itself (KISS-ICP's default)
  int max_points_per_voxel = 20;
  // Adaptive threshold
  double initial_threshold = 2.0;  // m: sigma before any motion was seen
  double min_motion = 0.1;         // m: smaller deviations do not update sigma
  // Registration
  int max_iterations = 500;
  double convergence = 1e-4;
  // Point-to-plane refinement (ours, not KISS-ICP's): every scan's
  // point-to-point result, stopped at |dx| < coarse_convergence, is refined
  // point to plane (normals from the scan within 1.5 voxels; points without
  // one take no part) to `convergence`. Point to point pairs the rings the
  // ground's scan lines draw around the sensor with the rings of earlier
  // scans; their residuals lie in the ground plane, 1.5 m below the sensor,
  // and tilt it: on the sparse simulated scans (one per 3.2 m) the pitch
  // drifted 3 degrees along an 86 m aisle (z 3 m off). Point to plane the
  // ground only holds z, roll and pitch, where it is right. The refinement
  // often ends in a cycle between two pairings a few millimetres apart: after
  // refinement_iterations with its last step under limit_cycle_step it counts
  // as converged. A refinement that does not converge keeps the
  // point-to-point result.
  bool plane_refinement = true;
  double coarse_convergence = 1e-2;
  int refinement_iterations = 100;
  double limit_cycle_step = 1e-2;
  // Deskew when the scan carries per-point times
  bool deskew = true;
  // Warm-up (ours, not KISS-ICP's): the first scans after the first are
  // registered point to plane (normals from the scan within 1.5 voxels).
  // While the local map is one or two scans, point-to-point ICP from the
  // zero-velocity start locks onto the scan lines of the ground, which move
  // with the sensor (KISS-ICP issue 151), and a vehicle already moving comes
  // out standing still; point to plane, the ground only holds z, roll and pitch.
  int plane_warmup_scans = 2;
  // Yaw search (ours): when a registration pairs fewer than this fraction of
  // the scan, the prediction is turned about z over +-yaw_search_deg in
  // yaw_step_deg steps (odometry/yaw_search.hpp), ICP is rerun from the best
  // turn, and the result pairing more points kept. The adaptive threshold then
  // takes the deviation from the guess ICP started from: a corner the search
  // found is not a 40 m model error. 0 turns it off.
  double yaw_search_below = 0.8;
  double yaw_search_deg = 90;
  double yaw_step_deg = 5;
};

struct FrameResult {
  Pose pose = Pose::Identity();  // sensor -> world
  IcpResult icp;                 // iterations 0 for a first scan without a map
  size_t source_points = 0;      // after downsampling
  size_t pairable_points = 0;    // those that took part in icp: all, or in the warm-up the planar ones
  double sigma = 0;              // the adaptive threshold used
  bool refined = false;          // the point-to-plane refinement was taken
};

class LidarOdometry {
 public:
  // The first scan's pose is `start` (or, with a prior map, registered to it from there).
  explicit LidarOdometry(const OdometryConfig& config, const Pose& start = Pose::Identity(),
                         const VoxelHashMap* prior = nullptr);

  // points: the scan in the sensor frame; times: empty, or per point in [0, 1] over the sweep.
  const FrameResult& register_frame(std::span<const Eigen::Vector3d> points, std::span<const double> times = {});

  const std::vector<Pose>& poses() const { return poses_; }
  const VoxelHashMap& local_map() const { return map_; }
  const OdometryConfig& config() const { return config_; }
  // The last scan as registered (sensor frame): cropped and downsampled at
  // half the voxel size (what the map took), and the coarser registration source.
  std::span<const Eigen::Vector3d> frame() const { return frame_; }
  std::span<const Eigen::Vector3d> source() const { return source_; }

 private:
  // The point-to-plane refinement of last_.icp (OdometryConfig::plane_refinement).
  void refine_point_to_plane(std::span<const VoxelHashMap* const> maps, const IcpSettings& icp);

  OdometryConfig config_;
  VoxelHashMap map_;
  const VoxelHashMap* prior_;
  AdaptiveThreshold threshold_;
  Pose start_;
  Pose last_delta_ = Pose::Identity();
  std::vector<Pose> poses_;
  FrameResult last_;
  // Buffers reused over scans.
  std::vector<Eigen::Vector3d> deskewed_, cropped_, frame_, source_, icp_buffer_, normals_;
};

// Fit of a scan against a map at a pose: the fraction of its points whose
// nearest map point is within `inlier_distance`, and their RMS distance.
struct Fit {
  double inlier_fraction = 0;
  double inlier_rms = 0;
};
Fit scan_fit(std::span<const Eigen::Vector3d> points, const Pose& pose, const VoxelHashMap& map,
             double inlier_distance);

// A scan registered to a map from a rough guess (metres off): ICP with the
// correspondence distance shrinking step by step, each from the last result.
IcpResult align_coarse_to_fine(std::span<const Eigen::Vector3d> points, const VoxelHashMap& map,
                               const Pose& guess, std::span<const double> distances, int max_iterations);

}  // namespace roctomap::odometry
