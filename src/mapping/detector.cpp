#include "mapping/detector.hpp"

#include <chrono>
#include <cmath>

#include "nn/rng.hpp"
#include "nn/weights_io.hpp"
#include "core/timing.hpp"

namespace roctomap::mapping {
namespace {

using core::Clock;
using core::ms_since;

bool finite_point(const data::Scan& scan, size_t i) {
  return std::isfinite(scan.xyz[3 * i]) && std::isfinite(scan.xyz[3 * i + 1]) && std::isfinite(scan.xyz[3 * i + 2]);
}

// The network's input: every cluster's points (network_points) centred on
// their own mean, accumulated in double as centre_points() does for the
// training batches, so a cluster looks the same at training and run time;
// with z_from_ground, z is measured from the cluster's ground_z instead.
//   points [N, 3], segment [N] in [0, S)
void network_input(const data::Scan& scan, const std::vector<Cluster>& clusters, int max_points, bool z_from_ground,
                   nn::Tensor* points, std::vector<int32_t>* segment) {
  std::vector<std::vector<int32_t>> chosen(clusters.size());
  size_t n = 0;
  for (size_t s = 0; s < clusters.size(); ++s) {
    chosen[s] = Detector::network_points(clusters[s], max_points);
    n += chosen[s].size();
  }
  *points = nn::Tensor::empty(nn::Shape{static_cast<int64_t>(n), 3});
  segment->clear();
  segment->reserve(n);
  float* out = points->data();
  for (size_t s = 0; s < clusters.size(); ++s) {
    const std::vector<int32_t>& idx = chosen[s];
    double c[3] = {0, 0, 0};
    for (int32_t i : idx)
      for (int k = 0; k < 3; ++k) c[k] += scan.xyz[3 * i + k];
    float mean[3];
    for (int k = 0; k < 3; ++k) mean[k] = static_cast<float>(c[k] / static_cast<double>(idx.size()));
    if (z_from_ground) mean[2] = clusters[s].ground_z;
    for (int32_t i : idx)
      for (int k = 0; k < 3; ++k) *out++ = scan.xyz[3 * i + k] - mean[k];
    segment->insert(segment->end(), idx.size(), static_cast<int32_t>(s));
  }
}

}  // namespace

Detector::Detector(const DetectorConfig& config, uint64_t seed)
    : config_(config), store_(std::make_unique<nn::ParamStore>()), model_(std::make_unique<nn::PointNet>(*store_)) {
  nn::Rng rng(seed);
  model_->init(rng);
}

Detector::Detector(const std::string& weights_path, const DetectorConfig& config) : Detector(config) {
  load(weights_path);
}

void Detector::load(const std::string& weights_path) {
  const nn::WeightsMeta meta = nn::load_weights(weights_path, *store_, model_->architecture());
  if (const std::optional<bool> frame = detector_input_of(meta, weights_path)) config_.z_from_ground = *frame;
}

std::string detector_input_attribute(bool z_from_ground) {
  return z_from_ground ? "x, y centred on the cluster centroid, z above the ground under the cluster"
                       : "points centred on the cluster centroid";
}

std::optional<bool> detector_input_of(const nn::WeightsMeta& meta, const std::string& path) {
  const auto it = meta.attributes.find("input_normalisation");
  if (it == meta.attributes.end()) return std::nullopt;
  const std::string& value = it->second;
  if (value == detector_input_attribute(true)) return true;
  if (value == detector_input_attribute(false)) return false;
  throw nn::WeightsError(path + ": unknown detector input_normalisation '" + value + "' (this build knows '" +
                                   detector_input_attribute(true) + "' and '" + detector_input_attribute(false) + "')");
}

std::vector<int32_t> Detector::network_points(const Cluster& cluster, int max_points) {
  const size_t n = cluster.indices.size();
  if (max_points <= 0 || n <= static_cast<size_t>(max_points)) return cluster.indices;
  std::vector<int32_t> out(max_points);
  for (size_t k = 0; k < out.size(); ++k) out[k] = cluster.indices[k * n / max_points];
  return out;
}

ScanDetection Detector::segment(const data::Scan& scan, const DetectorConfig& config) {
  ScanDetection d;
  const size_t n = scan.size();

  // Non-finite points (a broken driver, a reader without checks) take part in
  // nothing: the finite points are processed as a scan of their own and the
  // results mapped back to the original indices.
  std::vector<int32_t> finite;  // finite point k of `compact` is scan point finite[k]
  finite.reserve(n);
  for (size_t i = 0; i < n; ++i)
    if (finite_point(scan, i)) finite.push_back(static_cast<int32_t>(i));
  const bool all_finite = finite.size() == n;
  data::Scan compact;
  if (!all_finite) {
    compact.xyz.reserve(3 * finite.size());
    for (int32_t i : finite) compact.xyz.insert(compact.xyz.end(), &scan.xyz[3 * i], &scan.xyz[3 * i] + 3);
  }
  const data::Scan& s = all_finite ? scan : compact;

  // Ground removal
  auto t0 = Clock::now();
  GroundPlanes planes;
  std::vector<uint8_t> ground = ground_mask(s, config.ground, &planes);
  d.timings.ground_ms = ms_since(t0);

  // Adaptive clustering of the non-ground points
  t0 = Clock::now();
  d.clusters = cluster_scan(s, ground, config.cluster);
  for (Cluster& c : d.clusters) c.ground_z = ground_level(s, planes, c.indices);
  if (!all_finite) {
    for (Cluster& c : d.clusters)
      for (int32_t& i : c.indices) i = finite[i];  // monotone: stays ascending
    d.ground.assign(n, 0);
    for (size_t k = 0; k < finite.size(); ++k) d.ground[finite[k]] = ground[k];
  } else {
    d.ground = std::move(ground);
  }
  d.cluster_of = cluster_ids(d.clusters, n);
  d.timings.cluster_ms = ms_since(t0);
  return d;
}

ScanDetection Detector::detect(const data::Scan& scan) const {
  const auto t_start = Clock::now();
  ScanDetection d = segment(scan, config_);

  // PointNet on all clusters at once (Fig. 3), then the background
  // observation as row S: the zero feature and fixed probabilities.
  const auto t0 = Clock::now();
  const int64_t S = d.num_clusters();
  const int64_t F = model_->config().object_mlp.back(), C = model_->config().num_classes;
  d.features = nn::Tensor::zeros(nn::Shape{S + 1, F});
  d.probs = nn::Tensor::empty(nn::Shape{S + 1, C});
  if (S > 0) {
    nn::Tensor points, features, probs;
    std::vector<int32_t> segment_ids;
    network_input(scan, d.clusters, config_.max_points_per_cluster, config_.z_from_ground, &points, &segment_ids);
    model_->infer(points, segment_ids, S, &features, &probs);
    std::copy(features.data(), features.data() + S * F, d.features.data());
    std::copy(probs.data(), probs.data() + S * C, d.probs.data());
  }
  float* background = d.probs.data() + S * C;
  const float rest = C > 1 ? (1.0f - config_.unclustered_background_prob) / static_cast<float>(C - 1) : 0.0f;
  for (int64_t c = 0; c < C; ++c) background[c] = c == 0 ? config_.unclustered_background_prob : rest;
  d.timings.network_ms = ms_since(t0);
  d.timings.total_ms = ms_since(t_start);
  return d;
}

}  // namespace roctomap::mapping
