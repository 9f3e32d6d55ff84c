#pragma once
// What a lidar does to an object between two scans, applied to a training
// cluster (points in the sensor frame): it is seen from another bearing
// (rotation about z), it is a slightly different object (scaling), the range
// noise differs (jitter), some returns are lost (point dropout), and
// something between the sensor and the object hides part of it (occlusion:
// an azimuth wedge of the cluster, as seen from the sensor, goes missing),
// and cars, people, bicycles and the structures around them come in mirror
// images (a reflection across the vertical plane through the centroid).
// The result is in the detector's input frame (centre_points).
#include <limits>
#include <vector>

#include "nn/rng.hpp"

namespace roctomap {

struct ClusterAugmentConfig {
  bool yaw = true;              // uniform rotation about the centroid's z axis
  float scale_min = 0.9f;       // uniform scaling of x, y, z about the centroid
  float scale_max = 1.1f;
  float jitter_sigma = 0.01f;   // m, Gaussian per coordinate, clipped at 3 sigma
  float dropout_max = 0.4f;     // a fraction in [0, dropout_max] of the points is dropped
  float occlusion_prob = 0.3f;  // chance that a wedge is cut out
  float occlusion_max = 0.5f;   // at most this fraction of the cluster's azimuth span
  int min_points = 8;           // dropout and occlusion never leave fewer
  // Chance of the mirror image (y -> -y after the rotation). Frame-level CV
  // on the KITTI sample: car recall +0.03 to +0.06 in every setting measured
  // (docs/DESIGN.md, "Clusters across band boundaries").
  float mirror_prob = 0.5f;
  // After occlusion and dropout, at most this many points: a fresh random
  // subset on every draw, as the detector caps a cluster's points
  // (max_points_per_cluster), so a sample stored with more points shows all
  // of them over the epochs. 0: all.
  int max_points = 0;
};

// No change but centring: what evaluation and the plain (no --augment) run see.
ClusterAugmentConfig no_augmentation();

// `out` = the augmented, centred copy of `points` ([n, 3], sensor frame;
// z measured from `ground_z` where it is finite, centre_points). Scaling is
// about the centroid's vertical axis and the ground, so a scaled object
// still stands where it stood. `out` is reused: no allocation once it has grown.
void augment_cluster(const std::vector<float>& points, const ClusterAugmentConfig& cfg, nn::Rng& rng,
                     std::vector<float>& out, float ground_z = std::numeric_limits<float>::quiet_NaN());

}  // namespace roctomap
