#pragma once
// The simulated long-term dataset: one SemanticKITTI sequence per day of the
// parking lot, all in one world frame.
//
//   DIR/sequences/SS/velodyne/NNNNNN.bin   float32 x y z reflectance (0), sensor frame
//   DIR/sequences/SS/labels/NNNNNN.label   uint32 semantic id | instance id << 16
//   DIR/sequences/SS/poses.txt             3x4 row-major lidar-to-world per scan
//   DIR/sequences/SS/times.txt             seconds since the day's start
//   DIR/sequences/SS/calib.txt             Tr = identity (so poses are lidar poses), dummy P0..P3
//   DIR/sequences/SS/day.yaml              day index and absolute start time (s)
//   DIR/bev_dayNN.png                      bird's-eye views of chosen days
//   DIR/summary.json                       written last: its presence marks a complete dataset
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sim/hdl32_sensor.hpp"
#include "sim/parking_lot.hpp"
#include "core/classes.hpp"

namespace roctomap::sim {

struct SimConfig {
  // Dataset
  std::string preset = "small";  // recorded in summary.json
  int days = 14;
  int scans_per_day = 80;
  int turn_stride = 0;      // sensor turns between written scans; 0: spread the day's scans over its whole loop
  double rate_hz = 10.0;    // sensor turns per second
  uint64_t seed = 1;
  // Sensor and world
  Hdl32Config sensor;
  LotConfig lot;
  // Output
  std::vector<int> bev_days{1};  // days drawn as DIR/bev_dayNN.png
  int bev_scans = 30;            // scans drawn per day at most, evenly spread
  bool force = false;            // replace a dataset already in the output folder
};

// "small": 14 short days of 80 scans at 512 azimuth steps (about 14,000
// points per scan), for tests and quick runs. "paper": the HDL-32E's full
// 2,170 steps (about 59,000 returns of 69,440 rays per scan) and 400 scans
// per day. std::invalid_argument for other names.
SimConfig preset(const std::string& name);

// Day k (1-based) starts at (k - 1) days + 9 h, in seconds.
inline double day_start_time(int day) { return (day - 1) * 86400.0 + 9.0 * 3600.0; }

struct DayStats {
  int day = 0;
  int scans = 0;
  double mean_points = 0.0;  // per scan
  double seconds = 0.0;      // wall time
};

struct SimSummary {
  std::string preset;
  uint64_t seed = 0;
  int days = 0, scans_per_day = 0, azimuth_steps = 0;
  int64_t scans = 0;
  double mean_points_per_scan = 0.0;
  std::map<uint16_t, uint64_t> points_per_semantic;  // SemanticKITTI id -> points
  std::array<uint64_t, kNumClasses> points_per_class{};  // the paper's classes
  uint64_t points_unlabeled = 0;
  std::vector<DayStats> per_day;
  double wall_seconds = 0.0;
};

using ProgressFn = std::function<void(const DayStats&)>;

// Simulates and writes the dataset into out_dir (created if missing).
// std::runtime_error when out_dir already holds sequences/ and !cfg.force;
// with force, the old sequences/, bev_day*.png and summary.json are removed
// first. std::invalid_argument for an invalid config. The files depend on
// the config and seed only, not on the number of threads.
SimSummary simulate_dataset(const SimConfig& cfg, const std::string& out_dir, const ProgressFn& progress = {});

}  // namespace roctomap::sim
