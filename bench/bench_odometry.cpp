// Odometry accuracy on real and simulated data (issue items 6 and 7); one
// workload per invocation, one JSON line per result.
//
//   bench_odometry kitti_drift DAY_DIR DRIVE
//       The KITTI raw drive against its oxts poses: the KITTI odometry
//       metric (translational drift in % and rotational drift in deg/m,
//       averaged over every subsequence of 10, 20, 30, 40 and 50 m), the
//       end-point error, the ATE after a rigid alignment, ms per scan.
//   bench_odometry sim_days ROOT DAY [DAY ...]
//       Simulated days with their poses withheld: each day's poses estimated
//       and aligned to the previous days' map as roctomap infer does it, then
//       compared with the true poses: per day the ATE after a rigid alignment
//       (odometry), the ATE in the common world frame (odometry + day
//       alignment) and the day-to-day alignment error (the rigid transform
//       that best maps the day onto its truth, relative to day one's).
#include <Eigen/Geometry>
#include <algorithm>
#include <cstddef>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "data/kitti_raw.hpp"
#include "data/semantickitti.hpp"
#include "odometry/metrics.hpp"
#include "odometry/preprocess.hpp"
#include "odometry/prior_fit.hpp"
#include "odometry/registration.hpp"
#include "pipeline/day_odometry.hpp"

using namespace roctomap;

namespace {

// The scan's points, with the KITTI vertical-angle correction when
// ROCTOMAP_KITTI_ANGLE (degrees) is set (debugging only).
std::vector<Eigen::Vector3d> kitti_points(const data::KittiRawDrive& drive, size_t i) {
  std::vector<Eigen::Vector3d> p = pipeline::scan_points(drive.scan(i));
  if (const char* a = std::getenv("ROCTOMAP_KITTI_ANGLE")) odometry::correct_vertical_angle(p, std::atof(a) * M_PI / 180);
  if (const char* z = std::getenv("ROCTOMAP_MIN_Z")) std::erase_if(p, [&](const Eigen::Vector3d& q) { return q.z() < std::atof(z); });
  return p;
}

// Odometry settings overridden from the environment (debugging only):
// ROCTOMAP_VOXEL, ROCTOMAP_WARMUP (point-to-plane scans), ROCTOMAP_MAX_POINTS,
// ROCTOMAP_PLANE_REFINEMENT (0 or 1).
odometry::OdometryConfig config_from_env(odometry::OdometryConfig c = {}) {
  if (const char* v = std::getenv("ROCTOMAP_VOXEL")) c.voxel_size = std::atof(v);
  if (const char* v = std::getenv("ROCTOMAP_WARMUP")) c.plane_warmup_scans = std::atoi(v);
  if (const char* v = std::getenv("ROCTOMAP_MAX_POINTS")) c.max_points_per_voxel = std::atoi(v);
  if (const char* v = std::getenv("ROCTOMAP_PLANE_REFINEMENT")) c.plane_refinement = std::atoi(v) != 0;
  return c;
}

int kitti_drift(const std::string& day_dir, const std::string& drive_name) {
  const data::KittiRawDrive drive = data::KittiRawDrive::open(day_dir, drive_name);
  const odometry::OdometryConfig cfg = config_from_env();  // KISS-ICP's defaults for a 100 m lidar, and ours
  odometry::LidarOdometry odom(cfg);
  std::vector<odometry::Pose> truth, est;
  double ms = 0;
  for (size_t i = 0; i < drive.size(); ++i) {
    const std::vector<Eigen::Vector3d> pts = kitti_points(drive, i);
    const auto t0 = std::chrono::steady_clock::now();
    est.push_back(odom.register_frame(pts).pose);
    ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    truth.push_back(drive.pose(0).inverse() * drive.pose(i));
  }
  const std::vector<double> lengths{10, 20, 30, 40, 50};
  const std::vector<odometry::DriftError> errors = odometry::relative_errors(truth, est, lengths);
  for (const odometry::DriftError& e : errors)
    std::printf("{\"bench\": \"kitti_drift\", \"length_m\": %.0f, \"subsequences\": %zu, \"translation_pct\": %.3f, "
                "\"rotation_deg_per_m\": %.5f}\n",
                e.length, e.subsequences, e.translation_pct, e.rotation_deg_per_m);
  const odometry::DriftError m = odometry::mean_drift(errors);
  const odometry::AbsoluteError ate = odometry::absolute_trajectory_error(truth, est);
  std::printf("{\"bench\": \"kitti_drift\", \"length_m\": \"all\", \"scans\": %zu, \"path_m\": %.2f, "
              "\"subsequences\": %zu, \"translation_pct\": %.3f, \"rotation_deg_per_m\": %.5f, "
              "\"end_point_error_m\": %.3f, \"ate_rms_m\": %.3f, \"ms_per_scan\": %.1f}\n",
              drive.size(), odometry::path_length(truth), m.subsequences, m.translation_pct, m.rotation_deg_per_m,
              odometry::end_point_error(truth, est), ate.rms, ms / static_cast<double>(drive.size()));
  return 0;
}

// Per scan: the estimated motion since the last scan against the oxts one
// (translation in m, yaw in deg), the ICP's iterations and pairs, sigma.
int kitti_trace(const std::string& day_dir, const std::string& drive_name) {
  const data::KittiRawDrive drive = data::KittiRawDrive::open(day_dir, drive_name);
  odometry::OdometryConfig cfg;
  if (const char* w = std::getenv("ROCTOMAP_WARMUP")) cfg.plane_warmup_scans = std::atoi(w);
  odometry::LidarOdometry odom{cfg};
  odometry::Pose last_true = odometry::Pose::Identity(), last_est = odometry::Pose::Identity();
  odometry::Pose last_delta = odometry::Pose::Identity();
  for (size_t i = 0; i < drive.size(); ++i) {
    const odometry::FrameResult& r = odom.register_frame(kitti_points(drive, i));
    const odometry::Pose truth = drive.pose(0).inverse() * drive.pose(i);
    const odometry::Pose dt = last_true.inverse() * truth, de = last_est.inverse() * r.pose;
    const auto yaw = [](const odometry::Pose& p) { return std::atan2(p(1, 0), p(0, 0)) * 57.29577951308232; };
    std::printf("scan %2zu  true %6.3f %6.3f %6.3f yaw %6.3f | est %6.3f %6.3f %6.3f yaw %6.3f | it %3d pairs %5zu/%5zu "
                "sigma %.3f conv %d | pos err %.3f\n",
                i, dt.translation().x(), dt.translation().y(), dt.translation().z(), yaw(dt), de.translation().x(),
                de.translation().y(), de.translation().z(), yaw(de), r.icp.iterations, r.icp.correspondences,
                r.source_points, r.sigma, int(r.icp.converged), (truth.translation() - r.pose.translation()).norm());
    const odometry::Pose dev = (last_est * last_delta).inverse() * r.pose;
    const Eigen::Vector3d rpy = de.linear().eulerAngles(2, 1, 0) * 57.29577951308232;
    if (std::getenv("ROCTOMAP_TRACE_DEV"))
      std::printf("        deviation t %.3f angle %.4f deg  est rpy %.3f %.3f %.3f  orth %.2e\n", dev.translation().norm(),
                  odometry::rotation_angle(dev) * 57.29577951308232, rpy.x(), rpy.y(), rpy.z(),
                  (r.pose.linear().transpose() * r.pose.linear() - Eigen::Matrix3d::Identity()).norm());
    if (i > 0) last_delta = last_est.inverse() * r.pose;
    last_true = truth;
    last_est = r.pose;
  }
  return 0;
}

// Scan i registered to scan 0's map (at its true pose) from the identity and
// from the truth, with sigma = 2 m as for a second scan.
int kitti_pair(const std::string& day_dir, const std::string& drive_name, size_t i) {
  const data::KittiRawDrive drive = data::KittiRawDrive::open(day_dir, drive_name);
  const odometry::OdometryConfig c;
  odometry::VoxelHashMap map(c.voxel_size, c.max_range, c.max_points_per_voxel);
  std::vector<Eigen::Vector3d> cropped, frame, source, buffer;
  odometry::crop_range(kitti_points(drive, 0), c.min_range, c.max_range, cropped);
  odometry::voxel_downsample(cropped, 0.5 * c.voxel_size, frame);
  map.update(frame, odometry::Pose::Identity());
  odometry::crop_range(kitti_points(drive, i), c.min_range, c.max_range, cropped);
  odometry::voxel_downsample(cropped, 0.5 * c.voxel_size, frame);
  odometry::voxel_downsample(frame, 1.5 * c.voxel_size, source);
  const odometry::Pose truth = drive.pose(0).inverse() * drive.pose(i);
  const odometry::VoxelHashMap* maps[1] = {&map};
  for (const double sigma : {2.0, 1.0, 0.5}) {
    const odometry::IcpSettings s{3 * sigma, sigma / 3, 500, 1e-4};
    for (const auto& [name, guess] : {std::pair{"identity", odometry::Pose::Identity()}, std::pair{"truth", truth}}) {
      const odometry::IcpResult r = odometry::align_points_to_map(source, maps, guess, s, buffer);
      std::printf("sigma %.1f from %-8s: t %.3f %.3f %.3f (true %.3f %.3f %.3f) it %d conv %d pairs %zu rms %.3f\n",
                  sigma, name, r.pose.translation().x(), r.pose.translation().y(), r.pose.translation().z(),
                  truth.translation().x(), truth.translation().y(), truth.translation().z(), r.iterations,
                  int(r.converged), r.correspondences, r.rms);
    }
  }
  return 0;
}

// The same per-scan trace for a day of a simulated (SemanticKITTI) dataset,
// started at its true first pose: the position error split along and across
// the true direction of travel, and the yaw error.
int seq_trace(const std::string& root, const std::string& day) {
  const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, day, data::default_semantickitti_class_map());
  odometry::LidarOdometry odom{config_from_env(), seq.pose(0)};
  odometry::Pose last_true = seq.pose(0), last_est = seq.pose(0);
  const auto yaw = [](const odometry::Pose& p) { return std::atan2(p(1, 0), p(0, 0)) * 57.29577951308232; };
  for (size_t i = 0; i < seq.size(); ++i) {
    const odometry::FrameResult& r = odom.register_frame(pipeline::scan_points(seq.scan(i)));
    const odometry::Pose dt = last_true.inverse() * seq.pose(i), de = last_est.inverse() * r.pose;
    const Eigen::Vector3d err = seq.pose(i).linear().transpose() * (r.pose.translation() - seq.pose(i).translation());
    std::printf("scan %2zu  true %6.3f %6.3f yaw %7.3f | est %6.3f %6.3f yaw %7.3f | it %3d conv %d pairs %5zu/%5zu "
                "sigma %.3f | err along %6.3f across %6.3f z %6.3f yaw %6.3f pitch %6.3f | dz %6.3f/%6.3f\n",
                i, dt.translation().x(), dt.translation().y(), yaw(dt), de.translation().x(), de.translation().y(),
                yaw(de), r.icp.iterations, int(r.icp.converged), r.icp.correspondences, r.source_points, r.sigma,
                err.x(), err.y(), err.z(), yaw(seq.pose(i).inverse() * r.pose),
                std::asin(-(seq.pose(i).inverse() * r.pose)(2, 0)) * 57.29577951308232, de.translation().z(),
                dt.translation().z());
    last_true = seq.pose(i);
    last_est = r.pose;
  }
  return 0;
}

double percentile(std::vector<double> v, double p) {
  std::erase_if(v, [](double f) { return std::isnan(f); });
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

// Per scan (NaN where not judged): its fit over the median fit of the day's
// judged scans before it, what DayOdometryConfig::min_relative_prior_fit bounds.
double relative_fit(const std::vector<double>& fits, size_t i, double fit) {
  std::vector<double> before(fits.begin(), fits.begin() + static_cast<std::ptrdiff_t>(std::min(i, fits.size())));
  std::erase_if(before, [](double f) { return std::isnan(f); });
  if (before.empty() || std::isnan(fit)) return std::nan("");
  return fit / percentile(before, 0.5);
}

// The drift check's numbers of a day (DayOdometry::prior_fit): the fits'
// lowest, 5th percentile and median, the lowest relative fit, the scans judged.
struct FitSummary {
  double min = 0, p05 = 0, median = 0, min_relative = 0;
  size_t judged = 0;
};
FitSummary summarize_fits(const std::vector<double>& fits) {
  FitSummary s;
  s.judged = static_cast<size_t>(std::count_if(fits.begin(), fits.end(), [](double f) { return !std::isnan(f); }));
  s.min = percentile(fits, 0);
  s.p05 = percentile(fits, 0.05);
  s.median = percentile(fits, 0.5);
  std::vector<double> rel;
  for (size_t i = 0; i < fits.size(); ++i) rel.push_back(relative_fit(fits, i, fits[i]));
  s.min_relative = percentile(rel, 0);
  return s;
}

int sim_days(const std::string& root, const std::vector<std::string>& days) {
  pipeline::DayOdometryConfig cfg;
  cfg.odometry = config_from_env();
  if (const char* v = std::getenv("ROCTOMAP_RELATIVE_PRIOR_FIT")) cfg.min_relative_prior_fit = std::atof(v);
  odometry::RegistrationMap map(cfg.odometry.voxel_size, cfg.odometry.max_points_per_voxel);
  const data::ClassMap cm = data::default_semantickitti_class_map();
  odometry::Pose gauge = odometry::Pose::Identity();  // true world <- estimated world (fixed by day one)
  odometry::Pose first_alignment = odometry::Pose::Identity();
  for (size_t d = 0; d < days.size(); ++d) {
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, days[d], cm);
    const pipeline::DayOdometry est = pipeline::estimate_day_poses(seq, days[d], &map, cfg);  // never sees the poses
    std::vector<odometry::Pose> truth;
    for (size_t i = 0; i < seq.size(); ++i) truth.push_back(seq.pose(i));
    if (d == 0) gauge = truth.front() * est.poses.front().inverse();
    std::vector<odometry::Pose> world;
    for (const odometry::Pose& p : est.poses) world.push_back(gauge * p);
    const odometry::AbsoluteError aligned = odometry::absolute_trajectory_error(truth, world);
    const odometry::AbsoluteError raw = odometry::absolute_trajectory_error(truth, world, false);
    if (d == 0) first_alignment = aligned.alignment;
    const odometry::Pose day_error = first_alignment.inverse() * aligned.alignment;
    const FitSummary fit = summarize_fits(est.prior_fit);
    std::printf("{\"bench\": \"sim_days\", \"day\": \"%s\", \"scans\": %zu, \"path_m\": %.1f, \"ate_rms_m\": %.3f, "
                "\"world_ate_rms_m\": %.3f, \"world_ate_max_m\": %.3f, \"alignment_error_m\": %.3f, "
                "\"alignment_error_deg\": %.3f, \"world_offset_m\": %.3f, \"world_offset_deg\": %.3f, "
                "\"first_scan_inliers\": %.2f, \"prior_fit_min\": %.3f, \"prior_fit_p05\": %.3f, "
                "\"prior_fit_median\": %.3f, \"prior_fit_min_relative\": %.3f, \"prior_fit_scans\": %zu, \"ms_per_scan\": %.1f, \"fit_check_ms_per_scan\": %.1f}\n",
                days[d].c_str(), seq.size(), odometry::path_length(truth), aligned.rms, raw.rms, raw.max,
                day_error.translation().norm(), odometry::rotation_angle(day_error) * 180.0 / 3.14159265358979,
                aligned.alignment.translation().norm(),
                odometry::rotation_angle(aligned.alignment) * 180.0 / 3.14159265358979, est.first_scan_inliers, fit.min,
                fit.p05, fit.median, fit.min_relative, fit.judged, est.mean_ms, est.prior_fit_ms);
    std::fflush(stdout);
  }
  return 0;
}

int wrong_fits(const std::string& root, const std::vector<std::string>& days) {
  pipeline::DayOdometryConfig cfg;
  cfg.min_relative_prior_fit = 0;  // wrong fits are made here, not met
  const size_t stride = std::getenv("ROCTOMAP_PRIOR_STRIDE") ? std::stoul(std::getenv("ROCTOMAP_PRIOR_STRIDE")) : 0;
  const odometry::OdometryConfig& oc = cfg.odometry;
  odometry::RegistrationMap map(oc.voxel_size, oc.max_points_per_voxel);
  const data::ClassMap cm = data::default_semantickitti_class_map();
  const double moves[][2] = {{1, 0}, {-1, 0}, {2.5, 0}, {-2.5, 0}, {5, 0}, {-5, 0}, {6.5, 0}, {-6.5, 0},
                             {0, 1.5}, {0, -1.5}, {0, 3}, {0, -3}};  // m along, across
  for (size_t d = 0; d < days.size(); ++d) {
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, days[d], cm);
    if (d == 0 && stride > 0) {  // the first day from its own poses, every stride-th scan
      pipeline::add_day_to_map(seq, days[d], map, stride);
      continue;
    }
    const odometry::RegistrationMap prior = map.first_days(map.days().size());
    const pipeline::DayOdometry est = pipeline::estimate_day_poses(seq, days[d], &map, cfg);
    if (prior.empty()) continue;
    const odometry::VoxelHashMap coverage = odometry::coverage_map(prior.points(), cfg.prior_fit.coverage_voxel);
    const odometry::VoxelHashMap* maps[1] = {&prior.voxels()};
    std::vector<Eigen::Vector3d> cropped, frame, source, buffer, normals;
    std::vector<double> good, wrong, paired, relative;
    size_t unjudged = 0;
    for (size_t i = 0; i < seq.size(); ++i) {
      odometry::crop_range(pipeline::scan_points(seq.scan(i)), oc.min_range, oc.max_range, cropped);
      odometry::voxel_downsample(cropped, 0.5 * oc.voxel_size, frame);
      odometry::voxel_downsample(frame, 1.5 * oc.voxel_size, source);
      const odometry::Pose& pose = est.poses[i];
      good.push_back(odometry::prior_fit(frame, source, pose, prior.voxels(), coverage, cfg.prior_fit, normals).fit());
      for (const auto& m : moves)
        for (const double sigma : {0.5, 1.0}) {
          odometry::Pose guess = pose;
          guess.translation() += pose.linear() * Eigen::Vector3d(m[0], m[1], 0);
          const odometry::IcpResult r =
              odometry::align_points_to_map(source, maps, guess, {3 * sigma, sigma / 3, 100, 1e-4}, buffer);
          if ((r.pose.translation() - pose.translation()).norm() < 0.5) continue;
          const odometry::PriorFit f = odometry::prior_fit(frame, source, r.pose, prior.voxels(), coverage, cfg.prior_fit, normals);
          if (f.coverage() < cfg.min_prior_coverage) ++unjudged;
          wrong.push_back(f.fit());
          relative.push_back(relative_fit(good, i, f.fit()));
          paired.push_back(double(r.correspondences) / double(source.size()));
        }
    }
    const FitSummary g = summarize_fits(good);
    std::printf("{\"bench\": \"wrong_fits\", \"day\": \"%s\", \"prior_stride\": %zu, \"good_min\": %.3f, "
                "\"good_median\": %.3f, \"good_min_relative\": %.3f, \"wrong\": %zu, \"wrong_unjudged\": %zu, "
                "\"wrong_max\": %.3f, \"wrong_p99\": %.3f, \"wrong_median\": %.3f, \"wrong_max_relative\": %.3f, "
                "\"wrong_p99_relative\": %.3f, \"wrong_paired_median\": %.3f}\n",
                days[d].c_str(), stride, g.min, g.median, g.min_relative, wrong.size(), unjudged,
                percentile(wrong, 1), percentile(wrong, 0.99), percentile(wrong, 0.5), percentile(relative, 1),
                percentile(relative, 0.99), percentile(paired, 0.5));
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 4 && std::strcmp(argv[1], "kitti_drift") == 0) return kitti_drift(argv[2], argv[3]);
    if (argc == 5 && std::strcmp(argv[1], "kitti_pair") == 0)
      return kitti_pair(argv[2], argv[3], std::stoul(argv[4]));
    if (argc == 4 && std::strcmp(argv[1], "seq_trace") == 0) return seq_trace(argv[2], argv[3]);
    if (argc == 4 && std::strcmp(argv[1], "kitti_trace") == 0) return kitti_trace(argv[2], argv[3]);
    if (argc >= 4 && std::strcmp(argv[1], "sim_days") == 0)
      return sim_days(argv[2], std::vector<std::string>(argv + 3, argv + argc));
    if (argc >= 4 && std::strcmp(argv[1], "wrong_fits") == 0)
      return wrong_fits(argv[2], std::vector<std::string>(argv + 3, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_odometry: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: bench_odometry kitti_drift DAY_DIR DRIVE | sim_days ROOT DAY [DAY ...] | wrong_fits ROOT DAY [DAY ...]\n");
  return 2;
}
