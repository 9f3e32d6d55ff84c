#pragma once
// Mapping a dataset's semantic ids to the paper's classes, in the style of
// SemanticKITTI's `learning_map` (semantic-kitti.yaml):
//
//   learning_map:      # semantic id -> class name or class index
//     10: car
//     30: pedestrian
//     0: ignore
//   default: background  # every id not listed
//
// Class names are roctomap::class_names() plus "ignore" (kIgnoreLabel);
// indices are -1 .. kNumClasses - 1.
#include <cstdint>
#include <map>
#include <string>

namespace roctomap::data {

struct ClassMap {
  std::map<uint32_t, int32_t> map;  // semantic id (16 bits) -> class or kIgnoreLabel
  int32_t default_class = 0;        // for ids not in `map`
  bool operator==(const ClassMap&) const = default;
};

// Reads a class map; DataError naming the file for malformed YAML, a missing
// `learning_map` or `default`, an id that is not a 16-bit integer, or an
// unknown class name or index.
ClassMap load_class_map(const std::string& path);

// SemanticKITTI to the paper's classes (the same table as
// config/class_map_semantickitti.yaml): car 10, moving-car 252 -> car;
// person 30, moving-person 254 -> pedestrian; bicyclist 31, moving-bicyclist
// 253 -> cyclist; unlabeled 0, outlier 1 -> ignore; every other id ->
// background.
ClassMap default_semantickitti_class_map();

// The class of a semantic id. Only the lower 16 bits are used, so a raw
// SemanticKITTI label (instance id in the upper 16 bits) may be passed as is.
int32_t map_label(const ClassMap& cm, uint32_t semantic_id);

}  // namespace roctomap::data
