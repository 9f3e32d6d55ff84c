#pragma once
// `roctomap odometry` as a library: one day's poses estimated from its scans
// (pipeline/day_odometry.hpp) and written as the day's poses.txt, with a plot
// of the path.
//
//   OUT/poses.txt   one 3x4 pose per scan (the SemanticKITTI layout; through
//                   the day's calib.txt Tr when it has one)
//   OUT/path.png    the path from above (x, y); beside the day's own poses
//                   when it has them (then also the ATE in the log)
// OUT is the day's folder unless out_dir is given.
#include <string>

#include "pipeline/day_odometry.hpp"

namespace roctomap::pipeline {

struct OdometryJobConfig {
  std::string data_root;
  std::string day;
  std::string out_dir;   // "" = ROOT/sequences/DAY
  std::string map;       // a map.h5 with a registration map: the day is aligned to its days ("" = none)
  bool force = false;    // replace the poses.txt already in OUT
  bool progress = true;
  DayOdometryConfig odometry;
};

struct OdometryJobResult {
  DayOdometry day;
  std::string poses_path, plot_path;
  double path_length = 0;  // m
  double ate_rms = -1;     // m, against the day's own poses (-1: it has none)
};

// DataError for bad input; DayAlignmentError when the day does not align or
// tracking fails; std::invalid_argument when OUT already has a poses.txt and
// force is off.
OdometryJobResult run_odometry_job(const OdometryJobConfig& config);

}  // namespace roctomap::pipeline
