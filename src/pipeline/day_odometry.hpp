#pragma once
// Poses of a day from its own scans (lidar odometry), in the world frame of
// the days before it: the day's first scan is registered to their map
// (odometry::RegistrationMap) from the previous day's start, and the day is
// then tracked with that map beside its own local map. A day that does not
// align, or where tracking fails, is refused with a DayAlignmentError: a
// misaligned day is never mapped.
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "data/semantickitti.hpp"
#include "odometry/lidar_odometry.hpp"
#include "odometry/prior_fit.hpp"
#include "odometry/registration_map.hpp"

namespace roctomap::pipeline {

class DayAlignmentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DayOdometryConfig {
  odometry::OdometryConfig odometry;
  // Registration of the day's first scan to the previous days' map: the
  // correspondence distance shrinks through these multiples of the voxel size.
  std::vector<double> align_steps{2.0, 1.0, 0.5};
  int align_max_iterations = 100;
  // The fit that counts as aligned: at least this fraction of the first scan
  // (downsampled) within inlier_distance of the map. A day that starts where
  // the map's last day started fits with about 90 %; a wrong fit that lays
  // one plane on another (a wall on the ground) reaches about 57 %.
  double min_inlier_fraction = 0.7;
  double inlier_distance = 0.5;  // m
  // Tracking: at least this fraction of each scan's points find a map point
  // (of its planar points in the point-to-plane warm-up, where only they take part).
  double min_correspondence_fraction = 0.3;
  // Drift inside the previous days' map (an aligned day): the fit of each
  // scan's points above the ground to that map, where it covers them
  // (odometry/prior_fit.hpp). The first scan, as registered, needs
  // min_first_scan_prior_fit (a backstop for a gross misfit: no good scan fell
  // under 0.60, wrong fits reached 0.55-0.68, their median 0.25-0.44); every
  // later one min_relative_prior_fit of the median fit of the day's scans
  // before it. Relative, because the fit of
  // good scans depends on how densely the old days were scanned (0.88-0.98
  // from a map of scans 3.2 m apart, 0.60-0.86 from one of scans 25.6 m
  // apart), while a scan that went off falls to at most 0.71 of the day's
  // median whatever the density (good scans: at least 0.86). Scans where the map covers under
  // min_prior_coverage of their points (a day going beyond the old map) are
  // not judged. The tracking check above does not see such a drift: a scan
  // metres off in a dense lot still pairs most of its points within the
  // adaptive threshold.
  odometry::PriorFitConfig prior_fit;
  double min_first_scan_prior_fit = 0.5;
  double min_relative_prior_fit = 0.75;
  double min_prior_coverage = 0.5;
  // A day that defines the world frame (no map before it): its first scan is
  // registered once more at the end, to the map of the rest of the day, and
  // the day's poses are turned so that it stays at `start`. While the map is
  // one or two scans, their registration is the weakest of the day, and a
  // tilt of a few tenths of a degree there turns the whole day about its
  // start (0.19 deg, 0.16 m RMS on a simulated day).
  bool reanchor_first_scan = true;
};

struct DayOdometry {
  std::vector<data::Pose> poses;  // sensor -> world, one per scan
  bool aligned = false;           // registered to previous days (else the day's first scan is the world frame)
  bool reanchored = false;        // DayOdometryConfig::reanchor_first_scan was applied
  double first_scan_inliers = 0;  // fraction, when aligned
  double first_scan_rms = 0;      // m, when aligned
  std::vector<double> prior_fit;  // per scan, when aligned: PriorFit::fit(), NaN where not judged
  double mean_ms = 0;             // odometry per scan
  double prior_fit_ms = 0;        // the prior-map fit check per scan (with the coverage map's share)
};

// One scan's points as doubles (finite ones).
std::vector<Eigen::Vector3d> scan_points(const data::Scan& scan);

// DayOdometryConfig::reanchor_first_scan: `first` (the day's first scan,
// sensor frame) registered from poses[0] to `rest`, the map of the other
// scans at their poses, and poses[1..] turned so that the registered pose
// becomes poses[0]. False, and the poses untouched, when that registration
// does not converge or fits under min_inlier_fraction.
bool reanchor_on_first_scan(std::span<const Eigen::Vector3d> first, const odometry::VoxelHashMap& rest,
                            const DayOdometryConfig& config, std::vector<data::Pose>& poses);

// The day's poses. `map`: the previous days (may be empty: the day's first
// scan is then the world frame, at `start`); when given, the day is added to
// it afterwards. `progress(i, n)` after each scan.
DayOdometry estimate_day_poses(const data::SemanticKittiSequence& seq, const std::string& day,
                               odometry::RegistrationMap* map, const DayOdometryConfig& config,
                               const std::function<void(size_t, size_t)>& progress = {},
                               const data::Pose& start = data::Pose::Identity());

// A day with known poses, added to the map (every `stride`-th scan).
void add_day_to_map(const data::SemanticKittiSequence& seq, const std::string& day, odometry::RegistrationMap& map,
                    size_t stride = 1);

}  // namespace roctomap::pipeline
