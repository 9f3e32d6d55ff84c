#include "train/kitti_samples.hpp"

#include <stdexcept>
#include <string>

#include "data/hdl32.hpp"
#include "data/kitti_object.hpp"
#include "core/classes.hpp"
#include "train/mapping_samples.hpp"

namespace roctomap {
namespace {

// The points of `indices` as a sample, at most `max_points` of them (a random
// subset, drawn with the frame's own generator).
ObjectSample take(const data::Scan& scan, const std::vector<int32_t>& indices, int label, int max_points,
                  nn::Rng& rng) {
  std::vector<int32_t> idx = indices;
  if (static_cast<int>(idx.size()) > max_points) {
    for (int i = 0; i < max_points; ++i) std::swap(idx[i], idx[i + rng.below(idx.size() - i)]);
    idx.resize(max_points);
  }
  ObjectSample s;
  s.label = label;
  s.points.reserve(3 * idx.size());
  for (int32_t k : idx) s.points.insert(s.points.end(), {scan.xyz[3 * k], scan.xyz[3 * k + 1], scan.xyz[3 * k + 2]});
  return s;
}

// The samples of one conversion of the scan (beam elevations shifted by
// `offset_deg`), cut into `scan`.
void conversion_samples(const data::Scan& source_scan, const std::vector<int32_t>& box_of,
                        const std::vector<int>& box_class, const KittiSampleConfig& config, double offset_deg,
                        int64_t source, int view, nn::Rng& rng, std::vector<ObjectSample>& out,
                        KittiSampleStats& st, data::Scan& scan) {
  std::vector<int32_t> kept;
  if (config.to_hdl32) {
    data::Hdl32Config hc;
    hc.elevation_offset_deg = offset_deg;
    scan = data::convert_to_hdl32(source_scan, hc, &kept);
  } else {
    scan = source_scan;
    kept.resize(source_scan.size());
    for (size_t k = 0; k < kept.size(); ++k) kept[k] = static_cast<int32_t>(k);
  }
  const bool boxes = config.samples != KittiSamples::Clusters;
  const bool clusters = config.samples != KittiSamples::Boxes;
  mapping::GroundPlanes planes;
  const std::vector<uint8_t> ground = mapping::ground_mask(scan, config.ground, &planes);
  if (boxes) {
    // Objects: the points of each box.
    std::vector<std::vector<int32_t>> per_box(box_class.size());
    for (size_t k = 0; k < kept.size(); ++k)
      if (box_of[kept[k]] >= 0) per_box.at(static_cast<size_t>(box_of[kept[k]])).push_back(static_cast<int32_t>(k));
    for (size_t b = 0; b < per_box.size(); ++b) {
      if (static_cast<int>(per_box[b].size()) < config.min_object_points) continue;
      out.push_back(take(scan, per_box[b], box_class[b], config.max_points, rng));
      out.back().source = source;
      out.back().view = view;
      out.back().ground_z = mapping::ground_level(scan, planes, per_box[b]);
      ++st.samples_per_class[box_class[b]];
    }
  }
  for (const mapping::Cluster& c : mapping::cluster_scan(scan, ground, config.clusters)) {
    int label = kIgnoreLabel;
    if (clusters) {
      // Every class by the majority of the cluster's points.
      label = majority_label(scan.label, c.indices);
      if (label != kIgnoreLabel && config.skip_mostly_dont_care) {
        // The region holding most of the cluster's points decides: as many
        // do-not-care points (another vehicle's box, a DontCare region, the
        // rim of a box, outside the camera's view) as points of its class,
        // or more, leave it unscored.
        int64_t ignored = 0, top = 0;
        for (int32_t i : c.indices) {
          const int32_t y = scan.label[i];
          if (y < 0 || y >= kNumClasses) ++ignored;
          else if (y == label) ++top;
        }
        if (ignored >= top) label = kIgnoreLabel;
      }
      if (label != kIgnoreLabel && label != kBackground &&
          static_cast<int>(c.indices.size()) < config.min_object_points)
        label = kIgnoreLabel;
    } else {
      // Background only: clusters made only of background points.
      bool all_background = true;
      for (size_t i = 0; all_background && i < c.indices.size(); ++i)
        all_background = scan.label[c.indices[i]] == kBackground;
      if (all_background) label = kBackground;
    }
    if (label == kBackground && static_cast<int>(c.indices.size()) < config.min_background_points)
      label = kIgnoreLabel;
    if (label == kIgnoreLabel) {
      ++st.skipped_clusters;
      continue;
    }
    out.push_back(take(scan, c.indices, label, config.max_points, rng));
    out.back().source = source;
    out.back().view = view;
    out.back().ground_z = mapping::ground_level(scan, planes, c.indices);
    ++st.samples_per_class[label];
  }
}

}  // namespace

double ring_phase_offset_deg(int phase, int phases) {
  constexpr double kSpacing = data::kHdl32BeamSpacingDeg;
  double offset = kSpacing * phase / phases;
  if (offset > 0.5 * kSpacing + 1e-9) offset -= kSpacing;
  return offset;
}

void labelled_scan_samples(const data::Scan& source_scan, const std::vector<int32_t>& box_of,
                           const std::vector<int>& box_class, const KittiSampleConfig& config, int64_t source,
                           nn::Rng& rng, std::vector<ObjectSample>& out, KittiSampleStats& st,
                           data::Scan* converted) {
  if (box_of.size() != source_scan.size())
    throw std::invalid_argument("labelled_scan_samples: " + std::to_string(box_of.size()) + " box indices for " +
                                std::to_string(source_scan.size()) + " points");
  if (config.ring_phases < 1)
    throw std::invalid_argument("labelled_scan_samples: ring_phases must be at least 1, not " +
                                std::to_string(config.ring_phases));
  const int phases = config.to_hdl32 ? config.ring_phases : 1;
  data::Scan local_scan;
  for (int phase = 0; phase < phases; ++phase) {
    data::Scan& scan = converted && phase == 0 ? *converted : local_scan;
    conversion_samples(source_scan, box_of, box_class, config, ring_phase_offset_deg(phase, phases), source, phase,
                       rng, out, st, scan);
  }
  ++st.frames;
}

data::KittiObjectFrame kitti_frame_samples(const std::string& training_dir, int index, const KittiSampleConfig& config,
                                           uint64_t seed, std::vector<ObjectSample>& out, KittiSampleStats& st,
                                           data::Scan* converted) {
  nn::Rng rng(seed * 7919u + static_cast<uint64_t>(index));
  data::KittiObjectFrame frame = data::read_kitti_object_frame(training_dir, index);
  frame.scan.label = data::label_points(frame);
  // Per-point box membership, so that object samples keep exactly the
  // points of their box after the ring conversion.
  std::vector<int32_t> box_of(frame.scan.size(), -1);
  for (size_t b = 0; b < frame.boxes.size(); ++b) {
    if (frame.box_class[b] < kCar) continue;
    for (int32_t k : data::points_in_box(frame.scan, frame.boxes[b])) box_of[k] = static_cast<int32_t>(b);
  }
  labelled_scan_samples(frame.scan, box_of, frame.box_class, config, index, rng, out, st, converted);
  return frame;
}

std::vector<ObjectSample> kitti_object_samples(const std::string& training_dir, const KittiSampleConfig& config,
                                               uint64_t seed, int max_frames, KittiSampleStats* stats) {
  KittiSampleStats local;
  KittiSampleStats& st = stats ? *stats : local;
  std::vector<ObjectSample> out;
  std::vector<int> frames = data::list_labelled_kitti_frames(training_dir);
  if (max_frames > 0 && static_cast<int>(frames.size()) > max_frames) frames.resize(max_frames);
  for (int index : frames) kitti_frame_samples(training_dir, index, config, seed, out, st);
  return out;
}

}  // namespace roctomap
