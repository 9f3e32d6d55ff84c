#pragma once
// Mapping a list of days in order (Sec. IV): every scan through the detector
// and into one SemanticMap, with per-scan callbacks for the things built on
// it (exports, the fusion's training data, timings, a progress bar).
//
// Time: a scan's map time is its times.txt entry plus its day's offset, the
// absolute start time of the day: `start_time` of ROOT/sequences/SS/day.yaml
// when the sequence has one (the simulator writes it), else (SS - 1) days for
// a numeric sequence name SS (so consecutive days are 24 h apart), else the
// previous day's offset plus one day. Frames are counted over the whole run.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/thread_governor.hpp"
#include "data/class_map.hpp"
#include "data/semantickitti.hpp"
#include "mapping/detector.hpp"
#include "mapping/semantic_map.hpp"

namespace roctomap::mapping {

struct DayInfo {
  std::string name;      // sequence folder
  double offset = 0;     // seconds added to the scans' times
  size_t scans = 0;
  int64_t first_frame = 0;  // run frame of the day's first scan
};

// The day's offset (see above); `previous` is the offset of the day before in
// the run, or NaN for the first day.
double day_time_offset(const std::string& root, const std::string& seq, double previous);

struct MapRunConfig {
  int64_t first_frame = 0;  // run frame number of the first scan (to continue a loaded map)
  size_t scan_stride = 1;   // map every k-th scan only
  data::ClassMap class_map = data::default_semantickitti_class_map();
  // Choose each scan's thread count (up to OpenMP's current count) from the
  // scans' times; the results are the same for every count. Off: every scan
  // runs on OpenMP's current count. By default on unless the user fixed the
  // count (--threads N).
  bool adaptive_threads = core::adaptive_threads();
  // Days whose poses come from another file than their own poses.txt
  // (estimated by odometry into the output folder): day -> poses file.
  std::map<std::string, std::string> pose_files;
};

struct ScanRecord {
  const DayInfo& day;
  size_t index;  // scan within the day
  const data::Scan& scan;
  const data::Pose& pose;  // sensor -> world
  const ScanDetection& detection;
  const ScanObservations& observations;
  const ScanTimings& timings;
  double time;    // map time of the scan (with the day's offset)
  int64_t frame;  // run frame
};

struct MapRunCallbacks {
  std::function<void(const DayInfo&)> day_start;
  std::function<void(const ScanRecord&)> scan;
  std::function<void(const DayInfo&)> day_end;
};

// Returns the run frame after the last scan. DataError (naming the file) for
// a bad sequence.
int64_t map_days(const std::string& root, const std::vector<std::string>& days, const Detector& detector,
                 SemanticMap& map, const MapRunConfig& config, const MapRunCallbacks& callbacks);

}  // namespace roctomap::mapping
