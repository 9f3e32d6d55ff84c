#pragma once
// Simulated single-scan object clusters, as a 32-beam lidar sees them from a
// distance: points on the surfaces facing the sensor, thinned with range, with
// range noise. Used to pretrain the detector where no KITTI directory is given.
#include <cstdint>
#include <limits>
#include <vector>

#include "nn/rng.hpp"

namespace roctomap {

struct ObjectSample {
  std::vector<float> points;  // [n, 3] x, y, z in the sensor frame
  int label = 0;              // Class
  int64_t source = -1;        // the frame it was cut from (KITTI frame number); -1: none
  // Which conversion of its frame it was cut from: 0 the one scored, k > 0
  // the k-th extra ring phase (KittiSampleConfig::ring_phases).
  int view = 0;
  // z of the ground under the object in the sensor frame (mapping::ground_level,
  // or what a simulation knows): the network's z is measured from it. NaN:
  // none known, z is centred on the mean like x and y.
  float ground_z = std::numeric_limits<float>::quiet_NaN();
};

struct SyntheticObjectConfig {
  float min_range = 4.0f;   // m, sensor to object centre
  float max_range = 30.0f;
  float range_noise = 0.02f;  // m, std-dev along the ray
  // Per cluster (a random subset beyond): the detector's input cap
  // (mapping::DetectorConfig::max_points_per_cluster), so training sees what
  // the mapper feeds the network.
  int max_points = 64;
  int min_points = 24;
};

// One cluster of the given class at a random range, bearing and yaw.
ObjectSample simulate_object(int label, const SyntheticObjectConfig& cfg, nn::Rng& rng);

// `per_class` samples of every class, shuffled.
std::vector<ObjectSample> simulate_object_set(int per_class, const SyntheticObjectConfig& cfg,
                                              uint64_t seed);

// The detector's input normalisation: x and y centred on the cluster's
// centroid, z measured from `ground_z` (centred too where it is NaN).
void centre_points(std::vector<float>& points, float ground_z = std::numeric_limits<float>::quiet_NaN());

// Rotates a cluster about the z axis (augmentation).
void rotate_yaw(std::vector<float>& points, float yaw);

}  // namespace roctomap
