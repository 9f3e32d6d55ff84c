#pragma once
// Writing one day (sequence) of the SemanticKITTI layout (semantickitti.hpp)
// so that it appears whole or not at all: every file goes into a hidden
// folder beside the target, ROOT/sequences/.SS.tmp.PID, which commit()
// renames to ROOT/sequences/SS. A writer destroyed before commit() (an error
// while importing) removes its folder: no partial day is left behind.
//
// Labels are written as SemanticKITTI ids, so the default class map reads
// them back as the same classes: car 10, pedestrian 30 (person), cyclist 31
// (bicyclist), do not care 0 (unlabeled), background 99 (other-object; any
// id the class map does not list is background). Instance ids go in the
// upper 16 bits.
#include <string>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

struct DayFinish {
  std::vector<double> times;  // absolute seconds, one per scan, non-decreasing
  std::vector<Pose> poses;    // lidar -> world, one per scan; empty: no poses.txt (poses to be estimated)
  Pose lidar_to_camera = Pose::Identity();  // calib.txt's Tr
  std::string start_note;     // day.yaml's comment on start_time
};

class DayWriter {
 public:
  // DataError naming the folder when ROOT/sequences/DAY already exists or
  // DAY is not a number of 1 to 4 digits (SemanticKITTI sequence names).
  DayWriter(const std::string& root, const std::string& day);
  ~DayWriter();
  DayWriter(const DayWriter&) = delete;
  DayWriter& operator=(const DayWriter&) = delete;

  // Scan number size() as velodyne/NNNNNN.bin and, when it has labels,
  // labels/NNNNNN.label. Labels are all or none: DataError for a labelled
  // scan after unlabelled ones or the reverse.
  void add(const Scan& scan);
  size_t size() const { return scans_; }

  // poses.txt (when given), times.txt (relative to day.yaml's start_time, the
  // first time rounded down to 0.1 s so that times.txt + start_time gives the
  // absolute times back), calib.txt, day.yaml; then the rename. Returns the
  // day's folder. std::invalid_argument when the counts do not match the
  // scans; DataError for an empty day or when the day appeared meanwhile.
  std::string commit(const DayFinish& finish);

  // The SemanticKITTI id a class is written as (see above).
  static uint32_t semantic_id(int32_t cls);

 private:
  std::string target_, temp_;
  std::string day_;
  size_t scans_ = 0;
  int labelled_ = -1;  // unknown until the first scan
  bool committed_ = false;
  std::vector<uint32_t> raw_;  // reused label buffer
};

}  // namespace roctomap::data
