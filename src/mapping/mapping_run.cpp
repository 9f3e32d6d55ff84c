#include "mapping/mapping_run.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>

#include "data/day_meta.hpp"

namespace roctomap::mapping {
namespace {

constexpr double kDay = 86400.0;

// The number a sequence folder is named by, or -1.
long sequence_number(const std::string& seq) {
  long v = -1;
  const auto [p, ec] = std::from_chars(seq.data(), seq.data() + seq.size(), v);
  return (ec == std::errc() && p == seq.data() + seq.size()) ? v : -1;
}

}  // namespace

double day_time_offset(const std::string& root, const std::string& seq, double previous) {
  const std::filesystem::path yaml = std::filesystem::path(root) / "sequences" / seq / "day.yaml";
  if (const std::optional<double> start = data::read_day_start_time(yaml.string())) return *start;
  const long n = sequence_number(seq);
  if (n >= 0) return static_cast<double>(n - 1) * kDay;
  return std::isnan(previous) ? 0.0 : previous + kDay;
}

int64_t map_days(const std::string& root, const std::vector<std::string>& days, const Detector& detector,
                 SemanticMap& map, const MapRunConfig& config, const MapRunCallbacks& callbacks) {
  int64_t frame = config.first_frame;
  // Each scan's thread count chosen from the scans' times
  // (core/thread_governor.hpp); the caller's count is restored at the end.
  core::GovernedThreads threads(config.adaptive_threads);
  double previous = std::nan("");
  const size_t stride = std::max<size_t>(1, config.scan_stride);
  for (const std::string& name : days) {
    const auto pose_file = config.pose_files.find(name);
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(
        root, name, config.class_map, {pose_file == config.pose_files.end() ? std::string() : pose_file->second});
    DayInfo day;
    day.name = name;
    day.offset = day_time_offset(root, name, previous);
    day.scans = (seq.size() + stride - 1) / stride;
    day.first_frame = frame;
    if (std::isfinite(previous) && day.offset + (seq.size() ? seq.time(0) : 0.0) < previous) {
      throw data::DataError(seq.dir(), "the day starts before the previous day of the run (see day.yaml / the day order)");
    }
    previous = day.offset;
    if (callbacks.day_start) callbacks.day_start(day);
    for (size_t i = 0; i < seq.size(); i += stride) {
      const data::Scan scan = seq.scan(i);
      std::optional<core::GovernedThreads::Unit> unit(std::in_place, threads);
      const ScanDetection detection = detector.detect(scan);
      const double time = day.offset + seq.time(i);
      ScanTimings timings;
      const ScanObservations& obs = map.integrate(scan, seq.pose(i), detection, time, frame, &timings);
      unit.reset();  // the callbacks are not the scan's time
      if (callbacks.scan) callbacks.scan(ScanRecord{day, i / stride, scan, seq.pose(i), detection, obs, timings, time, frame});
      ++frame;
    }
    if (callbacks.day_end) callbacks.day_end(day);
  }
  return frame;
}

}  // namespace roctomap::mapping
