#pragma once
// Detector fine-tuning samples from the mapping days (Sec. IV-B: the network
// pretrained on KITTI is "fine-tuned with our own dataset"): the clusters the
// run-time detector finds in the days' labelled scans (Detector::segment:
// the same ground removal and clustering), each labelled by the majority of
// its points' labels.
//   - "do not care" points (kIgnoreLabel) do not vote;
//   - a cluster whose top class holds 50 % of the voting points or less, or
//     that has no voting point, is skipped (mixed clusters: a pedestrian
//     next to a car, a person under a tree);
//   - background clusters are far more frequent than objects; at most
//     max_background_ratio x the object clusters of the same call are kept
//     (a seeded random choice), 0 keeps them all (evaluation).
#include <cstdint>
#include <string>
#include <vector>

#include "data/class_map.hpp"
#include "data/types.hpp"
#include "mapping/detector.hpp"
#include "train/synthetic_objects.hpp"

namespace roctomap {

struct MappingSampleConfig {
  mapping::DetectorConfig detector;  // ground removal, clustering, points per cluster
  int scan_stride = 4;               // every k-th scan of a day (consecutive scans see the same objects)
  float max_background_ratio = 3.0f; // background clusters kept per object cluster; 0: all
  uint64_t seed = 1;                 // background subsampling
  data::ClassMap class_map = data::default_semantickitti_class_map();
};

struct MappingSampleStats {
  int64_t scans = 0;
  int64_t clusters = 0;                                          // found by the clustering
  std::vector<int64_t> samples_per_class = std::vector<int64_t>(4, 0);  // kept
  int64_t skipped_no_majority = 0;   // top class <= 50 % of the voting points
  int64_t skipped_unlabelled = 0;    // no voting point (all "do not care")
  int64_t background_dropped = 0;    // by max_background_ratio
  double points = 0;                 // summed over the scans
  mapping::DetectorTimings timings;  // summed over the scans (the network's only in evaluation)
};

// The class of a cluster by the rule above, or kIgnoreLabel (skip it).
// `labels` are the scan's per-point classes.
int majority_label(const std::vector<int32_t>& labels, const std::vector<int32_t>& indices);

// Labelled clusters of one scan (its `label` must be filled): their network
// points (Detector::network_points, not centred) and majority labels.
// Background is not subsampled here. `stats` may be null.
std::vector<ObjectSample> scan_cluster_samples(const data::Scan& scan, const MappingSampleConfig& config,
                                               MappingSampleStats* stats);

// The samples of every scan_stride-th scan of ROOT/sequences/<day> for each
// day, in order, background subsampled. DataError naming the file for a bad
// sequence, or for a day without labels/. `stats` may be null.
std::vector<ObjectSample> mapping_cluster_samples(const std::string& root, const std::vector<std::string>& days,
                                                  const MappingSampleConfig& config,
                                                  MappingSampleStats* stats = nullptr);

}  // namespace roctomap
