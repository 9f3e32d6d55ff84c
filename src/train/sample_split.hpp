#pragma once
// Validation splits of training clusters. Clusters cut from one lidar frame
// share the frame's sensor, range and clutter (and a car seen in one frame is
// in no other): holding out whole frames measures what a new frame gives.
#include <cstdint>
#include <vector>

#include "train/synthetic_objects.hpp"

namespace roctomap {

struct SampleSplit {
  std::vector<ObjectSample> train, val;
};

// Holds out whole sources (ObjectSample::source, e.g. KITTI frames): the
// sources in a seeded random order go to validation until it holds at least
// `fraction` of the samples, so no source is on both sides. Each side keeps
// the samples' order. Samples without a source (-1) stay in training.
SampleSplit split_by_source(const std::vector<ObjectSample>& all, double fraction, uint64_t seed);

}  // namespace roctomap
