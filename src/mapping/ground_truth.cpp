#include "mapping/ground_truth.hpp"

#include <octomap/OcTree.h>

#include <array>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "data/point_cloud_io.hpp"
#include "mapping/occupancy.hpp"
#include "mapping/side_file.hpp"
#include "core/atomic_file.hpp"
#include "core/classes.hpp"

namespace roctomap::mapping {
namespace {

// The dynamic classes whose overlap in one cell makes it "do not care".
constexpr uint8_t kDynPedestrian = 1, kDynCyclist = 2, kDynMovingCar = 4;

uint8_t dynamic_bit(int32_t cls, bool has_semantic, uint16_t semantic) {
  if (has_semantic) {
    switch (semantic) {
      case 30: case 254: return kDynPedestrian;  // person, moving-person
      case 31: case 253: return kDynCyclist;     // bicyclist, moving-bicyclist
      case 252: return kDynMovingCar;            // moving-car
      default: return 0;
    }
  }
  if (cls == kPedestrian) return kDynPedestrian;
  if (cls == kCyclist) return kDynCyclist;
  return 0;
}

struct CellCounts {
  std::array<uint32_t, kNumClasses> cls{};
  uint32_t ignore = 0;
  uint8_t dynamic = 0;
};

uint64_t pack_key(const octomap::OcTreeKey& k) { return uint64_t{k[0]} | uint64_t{k[1]} << 16 | uint64_t{k[2]} << 32; }

int32_t decide(const CellCounts& c, double majority) {
  uint32_t total = 0, best = 0;
  int32_t best_cls = kIgnoreLabel;
  for (int k = 0; k < kNumClasses; ++k) {
    total += c.cls[k];
    if (c.cls[k] > best) {
      best = c.cls[k];
      best_cls = k;
    }
  }
  if (total == 0) return kIgnoreLabel;                       // only "do not care" points
  if (std::popcount(c.dynamic) >= 2) return kIgnoreLabel;    // dynamic classes overlap
  if (best <= majority * total) return kIgnoreLabel;         // no clear majority
  return best_cls;
}

}  // namespace

void GroundTruthMap::add(const GroundTruthCell& c) {
  const uint64_t k = pack(c.key);
  auto [it, fresh] = index_.emplace(k, cells_.size());
  if (!fresh) throw std::invalid_argument("GroundTruthMap::add: duplicate cell");
  cells_.push_back(c);
}

int32_t GroundTruthMap::label_at(const uint16_t key[3]) const {
  auto it = index_.find(pack(key));
  return it == index_.end() ? kNoCell : cells_[it->second].label;
}

std::vector<int64_t> GroundTruthMap::cells_per_label() const {
  std::vector<int64_t> n(kNumClasses + 1, 0);
  for (const auto& c : cells_) ++n[c.label >= 0 ? c.label : kNumClasses];
  return n;
}

// Per-cell label counts in first-seen order, so the output does not depend
// on hashing; shared by the scan and annotation paths.
class CellAccumulator {
 public:
  explicit CellAccumulator(double resolution) : tree_(resolution) {}
  // The counts of the cell of world point w, or null outside the map's extent.
  CellCounts* at(const Eigen::Vector3d& w) {
    octomap::OcTreeKey key;
    if (!key_checked(tree_, w.x(), w.y(), w.z(), key)) return nullptr;
    auto [it, fresh] = counts_.try_emplace(pack_key(key));
    if (fresh) order_.push_back(it->first);
    return &it->second;
  }
  GroundTruthMap finish(double majority) const {
    GroundTruthMap map(tree_.getResolution());
    for (uint64_t packed : order_) {
      const CellCounts& c = counts_.at(packed);
      GroundTruthCell cell{{static_cast<uint16_t>(packed & 0xFFFF), static_cast<uint16_t>((packed >> 16) & 0xFFFF),
                            static_cast<uint16_t>((packed >> 32) & 0xFFFF)},
                           decide(c, majority), c.ignore};
      for (uint32_t v : c.cls) cell.points += v;
      map.add(cell);
    }
    return map;
  }

 private:
  octomap::OcTree tree_;
  std::unordered_map<uint64_t, CellCounts> counts_;
  std::vector<uint64_t> order_;
};

GroundTruthMap build_ground_truth(const data::SemanticKittiSequence& day, const GroundTruthConfig& config) {
  if (!day.has_labels()) throw data::DataError(day.dir(), "the sequence has no labels: no ground truth can be built");
  CellAccumulator cells(config.resolution);
  const double max_r2 = config.max_range * config.max_range;
  for (size_t i = 0; i < day.size(); ++i) {
    const data::Scan scan = day.scan(i);
    const data::Pose& pose = day.pose(i);
    const bool has_semantic = scan.semantic.size() == scan.size();
    for (size_t k = 0; k < scan.size(); ++k) {
      const Eigen::Vector3d p = scan.point(k).cast<double>();
      if (p.squaredNorm() > max_r2) continue;
      CellCounts* c = cells.at(pose * p);
      if (c == nullptr) continue;
      const int32_t cls = scan.label[k];
      if (cls < 0) {
        ++c->ignore;
        continue;
      }
      ++c->cls[cls];
      c->dynamic |= dynamic_bit(cls, has_semantic, has_semantic ? scan.semantic[k] : 0);
    }
  }
  return cells.finish(config.majority);
}

GroundTruthMap ground_truth_from_annotation(const data::Scan& annotation, const GroundTruthConfig& config) {
  if (annotation.label.size() != annotation.size())
    throw std::invalid_argument("ground_truth_from_annotation: the annotation has no labels");
  CellAccumulator cells(config.resolution);
  for (size_t k = 0; k < annotation.size(); ++k) {
    CellCounts* c = cells.at(annotation.point(k).cast<double>());
    if (c == nullptr) continue;
    const int32_t cls = annotation.label[k];
    if (cls < 0 || cls >= kNumClasses)
      ++c->ignore;
    else
      ++c->cls[cls];
  }
  return cells.finish(config.majority);
}

std::string find_annotation(const std::string& sequence_dir) {
  for (const char* name : {"annotation.ply", "annotation.pcd"}) {
    const std::filesystem::path p = std::filesystem::path(sequence_dir) / name;
    if (std::filesystem::is_regular_file(p)) return p.string();
  }
  return "";
}

void label_from_ground_truth(data::Scan& scan, const data::Pose& pose, const GroundTruthMap& map) {
  octomap::OcTree tree(map.resolution());
  scan.label.assign(scan.size(), kIgnoreLabel);
  for (size_t k = 0; k < scan.size(); ++k) {
    const Eigen::Vector3d w = pose * scan.point(k).cast<double>();
    octomap::OcTreeKey key;
    if (!key_checked(tree, w.x(), w.y(), w.z(), key)) continue;
    const uint16_t kk[3] = {key[0], key[1], key[2]};
    const int32_t l = map.label_at(kk);
    scan.label[k] = l == GroundTruthMap::kNoCell ? kIgnoreLabel : l;
  }
}

void save_ground_truth(const std::string& path, const GroundTruthMap& map) {
  data::Scan cloud;
  cloud.xyz.reserve(map.cells().size() * 3);
  cloud.label.reserve(map.cells().size());
  const octomap::OcTree tree(map.resolution());  // key <-> coordinate conversion
  for (const auto& c : map.cells()) {
    const octomap::point3d p = tree.keyToCoord(octomap::OcTreeKey(c.key[0], c.key[1], c.key[2]));
    cloud.xyz.insert(cloud.xyz.end(), {p.x(), p.y(), p.z()});
    cloud.label.push_back(c.label);
  }
  const std::vector<int64_t> per = map.cells_per_label();
  nlohmann::json side = {{"format", "roctomap ground truth"},
                         {"version", 1},
                         {"resolution", map.resolution()},
                         {"cells", map.cells().size()},
                         {"cells_per_label", {{"background", per[0]}, {"car", per[1]}, {"pedestrian", per[2]},
                                              {"cyclist", per[3]}, {"ignore", per[4]}}}};
  const std::string side_path = path + ".json";
  core::AtomicWrite out(side_path);
  {
    std::ofstream f(out.temp());
    f << side.dump(2) << '\n';
    if (!f) throw data::DataError(side_path, "write failed");
  }
  data::write_point_cloud(path, cloud, true);
  out.commit();
}

GroundTruthMap load_ground_truth(const std::string& path, double expected_resolution) {
  const double res = read_resolution_side_file(path + ".json", "a ground-truth map");
  if (expected_resolution > 0 && std::abs(res - expected_resolution) > 1e-9)
    throw data::DataError(path, "ground truth at resolution " + std::to_string(res) + " m, the map uses " +
                                    std::to_string(expected_resolution) + " m");
  const data::Scan cloud = data::read_point_cloud(path);
  if (cloud.label.size() != cloud.size()) throw data::DataError(path, "the cloud has no label field");
  octomap::OcTree tree(res);
  GroundTruthMap map(res);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f p = cloud.point(i);
    octomap::OcTreeKey key;
    if (!key_checked(tree, p.x(), p.y(), p.z(), key))
      throw data::DataError(path, "cell " + std::to_string(i) + " lies outside the map's extent");
    const octomap::point3d c = tree.keyToCoord(key);
    if (std::abs(c.x() - p.x()) > 0.01 * res || std::abs(c.y() - p.y()) > 0.01 * res || std::abs(c.z() - p.z()) > 0.01 * res)
      throw data::DataError(path, "cell " + std::to_string(i) + " is not a cell centre at " + std::to_string(res) + " m");
    const int32_t label = cloud.label[i];
    if (label < kIgnoreLabel || label >= kNumClasses)
      throw data::DataError(path, "cell " + std::to_string(i) + " has label " + std::to_string(label));
    GroundTruthCell cell{{key[0], key[1], key[2]}, label, 0};
    if (map.label_at(cell.key) != GroundTruthMap::kNoCell)
      throw data::DataError(path, "cell " + std::to_string(i) + " appears twice");
    map.add(cell);
  }
  return map;
}

}  // namespace roctomap::mapping
