#pragma once
// A Velodyne HDL-32E: 32 beams at fixed elevations spinning about the sensor's
// z axis, one return per beam and azimuth step (the nearest surface), range
// noise along the beam and random dropouts. Points are in the sensor frame.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "sim/scene.hpp"

namespace roctomap::sim {

struct Hdl32Config {
  int azimuth_steps = 2170;   // firings per turn: about 2,170 at 10 Hz (about 70,000 rays)
  float max_range = 70.0f;    // m
  float min_range = 1.0f;     // m: closer returns (the robot itself) are discarded
  float range_sigma = 0.02f;  // m, Gaussian noise along the beam
  float dropout = 0.05f;      // probability that a return is lost
};

inline constexpr int kHdl32Beams = 32;

// The beam elevations in degrees, lowest first: (k - 23) * 4/3, that is
// -30.67 .. +10.67 in steps of 1.33.
std::array<double, kHdl32Beams> beam_elevations_deg();

struct LidarScan {
  std::vector<float> xyz;       // [n, 3] sensor frame
  std::vector<uint32_t> label;  // [n] SemanticKITTI: semantic id | instance id << 16
  std::vector<uint8_t> ring;    // [n] beam, 0 = lowest
  size_t size() const { return label.size(); }
};

// One turn at `pose` (sensor to world). `movers` are this instant's dynamic
// primitives. Points come in firing order: azimuth column by column
// (clockwise from the sensor's x axis, as the HDL-32E spins), beams bottom to
// top within a column. The noise is a function of `noise_key` and the ray, so
// the scan does not depend on the number of threads.
LidarScan scan_hdl32(const Scene& scene, std::span<const Primitive> movers, const Eigen::Isometry3d& pose,
                     const Hdl32Config& cfg, uint64_t noise_key);

}  // namespace roctomap::sim
