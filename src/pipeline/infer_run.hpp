#pragma once
// `roctomap infer` as a library: the listed days mapped in order, every scan
// through the detector and into one or more semantic maps, and the outputs a
// user looks at written per day and at the end.
//
// Several maps can share one run: the first does everything (occupancy,
// pooling, fusion); the others fuse the same observations with their own
// strategy or MNTD (the experiment's methods and MNTD sweep), since detection,
// occupancy and pooling do not depend on the fusion.
//
//   OUT/days/SS/cells.ply   the day's predicted map: cells observed that day,
//                           with label and class probabilities (+ .json side file)
//   OUT/days/SS/bev.png     its bird's-eye view
//   OUT/map.h5              the whole map, saved (atomically) at the end of every
//                           day (load it to continue with later days)
//   OUT/progress.json       written after each day's map.h5: the days it holds
//                           and the next frame; --resume continues from it
//   OUT/map.ot              ColorOcTree of the occupied cells, coloured by class (octovis)
//   OUT/map.ply             occupied cell centres with label and probabilities
//   OUT/timing.csv          per-scan stage timings (first map's folder)
//   OUT/poses/SS/poses.txt  the poses of a day without its own poses.txt,
//                           estimated by lidar odometry (pipeline/day_poses.hpp)
// Every saved map.h5 also holds the registration map of its days
// (pipeline/registration_map_file.hpp), which aligns later days without poses.
#include <cstdint>
#include <string>
#include <vector>

#include "mapping/detector.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "pipeline/day_odometry.hpp"

namespace roctomap::pipeline {

struct MapOutput {
  std::string name;  // "nap", "lstm", "bayes", "nap_100f", ...
  mapping::SemanticMapConfig config;
  std::string out_dir;
  bool save_map = true;   // map.h5
  bool write_exports = true;  // map.ot, map.ply, bev PNGs
};

struct InferConfig {
  std::string data_root;
  std::vector<std::string> days;
  size_t scan_stride = 1;
  std::string load_map;  // the first map continues from this saved map ("" = a new map)
  // Continue an interrupted run: the maps saved at the end of the last
  // finished day (OUT/map.h5 and OUT/progress.json of every output) are
  // loaded and the days they hold are skipped. A day is either wholly in a
  // saved map or not at all, so nothing is counted twice. Every output must
  // save its map.
  bool resume = false;
  bool progress = true;
  DayOdometryConfig odometry;  // days without poses.txt
};

struct StageMedians {
  double ground_ms = 0, cluster_ms = 0, network_ms = 0, insert_ms = 0, pooling_ms = 0, fusion_ms = 0, total_ms = 0;
};

struct InferSummary {
  int64_t scans = 0;
  double seconds = 0;
  StageMedians median;                          // per scan, first map
  std::vector<std::vector<size_t>> day_cells;   // [map][day] cells in the day's predicted map
  std::vector<size_t> map_cells;                // [map] cells with a payload at the end
  std::vector<size_t> map_bytes;                // [map] memory_bytes() at the end
};

// std::invalid_argument for an empty output list or a fusion map without an
// LSTM; data::DataError for bad input files.
InferSummary run_infer(const InferConfig& config, const mapping::Detector& detector, const nn::FusionLstm* lstm,
                       const std::vector<MapOutput>& outputs);

}  // namespace roctomap::pipeline
