#include "train/cluster_augment.hpp"

#include <algorithm>
#include <cmath>

#include "train/synthetic_objects.hpp"

namespace roctomap {
namespace {

constexpr float kPi = 3.14159265358979f;

// Keeps the points i with keep(i); the order of the rest is unchanged.
template <class Keep>
void filter_points(std::vector<float>& p, Keep keep) {
  size_t w = 0;
  for (size_t i = 0; i < p.size() / 3; ++i) {
    if (!keep(i)) continue;
    for (int k = 0; k < 3; ++k) p[3 * w + k] = p[3 * i + k];
    ++w;
  }
  p.resize(3 * w);
}

// Cuts out a wedge of the cluster's azimuth span as seen from the sensor
// (the origin of the points' frame), unless that leaves fewer than min_points.
void occlude(std::vector<float>& p, const ClusterAugmentConfig& cfg, nn::Rng& rng) {
  const size_t n = p.size() / 3;
  double cx = 0, cy = 0;
  for (size_t i = 0; i < n; ++i) cx += p[3 * i], cy += p[3 * i + 1];
  const float centre = static_cast<float>(std::atan2(cy, cx));
  // Azimuths relative to the centroid's bearing: no wrap-around for any
  // cluster narrower than 180 degrees.
  float lo = 0, hi = 0;
  for (size_t i = 0; i < n; ++i) {
    float a = std::atan2(p[3 * i + 1], p[3 * i]) - centre;
    if (a > kPi) a -= 2 * kPi;
    if (a < -kPi) a += 2 * kPi;
    lo = std::min(lo, a), hi = std::max(hi, a);
  }
  const float width = rng.uniform(0.1f, cfg.occlusion_max) * (hi - lo);
  const float start = rng.uniform(lo, hi - width);
  size_t kept = 0;
  auto outside = [&](size_t i) {
    float a = std::atan2(p[3 * i + 1], p[3 * i]) - centre;
    if (a > kPi) a -= 2 * kPi;
    if (a < -kPi) a += 2 * kPi;
    return a < start || a > start + width;
  };
  for (size_t i = 0; i < n; ++i) kept += outside(i);
  if (static_cast<int>(kept) < cfg.min_points) return;
  filter_points(p, outside);
}

}  // namespace

ClusterAugmentConfig no_augmentation() {
  ClusterAugmentConfig c;
  c.yaw = false;
  c.scale_min = c.scale_max = 1.0f;
  c.jitter_sigma = 0.0f;
  c.dropout_max = 0.0f;
  c.occlusion_prob = 0.0f;
  c.mirror_prob = 0.0f;
  return c;
}

void augment_cluster(const std::vector<float>& points, const ClusterAugmentConfig& cfg, nn::Rng& rng,
                     std::vector<float>& out, float ground_z) {
  out.assign(points.begin(), points.end());
  // Occlusion first: it depends on where the sensor is.
  if (cfg.occlusion_prob > 0 && rng.uniform() < cfg.occlusion_prob) occlude(out, cfg, rng);
  if (cfg.dropout_max > 0) {
    const size_t n = out.size() / 3;
    const float drop = rng.uniform(0.0f, cfg.dropout_max);
    const size_t keep_at_least = static_cast<size_t>(std::max(cfg.min_points, 1));
    if (n > keep_at_least) {
      // Each point survives with 1 - drop; the first keep_at_least survivors
      // are guaranteed by keeping points unconditionally once the rest would
      // not reach the minimum.
      size_t kept = 0;
      filter_points(out, [&](size_t i) {
        const bool survive = rng.uniform() >= drop || kept + (n - i) <= keep_at_least;
        kept += survive;
        return survive;
      });
    }
  }
  if (cfg.max_points > 0 && out.size() / 3 > static_cast<size_t>(cfg.max_points)) {
    // A uniform subset: a partial Fisher-Yates shuffle of the points in place.
    const size_t n = out.size() / 3, m = static_cast<size_t>(cfg.max_points);
    for (size_t i = 0; i < m; ++i) {
      const size_t j = i + rng.below(n - i);
      for (int d = 0; d < 3; ++d) std::swap(out[3 * i + d], out[3 * j + d]);
    }
    out.resize(3 * m);
  }
  centre_points(out, ground_z);
  if (cfg.yaw) rotate_yaw(out, rng.uniform(-kPi, kPi));
  if (cfg.mirror_prob > 0 && rng.uniform() < cfg.mirror_prob)
    for (size_t i = 0; i < out.size() / 3; ++i) out[3 * i + 1] = -out[3 * i + 1];
  if (cfg.scale_max != 1.0f || cfg.scale_min != 1.0f) {
    const float s = rng.uniform(cfg.scale_min, cfg.scale_max);
    for (float& v : out) v *= s;
  }
  if (cfg.jitter_sigma > 0) {
    const float clip = 3 * cfg.jitter_sigma;
    for (float& v : out) v += std::clamp(cfg.jitter_sigma * rng.normal(), -clip, clip);
  }
}

}  // namespace roctomap
