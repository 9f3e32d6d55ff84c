#pragma once
// ROOT/sequences/SS/day.yaml of a long-term dataset (one sequence per day):
//
//   day: 3
//   start_time: 205200.0  # s, day k starts at (k - 1) * 86400 + 9 * 3600
//   scans: 80
//
// start_time is the day's absolute start in seconds; a scan's absolute time is
// its times.txt entry plus start_time, so the days of a dataset lie on one
// time axis. The other keys are for people reading the folder.
#include <cstddef>
#include <optional>
#include <string>

namespace roctomap::data {

struct DayMeta {
  int day = 1;             // 1-based
  double start_time = 0;   // s, written with one decimal
  size_t scans = 0;
  std::string start_note;  // a YAML comment after start_time (how it was chosen); empty: none
};

// Atomic; DataError naming the file when it cannot be written.
void write_day_yaml(const std::string& path, const DayMeta& meta);

// start_time of a day.yaml; std::nullopt when there is no such file or it has
// no start_time. DataError naming the file for YAML that does not parse or a
// start_time that is not a finite number.
std::optional<double> read_day_start_time(const std::string& path);

}  // namespace roctomap::data
