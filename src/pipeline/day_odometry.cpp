#include "pipeline/day_odometry.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/timing.hpp"
#include "odometry/preprocess.hpp"

namespace roctomap::pipeline {
namespace {

std::string pct(double f) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f%%", 100.0 * f);
  return b;
}

std::string num(double v, const char* fmt = "%.2f") {
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

// "days 01, 02 and 03" of a map.
std::string day_names(const odometry::RegistrationMap& map) {
  std::string s = map.days().size() == 1 ? "day " : "days ";
  for (size_t i = 0; i < map.days().size(); ++i)
    s += (i == 0 ? "" : (i + 1 == map.days().size() ? " and " : ", ")) + map.days()[i].name;
  return s;
}

// The median of the fits judged so far (NaN: not judged); NaN when none.
double median_fit(std::vector<double> fits) {
  std::erase_if(fits, [](double f) { return std::isnan(f); });
  if (fits.empty()) return std::nan("");
  std::nth_element(fits.begin(), fits.begin() + fits.size() / 2, fits.end());
  return fits[fits.size() / 2];
}

// The drift check (DayOdometryConfig::min_first_scan_prior_fit,
// min_relative_prior_fit) for scan i of an aligned day at its registered
// pose: the fit appended to `fits` (NaN where not judged), a
// DayAlignmentError when it is too low.
void check_prior_fit(const odometry::LidarOdometry& odom, const data::Pose& pose, const odometry::RegistrationMap& map,
                     const odometry::VoxelHashMap& coverage, const DayOdometryConfig& config, const std::string& where,
                     const std::string& day, size_t i, std::vector<Eigen::Vector3d>& normals,
                     std::vector<double>& fits) {
  const odometry::PriorFit fit =
      odometry::prior_fit(odom.frame(), odom.source(), pose, map.voxels(), coverage, config.prior_fit, normals);
  const bool judged = fit.covered > 0 && fit.coverage() >= config.min_prior_coverage;
  const std::string measured = pct(fit.fit()) + " of its points above the ground lie within " +
                               num(config.prior_fit.inlier_distance) + " m of the map where the map covers them";
  if (judged && i == 0 && fit.fit() < config.min_first_scan_prior_fit)
    throw DayAlignmentError(where + ": day " + day + " does not align with the map of " + day_names(map) +
                            ": after registration only " + measured + " (at least " +
                            pct(config.min_first_scan_prior_fit) + " needed); does the day start where day " +
                            map.days().back().name + " started?");
  const double reference = median_fit(fits);
  if (judged && !std::isnan(reference) && fit.fit() < config.min_relative_prior_fit * reference)
    throw DayAlignmentError(where + ": day " + day + " drifted off the map of " + day_names(map) + " at scan " +
                            std::to_string(i) + ": only " + measured + ", against " + pct(reference) +
                            " for the day's scans before it (the median; at least " +
                            pct(config.min_relative_prior_fit) +
                            " of that needed); was part of the recording lost, or does the place differ from the "
                            "earlier days?");
  fits.push_back(judged ? fit.fit() : std::nan(""));
}

}  // namespace

std::vector<Eigen::Vector3d> scan_points(const data::Scan& scan) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(scan.size());
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3d p = scan.point(i).cast<double>();
    if (p.allFinite()) out.push_back(p);
  }
  return out;
}

bool reanchor_on_first_scan(std::span<const Eigen::Vector3d> first, const odometry::VoxelHashMap& rest,
                             const DayOdometryConfig& config, std::vector<data::Pose>& poses) {
  if (poses.size() < 2 || rest.empty()) return false;
  odometry::LidarOdometry again(config.odometry, poses.front(), &rest);
  const odometry::FrameResult& r = again.register_frame(first);
  if (!r.icp.converged) return false;
  std::vector<Eigen::Vector3d> cropped, frame;
  odometry::crop_range(first, config.odometry.min_range, config.odometry.max_range, cropped);
  odometry::voxel_downsample(cropped, 0.5 * config.odometry.voxel_size, frame);
  if (odometry::scan_fit(frame, r.pose, rest, config.inlier_distance).inlier_fraction < config.min_inlier_fraction)
    return false;
  const data::Pose correction = odometry::orthonormalized(poses.front() * r.pose.inverse());
  for (size_t i = 1; i < poses.size(); ++i) poses[i] = odometry::orthonormalized(correction * poses[i]);
  return true;
}

DayOdometry estimate_day_poses(const data::SemanticKittiSequence& seq, const std::string& day,
                               odometry::RegistrationMap* map, const DayOdometryConfig& config,
                               const std::function<void(size_t, size_t)>& progress, const data::Pose& start) {
  DayOdometry out;
  const size_t n = seq.size();
  if (n == 0) return out;
  const odometry::OdometryConfig& oc = config.odometry;
  const bool align = map && !map->empty();
  const std::string where = seq.dir();

  // Align: the first scan against the previous days' map, from the previous day's start.
  data::Pose first = start;
  std::vector<Eigen::Vector3d> points = scan_points(seq.scan(0)), cropped, frame, source;
  if (align) {
    odometry::crop_range(points, oc.min_range, oc.max_range, cropped);
    odometry::voxel_downsample(cropped, 0.5 * oc.voxel_size, frame);
    odometry::voxel_downsample(frame, 1.5 * oc.voxel_size, source);
    std::vector<double> distances;
    for (const double k : config.align_steps) distances.push_back(k * oc.voxel_size);
    const odometry::IcpResult r = odometry::align_coarse_to_fine(source, map->voxels(), map->days().back().start,
                                                                 distances, config.align_max_iterations);
    const odometry::Fit fit = odometry::scan_fit(frame, r.pose, map->voxels(), config.inlier_distance);
    out.first_scan_inliers = fit.inlier_fraction;
    out.first_scan_rms = fit.inlier_rms;
    if (!r.converged)
      throw DayAlignmentError(where + ": day " + day + " does not align with the map of " + day_names(*map) +
                              ": the registration of its first scan did not converge in " +
                              std::to_string(config.align_max_iterations) + " iterations (from the start of day " +
                              map->days().back().name + ")");
    if (fit.inlier_fraction < config.min_inlier_fraction)
      throw DayAlignmentError(where + ": day " + day + " does not align with the map of " + day_names(*map) +
                              ": after registration only " + pct(fit.inlier_fraction) + " of its first scan lies within " +
                              num(config.inlier_distance) + " m of the map (at least " +
                              pct(config.min_inlier_fraction) + " needed); does the day start where day " +
                              map->days().back().name + " started?");
    first = r.pose;
    out.aligned = true;
  }

  // Track the day, the previous days' map beside the local one.
  odometry::LidarOdometry odom(oc, first, align ? &map->voxels() : nullptr);
  std::vector<std::vector<Eigen::Vector3d>> frames;  // for the map, afterwards
  const bool reanchoring = !align && config.reanchor_first_scan;
  const std::vector<Eigen::Vector3d> first_points = reanchoring ? points : std::vector<Eigen::Vector3d>{};
  odometry::VoxelHashMap rest(oc.voxel_size, std::numeric_limits<double>::max(), oc.max_points_per_voxel);
  std::vector<Eigen::Vector3d> normals;
  const auto t_coverage = std::chrono::steady_clock::now();
  const odometry::VoxelHashMap coverage =
      odometry::coverage_map(align ? std::span(map->points()) : std::span<const Eigen::Vector3d>{},
                             config.prior_fit.coverage_voxel);
  double fit_ms = core::ms_since(t_coverage);
  double ms = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) points = scan_points(seq.scan(i));
    const auto t0 = std::chrono::steady_clock::now();
    const odometry::FrameResult& r = odom.register_frame(points);
    ms += core::ms_since(t0);
    const double matched = r.pairable_points ? double(r.icp.correspondences) / double(r.pairable_points) : 0.0;
    if (i > 0 && (!r.icp.converged || matched < config.min_correspondence_fraction))
      throw DayAlignmentError(where + ": odometry lost track of day " + day + " at scan " + std::to_string(i) + ": " +
                              (r.icp.converged ? "only " + pct(matched) + " of the scan found a map point (at least " +
                                                     pct(config.min_correspondence_fraction) + " needed)"
                                               : std::string("the registration did not converge in ") +
                                                     std::to_string(oc.max_iterations) + " iterations"));
    const auto t1 = std::chrono::steady_clock::now();
    if (align) check_prior_fit(odom, r.pose, *map, coverage, config, where, day, i, normals, out.prior_fit);
    fit_ms += core::ms_since(t1);
    out.poses.push_back(r.pose);
    if (reanchoring && i > 0) {
      odometry::crop_range(points, oc.min_range, oc.max_range, cropped);
      odometry::voxel_downsample(cropped, 0.5 * oc.voxel_size, frame);
      rest.update(frame, r.pose);
    }
    if (map) {
      frames.emplace_back();
      odometry::voxel_downsample(points, 0.5 * oc.voxel_size, frames.back());
    }
    if (progress) progress(i + 1, n);
  }
  if (reanchoring) out.reanchored = reanchor_on_first_scan(first_points, rest, config, out.poses);
  out.mean_ms = ms / static_cast<double>(n);
  out.prior_fit_ms = fit_ms / static_cast<double>(n);
  if (map) {
    map->begin_day(day, out.poses.front());
    for (size_t i = 0; i < n; ++i) map->add_scan(frames[i], out.poses[i]);
    map->end_day();
  }
  return out;
}

void add_day_to_map(const data::SemanticKittiSequence& seq, const std::string& day, odometry::RegistrationMap& map,
                    size_t stride) {
  if (seq.size() == 0) return;
  map.begin_day(day, seq.pose(0));
  for (size_t i = 0; i < seq.size(); i += std::max<size_t>(1, stride)) map.add_scan(scan_points(seq.scan(i)), seq.pose(i));
  map.end_day();
}

}  // namespace roctomap::pipeline
