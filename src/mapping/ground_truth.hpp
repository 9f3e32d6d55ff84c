#pragma once
// The annotated map of one day (Sec. IV-A: "we generate 14 OctoMaps (one for
// each day) within a global coordination system, and annotate the semantic
// objects"), built from the day's labelled scans at the map's resolution:
// a cell's label is the majority class of its labelled points over the day.
// A cell is "do not care" (kIgnoreLabel) when
//   - different dynamic classes passed through it (pedestrian, cyclist and
//     moving car: at least two of them with a point each), or
//   - no class has a clear majority (more than `majority` of its labelled
//     points), or
//   - it holds only points labelled "do not care".
// Cells are addressed by OctoMap's keys at the same resolution as the map, so
// the evaluator compares exactly the cells the map stores.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "data/semantickitti.hpp"

namespace roctomap::mapping {

struct GroundTruthConfig {
  double resolution = 0.4;  // m, the map's (OctoMap) resolution
  double majority = 0.5;    // the top class must hold more than this fraction
  double max_range = 70.0;  // m, points farther from the sensor are not used
};

struct GroundTruthCell {
  uint16_t key[3];        // octomap::OcTreeKey at the resolution
  int32_t label;          // Class or kIgnoreLabel
  uint32_t points;        // labelled points that fell into the cell over the day
};

class GroundTruthMap {
 public:
  GroundTruthMap() = default;
  explicit GroundTruthMap(double resolution) : resolution_(resolution) {}
  double resolution() const { return resolution_; }
  const std::vector<GroundTruthCell>& cells() const { return cells_; }
  void add(const GroundTruthCell& c);
  // The label of the cell with this key, or std::nullopt-like -2 when the map
  // has no such cell.
  static constexpr int32_t kNoCell = -2;
  int32_t label_at(const uint16_t key[3]) const;
  std::vector<int64_t> cells_per_label() const;  // [background, car, pedestrian, cyclist, ignore]

 private:
  static uint64_t pack(const uint16_t key[3]) {
    return uint64_t{key[0]} | uint64_t{key[1]} << 16 | uint64_t{key[2]} << 32;
  }
  double resolution_ = 0.4;
  std::vector<GroundTruthCell> cells_;
  std::unordered_map<uint64_t, size_t> index_;
};

// The day's ground truth from every labelled scan of the sequence (the scans
// need raw SemanticKITTI ids for the moving classes; see Scan::semantic).
GroundTruthMap build_ground_truth(const data::SemanticKittiSequence& day, const GroundTruthConfig& config);

// The paper's own workflow ("we annotate the maps"): a day may come with a
// labelled point-cloud map in the world frame (PCD or PLY with a label field,
// our class ids, e.g. from a point-cloud annotation tool) instead of per-scan
// labels; by convention ROOT/sequences/SS/annotation.ply or .pcd. Its cells
// follow the same majority and "do not care" rules (without the dynamic-class
// rule: an annotation has no motion).
GroundTruthMap ground_truth_from_annotation(const data::Scan& annotation, const GroundTruthConfig& config);
// The annotation file of a day, or "" when it has none.
std::string find_annotation(const std::string& sequence_dir);

// Labels a scan's points from a ground-truth map: each point takes its world
// cell's label (kIgnoreLabel where the map has no cell).
void label_from_ground_truth(data::Scan& scan, const data::Pose& pose, const GroundTruthMap& map);

// Stored as a labelled point cloud of the cell centres (PLY or PCD, by the
// extension; label = class id, ignore = 0xFFFFFFFF) with a JSON side file
// FILE.json holding the resolution and the per-label counts, so the map can be
// opened and corrected in a point-cloud annotation tool. Atomic.
void save_ground_truth(const std::string& path, const GroundTruthMap& map);
// DataError naming the file for a missing side file, a resolution that does
// not match `expected_resolution` (when > 0), or centres off the cell grid.
GroundTruthMap load_ground_truth(const std::string& path, double expected_resolution = 0);

}  // namespace roctomap::mapping
