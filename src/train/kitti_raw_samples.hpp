#pragma once
// Detector training samples from a KITTI raw drive with tracklet labels
// (DATE/DATE_drive_NNNN_sync/tracklet_labels.xml): more real objects beside
// the object benchmark's frames. Every scan_stride-th scan is labelled from
// its tracklet boxes (kitti_raw.hpp: Car, Pedestrian, Cyclist; other tracked
// types do-not-care), background outside the front camera's view becomes
// do-not-care (the tracks were annotated in that view), and the scan gives
// box and cluster samples as a KITTI object frame does (labelled_scan_samples:
// HDL-32E rings, the run-time ground removal and clustering).
#include <cstdint>
#include <string>
#include <vector>

#include "train/kitti_samples.hpp"

namespace roctomap {

// Samples of DRIVE_DIR's scans 0, stride, 2 stride, ... (consecutive scans,
// 0.1 s apart, see nearly the same objects). `source` of every sample is -1
// (training data, never a held-out frame), or with `source_block` > 0 the
// scan's frame number divided by it: scoring a drive, where the frame
// bootstrap resamples blocks of that many consecutive scans, since
// neighbouring scans see the same objects. DataError naming the file for a
// drive without tracklet_labels.xml, or any malformed file. Deterministic
// for a seed; `stats` counts the scans read as frames.
std::vector<ObjectSample> kitti_raw_samples(const std::string& drive_dir, const KittiSampleConfig& config,
                                            int scan_stride, uint64_t seed, KittiSampleStats* stats = nullptr,
                                            int source_block = 0);

}  // namespace roctomap
