#pragma once
// The ground truth of one day, found in one place for every job (train
// fusion, eval, the experiment, roctomap groundtruth). First found of:
//   1. DIR/SS.ply                    a folder of ground-truth maps (--gt)
//   2. ROOT/groundtruth/SS.ply       the dataset's cache (what `roctomap groundtruth` writes)
//   3. ROOT/sequences/SS/annotation.ply|pcd, the day's annotated map
//   4. the day's labelled scans, read with the class map (default: SemanticKITTI's ids)
#include <map>
#include <string>

#include "mapping/ground_truth.hpp"

namespace roctomap::pipeline {

struct GroundTruthSource {
  std::string dir;        // folder of SS.ply maps; "" for none
  std::string data_root;  // SemanticKITTI-layout root; "" for none (then only `dir`)
  std::string class_map;  // YAML class map of the labelled scans; "" for SemanticKITTI's
  mapping::GroundTruthConfig build;  // majority and range when built (the resolution is the caller's)
  std::map<std::string, std::string> pose_files;  // days without poses.txt: day -> estimated poses (day_poses.hpp)
};

struct DayGroundTruth {
  mapping::GroundTruthMap map;
  // Where it came from: "FILE (fnv64 hex)" for a map or an annotation,
  // "labelled scans of DIR" for scans (with the class map when not the default).
  // It names the ground truth in the observation cache's key.
  std::string source;
};

// The day's ground truth at `resolution` (m), first found of the sources
// above. data::DataError naming the missing file when none is found.
DayGroundTruth day_ground_truth(const GroundTruthSource& source, const std::string& day, double resolution);

// Sources 3 and 4 only (what `roctomap groundtruth` builds): the given
// annotation file, else the day's annotated map, else its labelled scans.
DayGroundTruth build_day_ground_truth(const GroundTruthSource& source, const std::string& day, double resolution,
                                      const std::string& annotation = "");

}  // namespace roctomap::pipeline
