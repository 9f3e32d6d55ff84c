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
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "data/kitti_raw.hpp"
#include "data/semantickitti.hpp"
#include "odometry/metrics.hpp"
#include "pipeline/day_odometry.hpp"

using namespace roctomap;

namespace {

int kitti_drift(const std::string& day_dir, const std::string& drive_name) {
  const data::KittiRawDrive drive = data::KittiRawDrive::open(day_dir, drive_name);
  odometry::OdometryConfig cfg;  // KISS-ICP's defaults for a 100 m lidar
  odometry::LidarOdometry odom(cfg);
  std::vector<odometry::Pose> truth, est;
  double ms = 0;
  for (size_t i = 0; i < drive.size(); ++i) {
    const std::vector<Eigen::Vector3d> pts = pipeline::scan_points(drive.scan(i));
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

int sim_days(const std::string& root, const std::vector<std::string>& days) {
  odometry::RegistrationMap map(pipeline::DayOdometryConfig{}.odometry.voxel_size);
  const data::ClassMap cm = data::default_semantickitti_class_map();
  pipeline::DayOdometryConfig cfg;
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
    std::printf("{\"bench\": \"sim_days\", \"day\": \"%s\", \"scans\": %zu, \"path_m\": %.1f, \"ate_rms_m\": %.3f, "
                "\"world_ate_rms_m\": %.3f, \"world_ate_max_m\": %.3f, \"alignment_error_m\": %.3f, "
                "\"alignment_error_deg\": %.3f, \"first_scan_inliers\": %.2f, \"ms_per_scan\": %.1f}\n",
                days[d].c_str(), seq.size(), odometry::path_length(truth), aligned.rms, raw.rms, raw.max,
                day_error.translation().norm(), odometry::rotation_angle(day_error) * 180.0 / 3.14159265358979,
                est.first_scan_inliers, est.mean_ms);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 4 && std::strcmp(argv[1], "kitti_drift") == 0) return kitti_drift(argv[2], argv[3]);
    if (argc >= 4 && std::strcmp(argv[1], "sim_days") == 0)
      return sim_days(argv[2], std::vector<std::string>(argv + 3, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_odometry: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: bench_odometry kitti_drift DAY_DIR DRIVE | sim_days ROOT DAY [DAY ...]\n");
  return 2;
}
