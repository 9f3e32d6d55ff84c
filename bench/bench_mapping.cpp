// bench_mapping: one mapping workload per invocation, one JSON line on stdout.
//
//   bench_mapping --row NAME --threads T [--scans S] [--adaptive] [--state-precision fp32|fp16|bf16]
//                 [--max-points N] [--no-band-merge]
//
// Rows (bench/README.md describes each):
//   map_insert_scan  OccupancyMap::insert against plain OctoMap
//                    (OcTree::insertPointCloud(cloud, origin, 60 m, false,
//                    false)) on the same S consecutive scans of a simulated
//                    paper-preset day (HDL-32E, 2,170 azimuth steps), each
//                    side into its own map from empty. reference_ms is plain
//                    OctoMap; ratio = ms / reference_ms.
//   map_scan_end_to_end  One scan through the whole mapper, as mapping runs
//                    do it: Detector::detect (ground removal, clustering, the
//                    untrained PointNet) then SemanticMap::integrate
//                    (transform, occupancy insertion with 300 s retention,
//                    pooling per cell, Nap-LSTM fusion with an untrained
//                    LSTM), on S consecutive paper-preset scans into one map.
//                    ms per stage and total; reference_ms is PCL's clustering
//                    (cluster_reference) against our cluster_ms. The map keeps
//                    its cell states in --state-precision (default: the map's
//                    default); payload_bytes_per_cell is its payload per cell,
//                    and fusion_fp32_ms the fusion of the same observations
//                    into a second map with fp32 states, in the same process
//                    (fusion_ratio_vs_fp32 = fusion_ms / fusion_fp32_ms). With
//                    --adaptive each scan's thread count (up to T) is chosen
//                    by core::ThreadGovernor as `roctomap infer` does by
//                    default; mean_ms (probes included) and one_thread_scans
//                    say what that cost and chose. --max-points N feeds the
//                    network at most N points per cluster (0: all; default:
//                    the detector's default); network_points is the mean
//                    number of points it saw per scan. --no-band-merge
//                    clusters each range band alone (the published scheme,
//                    ClusterConfig::merge_across_bands off).
//   odometry_scan    Lidar odometry (odometry::LidarOdometry, KISS-ICP's
//                    defaults) on the same S consecutive paper-preset scans
//                    (about 59,000 points each), and the mapper end to end
//                    (as map_scan_end_to_end) on them in the same process:
//                    reference_ms is the mapper's time per scan, ratio =
//                    odometry ms / mapper ms (target <= 1/3, so localisation
//                    plus mapping stays real time at 10 Hz).
//
// Medians over the S scans (default 20). The scans are simulated first and
// not timed.
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include "core/thread_governor.hpp"
#include "mapping/clustering.hpp"
#include "mapping/detector.hpp"
#include "mapping/occupancy.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "odometry/lidar_odometry.hpp"
#include "nn/rng.hpp"
#include "sim/hdl32_sensor.hpp"
#include "sim/parking_lot.hpp"
#include "sim/simulate.hpp"

using namespace roctomap;

namespace {

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct WorldScan {
  std::vector<float> xyz;  // [n, 3] world frame
  Eigen::Vector3d origin;
  double time;
  data::Scan sensor;  // the same scan in the sensor frame
  Eigen::Isometry3d pose;
};

// The first `count` of the paper preset's 400 scans of day 1 (consecutive
// scans of one day, as the mapper sees them), in the world frame.
std::vector<WorldScan> paper_scans(int count) {
  const sim::SimConfig cfg = sim::preset("paper");
  const sim::ParkingLot lot(cfg.lot, cfg.seed, 1);
  const sim::Day day = lot.day(1);
  const sim::Scene scene(lot.ground(), day.statics);
  const double every = day.duration() / (cfg.scans_per_day - 1);
  std::vector<WorldScan> out;
  std::vector<sim::Primitive> movers;
  for (int i = 0; i < count; ++i) {
    const double t = every * i;
    const Eigen::Isometry3d pose = lot.robot_pose(day, t);
    movers.clear();
    sim::movers_at(day, t, movers);
    const sim::LidarScan s = sim::scan_hdl32(scene, movers, pose, cfg.sensor, 7000 + i);
    WorldScan w;
    w.origin = pose.translation();
    w.time = t;
    w.pose = pose;
    w.sensor.xyz = s.xyz;
    w.sensor.time = sim::day_start_time(1) + t;
    w.sensor.index = i;
    w.xyz.resize(3 * s.size());
    for (size_t p = 0; p < s.size(); ++p) {
      const Eigen::Vector3f q = (pose * Eigen::Vector3d(s.xyz[3 * p], s.xyz[3 * p + 1], s.xyz[3 * p + 2])).cast<float>();
      std::memcpy(&w.xyz[3 * p], q.data(), 3 * sizeof(float));
    }
    out.push_back(std::move(w));
  }
  return out;
}

bool same_tree(const octomap::OcTree& a, const octomap::OcTree& b) {
  if (a.size() != b.size()) return false;
  auto i = a.begin_leafs(), j = b.begin_leafs();
  for (; i != a.end_leafs() && j != b.end_leafs(); ++i, ++j)
    if (i.getKey() != j.getKey() || i.getDepth() != j.getDepth() || i->getLogOdds() != j->getLogOdds()) return false;
  return i == a.end_leafs() && j == b.end_leafs();
}

void map_insert_scan(int threads, int count) {
  const auto scans = paper_scans(count);
  mapping::OccupancyConfig cfg;
  cfg.retention_s = 0.0;  // the same work as plain OctoMap
  mapping::OccupancyConfig cfg_ret = cfg;
  cfg_ret.retention_s = 300.0;
  mapping::OccupancyMap ours(cfg), ours_ret(cfg_ret);
  octomap::OcTree ref(cfg.resolution);
  ref.setProbHit(cfg.prob_hit);
  ref.setProbMiss(cfg.prob_miss);
  ref.setClampingThresMin(cfg.clamp_min);
  ref.setClampingThresMax(cfg.clamp_max);

  std::vector<double> ms, ms_ret, ref_ms, raycast, update;
  double points = 0;
  for (const auto& s : scans) {
    const size_t n = s.xyz.size() / 3;
    points += double(n) / scans.size();
    octomap::Pointcloud cloud;
    cloud.reserve(n);
    for (size_t p = 0; p < n; ++p) cloud.push_back(s.xyz[3 * p], s.xyz[3 * p + 1], s.xyz[3 * p + 2]);
    const octomap::point3d o(float(s.origin.x()), float(s.origin.y()), float(s.origin.z()));

    auto t0 = std::chrono::steady_clock::now();
    ref.insertPointCloud(cloud, o, cfg.max_range, false, false);
    ref_ms.push_back(ms_since(t0));
    // insertPointCloud (compiled with OpenMP here) sets the thread count to
    // its own; put ours back.
    omp_set_num_threads(threads);

    mapping::ScanInsertion ins;
    t0 = std::chrono::steady_clock::now();
    ours.insert(s.xyz.data(), n, s.origin, s.time, &ins);
    ms.push_back(ms_since(t0));
    raycast.push_back(ins.raycast_ms);
    update.push_back(ins.update_ms);

    t0 = std::chrono::steady_clock::now();
    ours_ret.insert(s.xyz.data(), n, s.origin, s.time, &ins);
    ms_ret.push_back(ms_since(t0));
  }
  const size_t leaves = ref.getNumLeafNodes();
  const double rss = peak_rss_mib();
  std::printf(
      "{\"bench\": \"map_insert_scan\", \"side\": \"ours\", \"threads\": %d, \"omp_threads\": %d, \"scans\": %d, "
      "\"points_per_scan\": %.0f, \"ms\": %.3f, \"reference_ms\": %.3f, \"ratio\": %.3f, "
      "\"raycast_ms\": %.3f, \"update_ms\": %.3f, \"ms_retention_300s\": %.3f, \"identical\": %s, "
      "\"leaves\": %zu, \"tree_bytes_per_leaf\": %.1f, \"ours_bytes_per_leaf\": %.1f, \"peak_rss_mib\": %.1f}\n",
      threads, omp_get_max_threads(), count, points, median(ms), median(ref_ms), median(ms) / median(ref_ms),
      median(raycast), median(update), median(ms_ret), same_tree(ours.tree(), ref) ? "true" : "false", leaves,
      double(ref.memoryUsage()) / double(leaves), double(ours_ret.memory_bytes()) / double(leaves), rss);
}

// adaptive: each scan's thread count (up to `threads`) chosen by a
// ThreadGovernor from the scans' times, as `roctomap infer` does by default.
void map_scan_end_to_end(int threads, int count, mapping::StatePrecision precision, bool adaptive, int max_points,
                         bool band_merge) {
  const auto scans = paper_scans(count);
  mapping::DetectorConfig dc;
  if (max_points >= 0) dc.max_points_per_cluster = max_points;
  dc.cluster.merge_across_bands = band_merge;
  const mapping::Detector detector(dc, 1);  // untrained weights: the timing is the same
  nn::ParamStore store;
  nn::FusionLstm lstm(store);
  nn::Rng rng(2);
  lstm.init(rng);
  mapping::SemanticMapConfig cfg;  // nap fusion, 300 s retention
  cfg.state_precision = precision;
  mapping::SemanticMap map(cfg, &lstm);
  mapping::SemanticMapConfig cfg32 = cfg;
  cfg32.state_precision = mapping::StatePrecision::kF32;
  mapping::SemanticMap map32(cfg32, &lstm);  // the same observations fused with fp32 states
  std::vector<double> ground, cluster, network, transform, insert, pooling, fusion, fusion32, total, pcl;
  double clusters = 0, pcl_clusters = 0, network_points = 0;
  core::GovernedThreads governed(adaptive);  // as mapping::map_days does per scan
  std::vector<int> used;
  for (const auto& s : scans) {
    std::optional<core::GovernedThreads::Unit> unit(std::in_place, governed);
    used.push_back(omp_get_max_threads());
    const auto t0 = std::chrono::steady_clock::now();
    const mapping::ScanDetection det = detector.detect(s.sensor);
    mapping::ScanTimings tm;
    const mapping::ScanObservations& obs = map.integrate(s.sensor, s.pose, det, s.sensor.time, s.sensor.index, &tm);
    total.push_back(ms_since(t0));
    unit.reset();  // the fp32 copy's fusion and PCL's clustering below are not the scan's time
    fusion32.push_back(map32.fuse(obs));
    ground.push_back(det.timings.ground_ms);
    cluster.push_back(det.timings.cluster_ms);
    network.push_back(det.timings.network_ms);
    transform.push_back(tm.transform_ms);
    insert.push_back(tm.insert_ms);
    pooling.push_back(tm.pooling_ms);
    fusion.push_back(tm.fusion_ms);
    clusters += double(det.clusters.size()) / scans.size();
    for (const auto& c : det.clusters)
      network_points += double(mapping::Detector::network_points(c, dc.max_points_per_cluster).size()) / scans.size();
    // PCL's clustering of the same non-ground points (not part of the total).
    std::vector<uint8_t> skip = det.ground;
    for (size_t i = 0; i < s.sensor.xyz.size() / 3; ++i)
      if (!std::isfinite(s.sensor.xyz[3 * i]) || !std::isfinite(s.sensor.xyz[3 * i + 1]) ||
          !std::isfinite(s.sensor.xyz[3 * i + 2]))
        skip[i] = 1;
    const auto t1 = std::chrono::steady_clock::now();
    const auto ref = mapping::cluster_reference(s.sensor, skip, detector.config().cluster);
    pcl.push_back(ms_since(t1));
    pcl_clusters += double(ref.size()) / scans.size();
  }
  const double rss = peak_rss_mib();
  omp_set_num_threads(threads);
  if (adaptive) {  // the governor's choices, scan by scan (stderr)
    std::fprintf(stderr, "map_scan_end_to_end --adaptive: threads (ms) per scan:");
    for (size_t i = 0; i < used.size(); ++i) std::fprintf(stderr, " %d (%.0f)", used[i], total[i]);
    std::fprintf(stderr, "\n");
  }
  double mean_ms = 0, one_thread_scans = 0;
  for (size_t i = 0; i < total.size(); ++i) mean_ms += total[i] / total.size(), one_thread_scans += used[i] == 1;
  std::printf(
      "{\"bench\": \"map_scan_end_to_end\", \"side\": \"ours\", \"threads\": %d, \"omp_threads\": %d, \"scans\": %d, "
      "\"adaptive\": %s, \"mean_ms\": %.3f, \"one_thread_scans\": %.0f, \"ms\": %.3f, \"ground_ms\": %.3f, \"cluster_ms\": %.3f, \"network_ms\": %.3f, \"transform_ms\": %.3f, "
      "\"insert_ms\": %.3f, \"pooling_ms\": %.3f, \"fusion_ms\": %.3f, \"clusters\": %.1f, "
      "\"max_points_per_cluster\": %d, \"band_merge\": %s, \"network_points\": %.0f, \"reference_ms\": %.3f, \"reference_clusters\": %.1f, \"cluster_ratio\": %.3f, \"cells\": %zu, "
      "\"map_bytes\": %zu, \"state_precision\": \"%s\", \"payload_bytes_per_cell\": %zu, "
      "\"fusion_fp32_ms\": %.3f, \"fusion_ratio_vs_fp32\": %.3f, \"peak_rss_mib\": %.1f}\n",
      threads, omp_get_max_threads(), count, adaptive ? "true" : "false", mean_ms, one_thread_scans, median(total),
      median(ground), median(cluster), median(network),
      median(transform), median(insert), median(pooling), median(fusion), clusters, dc.max_points_per_cluster,
      band_merge ? "true" : "false", network_points, median(pcl), pcl_clusters,
      median(cluster) / median(pcl), map.num_cells(), map.memory_bytes(),
      mapping::state_precision_name(precision).c_str(), map.payload_bytes_per_cell(), median(fusion32),
      median(fusion) / median(fusion32), rss);
}

void odometry_scan(int threads, int count) {
  const auto scans = paper_scans(count);
  // The mapper on these scans: the reference.
  const mapping::Detector detector(mapping::DetectorConfig{}, 1);
  nn::ParamStore store;
  nn::FusionLstm lstm(store);
  nn::Rng rng(2);
  lstm.init(rng);
  mapping::SemanticMap map(mapping::SemanticMapConfig{}, &lstm);
  std::vector<double> mapper, odom_ms, iterations;
  for (const auto& s : scans) {
    const auto t0 = std::chrono::steady_clock::now();
    const mapping::ScanDetection det = detector.detect(s.sensor);
    map.integrate(s.sensor, s.pose, det, s.sensor.time, s.sensor.index, nullptr);
    mapper.push_back(ms_since(t0));
  }
  // Odometry: the conversion to double points is part of its time.
  odometry::LidarOdometry odom(odometry::OdometryConfig{});
  std::vector<Eigen::Vector3d> pts;
  double points = 0, source = 0, drift = 0;
  for (const auto& s : scans) {
    const auto t0 = std::chrono::steady_clock::now();
    pts.clear();
    for (size_t i = 0; i < s.sensor.size(); ++i) pts.push_back(s.sensor.point(i).cast<double>());
    const odometry::FrameResult& r = odom.register_frame(pts);
    odom_ms.push_back(ms_since(t0));
    iterations.push_back(r.icp.iterations);
    points += double(pts.size()) / scans.size();
    source += double(r.source_points) / scans.size();
  }
  // Where the odometry ends against the simulator's poses (a sanity check).
  const Eigen::Isometry3d rel_true = scans.front().pose.inverse() * scans.back().pose;
  const Eigen::Isometry3d rel_est = odom.poses().front().inverse() * odom.poses().back();
  drift = (rel_true.inverse() * rel_est).translation().norm();
  std::printf(
      "{\"bench\": \"odometry_scan\", \"side\": \"ours\", \"threads\": %d, \"omp_threads\": %d, \"scans\": %d, "
      "\"ms\": %.3f, \"reference_ms\": %.3f, \"ratio\": %.3f, \"points\": %.0f, \"source_points\": %.0f, "
      "\"icp_iterations\": %.1f, \"end_point_error_m\": %.3f}\n",
      threads, omp_get_max_threads(), count, median(odom_ms), median(mapper), median(odom_ms) / median(mapper), points,
      source, median(iterations), drift);
}

[[noreturn]] void usage(const char* msg) {
  if (msg) std::fprintf(stderr, "bench_mapping: %s\n", msg);
  std::fprintf(stderr,
               "usage: bench_mapping --row map_insert_scan|map_scan_end_to_end|odometry_scan --threads T [--scans S] [--adaptive] "
               "[--state-precision fp32|fp16|bf16] [--max-points N] [--no-band-merge]\n");
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string row;
  int threads = 1, scans = 20;
  bool adaptive = false;
  int max_points = -1;  // -1: the detector's default
  bool band_merge = mapping::ClusterConfig{}.merge_across_bands;
  std::string precision = mapping::state_precision_name(mapping::SemanticMapConfig{}.state_precision);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value for " + a).c_str());
      return argv[++i];
    };
    if (a == "--row") row = value();
    else if (a == "--threads") threads = std::stoi(value());
    else if (a == "--scans") scans = std::stoi(value());
    else if (a == "--adaptive") adaptive = true;
    else if (a == "--state-precision") precision = value();
    else if (a == "--max-points") max_points = std::stoi(value());
    else if (a == "--no-band-merge") band_merge = false;
    else if (a == "-h" || a == "--help") usage(nullptr);
    else usage(("unknown argument " + a).c_str());
  }
  if (threads < 1 || scans < 1) usage("--threads and --scans must be >= 1");
  omp_set_num_threads(threads);
  if (row == "map_insert_scan")
    map_insert_scan(threads, scans);
  else if (row == "map_scan_end_to_end")
    try {
      map_scan_end_to_end(threads, scans, mapping::parse_state_precision(precision), adaptive, max_points, band_merge);
    } catch (const std::invalid_argument& e) {
      usage(e.what());
    }
  else if (row == "odometry_scan")
    odometry_scan(threads, scans);
  else
    usage(row.empty() ? "--row is required" : ("unknown row " + row).c_str());
  return 0;
}
