#pragma once
// Data types shared by the readers, the simulator and the map.
#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace roctomap::data {

// A bad input file: the message names the file and what is wrong with it.
class DataError : public std::runtime_error {
 public:
  DataError(const std::string& path, const std::string& problem)
      : std::runtime_error(path + ": " + problem), path_(path) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// One lidar scan in the sensor frame.
struct Scan {
  std::vector<float> xyz;        // [n, 3]
  std::vector<float> intensity;  // [n] or empty (the paper's data has none)
  // Per-point class (roctomap::Class, kIgnoreLabel for "do not care") or empty
  // when the scan is unlabelled.
  std::vector<int32_t> label;
  std::vector<uint32_t> instance;  // [n] or empty: object instance ids
  std::vector<uint16_t> semantic;  // [n] or empty: the dataset's own semantic ids (SemanticKITTI)
  double time = 0.0;               // seconds
  int64_t index = 0;               // frame number within its sequence

  size_t size() const { return xyz.size() / 3; }
  Eigen::Vector3f point(size_t i) const { return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}; }
};

// Sensor-to-world rigid transform of a scan.
using Pose = Eigen::Isometry3d;

}  // namespace roctomap::data
