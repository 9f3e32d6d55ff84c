#pragma once
// SemanticKITTI's sequence layout (also what the lidar simulator writes):
//
//   ROOT/sequences/SS/velodyne/NNNNNN.bin   scans (see velodyne_bin.hpp)
//   ROOT/sequences/SS/labels/NNNNNN.label   uint32 per point: lower 16 bits the
//                                           semantic id, upper 16 the instance id
//   ROOT/sequences/SS/poses.txt             one 3x4 row-major matrix P per scan
//   ROOT/sequences/SS/times.txt             seconds, one per scan
//   ROOT/sequences/SS/calib.txt             "Tr: 12 numbers" (lidar -> camera)
//   ROOT/sequences/SS/day.yaml              optional: the day's absolute start time
//                                           (day_meta.hpp; our long-term datasets)
//
// poses.txt holds camera poses in the frame of the first camera, as in KITTI
// odometry; the lidar's world pose is Tr^-1 * P * Tr. Without calib.txt, Tr is
// the identity (poses.txt then holds lidar poses directly).
//
// Long-term data: one sequence per day of recording, and all sequences of one
// ROOT share one world frame, so a map built from day 1 is queried with the
// poses of day 2 unchanged. Aligning the days is the job of whoever writes
// the poses.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "data/class_map.hpp"
#include "data/types.hpp"

namespace roctomap::data {

// Where SemanticKittiSequence::open takes the poses from: the sequence's own
// poses.txt (path empty), another poses file (estimated poses kept outside the
// user's data folder), or, with optional, none when SEQ/poses.txt is absent
// (odometry, which estimates them; pose() then throws).
struct PoseSource {
  std::string path;
  bool optional = false;
};

class SemanticKittiSequence {
 public:
  // Opens ROOT/sequences/SEQ and validates everything but the scan and label
  // contents: the folder and velodyne/ exist; poses.txt and times.txt have
  // one valid entry per scan (12 finite numbers with an orthonormal rotation;
  // one finite, non-decreasing time); when labels/ exists, every scan has a
  // label file. Each problem is a DataError naming the file.
  static SemanticKittiSequence open(const std::string& root, const std::string& seq, const ClassMap& class_map,
                                    const PoseSource& poses = {});

  size_t size() const { return scan_paths_.size(); }
  // Scan i: points, time, frame index (from its file name) and, when the
  // sequence has labels, classes through the class map, instance ids and the
  // raw semantic ids.
  // DataError when its label count differs from its point count.
  Scan scan(size_t i) const;
  const Pose& pose(size_t i) const;
  bool has_poses() const { return !poses_.empty() || scan_paths_.empty(); }
  double time(size_t i) const { return times_.at(i); }
  bool has_labels() const { return has_labels_; }
  const Pose& lidar_to_camera() const { return tr_; }  // Tr of calib.txt
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::vector<std::string> scan_paths_;
  std::vector<std::string> label_paths_;  // empty without labels
  std::vector<int64_t> frames_;
  std::vector<Pose> poses_;  // lidar -> world
  std::vector<double> times_;
  Pose tr_ = Pose::Identity();
  bool has_labels_ = false;
  ClassMap class_map_;
};

// True when ROOT/sequences/SEQ/poses.txt exists.
bool has_poses_file(const std::string& root, const std::string& seq);

// Names of the folders under ROOT/sequences, sorted; DataError when ROOT has
// no sequences folder.
std::vector<std::string> list_sequences(const std::string& root);

// A .label file: semantic id (< 2^16) | instance id (< 2^16) << 16 per point.
// `instance_ids` may be empty (all 0). Atomic. std::invalid_argument for ids
// out of range or mismatched lengths.
void write_label_file(const std::string& path, const std::vector<uint32_t>& semantic_ids,
                      const std::vector<uint32_t>& instance_ids);
// The same from the packed entries (semantic | instance << 16), as they are.
void write_label_file(const std::string& path, std::span<const uint32_t> raw);

// The raw uint32 entries of a .label file; DataError for a missing file, a
// size that is not a multiple of 4, or a count other than expected_count.
std::vector<uint32_t> read_label_file(const std::string& path, size_t expected_count);

// How poses.txt and times.txt print their numbers: printf's %.{precision}g
// (the default, 17 digits, gives every double back exactly) or, scientific,
// %.{precision}e (the simulator's compact files).
struct NumberFormat {
  bool scientific = false;
  int precision = 17;
};

// poses.txt from lidar world poses (written as Tr * pose * Tr^-1, the inverse
// of the reader; the pose itself when Tr is the identity) and times.txt;
// atomic. One line per pose (12 numbers) or time.
void write_poses(const std::string& path, const std::vector<Pose>& poses, const Pose& Tr = Pose::Identity(),
                 NumberFormat format = {});
void write_times(const std::string& path, const std::vector<double>& times, NumberFormat format = {});
// calib.txt: the camera projections P0..P3 as identity placeholders (a lidar
// dataset has no cameras) and Tr (lidar -> camera). Atomic.
void write_calib(const std::string& path, const Pose& Tr = Pose::Identity());

// Readers of poses.txt (lidar world poses Tr^-1 * P * Tr) and times.txt.
std::vector<Pose> read_poses(const std::string& path, const Pose& Tr = Pose::Identity());
std::vector<double> read_times(const std::string& path);

}  // namespace roctomap::data
