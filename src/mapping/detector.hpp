#pragma once
// Single-scan understanding at run time (Sec. III-B): ground removal, adaptive
// clustering, PointNet on every cluster of the scan at once, and the object
// feature propagated to the cluster's points (Eq. 4). Points in no cluster
// (ground, too small or too far to cluster) get the background observation:
// the zero feature and the probabilities of DetectorConfig, so every observed
// map cell receives an observation (docs/DESIGN.md, "Background observation").
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "data/types.hpp"
#include "mapping/clustering.hpp"
#include "mapping/ground.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/params.hpp"
#include "nn/weights_io.hpp"

namespace roctomap::mapping {

struct DetectorConfig {
  GroundConfig ground;
  ClusterConfig cluster;
  // Network input per cluster: at most this many points, taken at an even
  // stride (deterministic); the pooled feature barely changes and a 20,000
  // point wall costs as much as a car. 0: all points. 64 keeps a paper-preset
  // scan within 50 ms (docs/DESIGN.md, "The network's input cap").
  int max_points_per_cluster = 64;
  // The network's input frame: x, y centred on the cluster's mean and z
  // measured from the ground under the cluster (Cluster::ground_z), so the
  // network sees whether an object stands on the road or floats above it
  // (frame-level CV on the KITTI sample, seeds 1-3, against centred: mean
  // accuracy 0.594 -> 0.664, car recall 0.63 -> 0.72; docs/DESIGN.md, "Height
  // above the ground", "The ground around the object"). Off: every
  // coordinate centred on the mean (detectors trained before; their weight
  // files and bundles say so, and load with it off).
  bool z_from_ground = true;
  // The background observation's class probabilities: background gets this,
  // the other classes share the rest evenly.
  float unclustered_background_prob = 0.97f;
};

struct DetectorTimings {
  double ground_ms = 0, cluster_ms = 0, network_ms = 0, total_ms = 0;
};

struct ScanDetection {
  std::vector<uint8_t> ground;     // [n] 1 for ground points
  std::vector<Cluster> clusters;   // S clusters
  std::vector<int32_t> cluster_of; // [n] cluster index, -1 for points in none
  // [S + 1, 256] and [S + 1, classes]: row s < S is cluster s, row S the
  // background observation of every point in no cluster.
  nn::Tensor features;
  nn::Tensor probs;
  DetectorTimings timings;

  int64_t num_clusters() const { return static_cast<int64_t>(clusters.size()); }
  // The row of `features` / `probs` that point i observes.
  int32_t row(size_t i) const { return cluster_of[i] >= 0 ? cluster_of[i] : static_cast<int32_t>(clusters.size()); }
};

// The input frame as detector weight files record it (their meta attribute
// "input_normalisation"), and back from the meta of the file `path`: its
// z_from_ground, none when the file has no record (it runs in the
// configured frame); an unknown value is a WeightsError naming `path`.
std::string detector_input_attribute(bool z_from_ground);
std::optional<bool> detector_input_of(const nn::WeightsMeta& meta, const std::string& path);

class Detector {
 public:
  // An untrained network (seeded initialisation): load() or store() fills it.
  explicit Detector(const DetectorConfig& config = {}, uint64_t seed = 1);
  // Loads detector weights (architecture checked); nn::WeightsError naming the
  // file. The file's input frame (detector_input_attribute) sets
  // config().z_from_ground.
  Detector(const std::string& weights_path, const DetectorConfig& config = {});

  void load(const std::string& weights_path);
  ScanDetection detect(const data::Scan& scan) const;

  // The steps of detect() before the network: ground removal and clustering
  // of the finite non-ground points (non-finite points are in no cluster and
  // not ground). Fills ground, clusters, cluster_of and the two timings; no
  // features or probabilities. Training samples come from here too, so they
  // are exactly the clusters the detector sees at run time.
  static ScanDetection segment(const data::Scan& scan, const DetectorConfig& config);
  // The points of a cluster that the network sees: all of them, or
  // max_points taken at an even stride (indices[floor(k * n / max_points)]).
  static std::vector<int32_t> network_points(const Cluster& cluster, int max_points);

  const DetectorConfig& config() const { return config_; }
  const nn::PointNet& model() const { return *model_; }
  nn::PointNet& model() { return *model_; }
  nn::ParamStore& store() { return *store_; }

 private:
  DetectorConfig config_;
  std::unique_ptr<nn::ParamStore> store_;
  std::unique_ptr<nn::PointNet> model_;
};

}  // namespace roctomap::mapping
