#include "train/mapping_samples.hpp"

#include <algorithm>
#include <cmath>

#include "data/semantickitti.hpp"
#include "nn/rng.hpp"
#include "core/classes.hpp"

namespace roctomap {

int majority_label(const std::vector<int32_t>& labels, const std::vector<int32_t>& indices) {
  int64_t votes[kNumClasses] = {};
  int64_t voting = 0;
  for (int32_t i : indices) {
    const int32_t y = labels[i];
    if (y < 0 || y >= kNumClasses) continue;  // "do not care"
    ++votes[y];
    ++voting;
  }
  if (voting == 0) return kIgnoreLabel;
  const int top = static_cast<int>(std::max_element(votes, votes + kNumClasses) - votes);
  return 2 * votes[top] > voting ? top : kIgnoreLabel;  // strictly more than half
}

std::vector<ObjectSample> scan_cluster_samples(const data::Scan& scan, const MappingSampleConfig& config,
                                               MappingSampleStats* stats) {
  MappingSampleStats local;
  MappingSampleStats& st = stats ? *stats : local;
  if (scan.label.size() != scan.size())
    throw std::invalid_argument("scan_cluster_samples: scan " + std::to_string(scan.index) + " has " +
                                std::to_string(scan.label.size()) + " labels for " +
                                std::to_string(scan.size()) + " points");
  const mapping::ScanDetection d = mapping::Detector::segment(scan, config.detector);
  std::vector<ObjectSample> out;
  for (const mapping::Cluster& c : d.clusters) {
    ++st.clusters;
    bool any_vote = false;
    for (int32_t i : c.indices) any_vote = any_vote || (scan.label[i] >= 0 && scan.label[i] < kNumClasses);
    const int y = majority_label(scan.label, c.indices);
    if (y == kIgnoreLabel) {
      ++(any_vote ? st.skipped_no_majority : st.skipped_unlabelled);
      continue;
    }
    ObjectSample s;
    s.label = y;
    s.ground_z = c.ground_z;
    const std::vector<int32_t> idx = mapping::Detector::network_points(c, config.detector.max_points_per_cluster);
    s.points.reserve(3 * idx.size());
    for (int32_t i : idx) s.points.insert(s.points.end(), &scan.xyz[3 * i], &scan.xyz[3 * i] + 3);
    ++st.samples_per_class[y];
    out.push_back(std::move(s));
  }
  ++st.scans;
  st.points += static_cast<double>(scan.size());
  st.timings.ground_ms += d.timings.ground_ms;
  st.timings.cluster_ms += d.timings.cluster_ms;
  st.timings.total_ms += d.timings.ground_ms + d.timings.cluster_ms;
  return out;
}

std::vector<ObjectSample> mapping_cluster_samples(const std::string& root, const std::vector<std::string>& days,
                                                  const MappingSampleConfig& config, MappingSampleStats* stats) {
  MappingSampleStats local;
  MappingSampleStats& st = stats ? *stats : local;
  const size_t stride = static_cast<size_t>(std::max(1, config.scan_stride));
  std::vector<ObjectSample> all;
  for (const std::string& day : days) {
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, day, config.class_map);
    if (!seq.has_labels())
      throw data::DataError(seq.dir() + "/labels", "missing: detector samples need labelled scans");
    for (size_t i = 0; i < seq.size(); i += stride) {
      std::vector<ObjectSample> s = scan_cluster_samples(seq.scan(i), config, &st);
      std::move(s.begin(), s.end(), std::back_inserter(all));
    }
  }
  if (config.max_background_ratio <= 0) return all;

  // Background: a seeded random choice of at most ratio x objects, kept in
  // their original order.
  std::vector<size_t> background;
  for (size_t i = 0; i < all.size(); ++i)
    if (all[i].label == kBackground) background.push_back(i);
  const int64_t objects = static_cast<int64_t>(all.size() - background.size());
  const size_t keep = std::min(background.size(), static_cast<size_t>(std::floor(config.max_background_ratio * objects)));
  if (keep == background.size()) return all;
  nn::Rng rng(config.seed);
  for (size_t k = 0; k < keep; ++k) std::swap(background[k], background[k + rng.below(background.size() - k)]);
  std::vector<uint8_t> drop(all.size(), 0);
  for (size_t k = keep; k < background.size(); ++k) drop[background[k]] = 1;
  std::vector<ObjectSample> out;
  out.reserve(all.size() - (background.size() - keep));
  for (size_t i = 0; i < all.size(); ++i)
    if (!drop[i]) out.push_back(std::move(all[i]));
  st.background_dropped += static_cast<int64_t>(background.size() - keep);
  st.samples_per_class[kBackground] -= static_cast<int64_t>(background.size() - keep);
  return out;
}

}  // namespace roctomap
