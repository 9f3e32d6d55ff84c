#include "sim/hdl32_sensor.hpp"

#include <cmath>
#include <numbers>

#include "sim/hash_rng.hpp"
#include "sim/labels.hpp"

namespace roctomap::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Per azimuth column, the movers whose bounding circle its rays may meet
// (compressed rows: column j holds items[start[j] .. start[j + 1])).
struct ColumnCandidates {
  std::vector<uint32_t> start;
  std::vector<const Solid*> items;
};

ColumnCandidates cull_by_bearing(const std::vector<Solid>& solids, const Eigen::Isometry3d& pose, int columns,
                                 float max_range) {
  const Eigen::Vector3d o = pose.translation();
  const double yaw = std::atan2(pose.linear()(1, 0), pose.linear()(0, 0));
  // Each solid's inclusive column interval (may wrap), or all columns.
  std::vector<std::pair<int, int>> span(solids.size(), {0, -1});
  for (size_t i = 0; i < solids.size(); ++i) {
    const Solid& s = solids[i];
    const double dist = std::hypot(s.cx - o.x(), s.cy - o.y());
    const double r = s.radius_xy + 0.3;  // margin for the sensor's tilt
    if (dist - r > max_range) continue;
    if (dist <= r) {
      span[i] = {0, columns - 1};
      continue;
    }
    const double half = std::asin(r / dist) + 0.03;
    // Column j looks at sensor azimuth -2 pi j / columns.
    const double azimuth = std::atan2(s.cy - o.y(), s.cx - o.x()) - yaw;
    const double centre = -azimuth * columns / kTwoPi;
    const double w = half * columns / kTwoPi;
    span[i] = {static_cast<int>(std::floor(centre - w)), static_cast<int>(std::ceil(centre + w))};
  }
  auto wrap = [columns](int j) { return ((j % columns) + columns) % columns; };
  auto each_column = [&](size_t i, auto&& f) {
    const auto [j0, j1] = span[i];
    if (j1 - j0 + 1 >= columns) {
      for (int j = 0; j < columns; ++j) f(j);
    } else {
      for (int j = j0; j <= j1; ++j) f(wrap(j));
    }
  };
  ColumnCandidates cc;
  cc.start.assign(columns + 1, 0);
  for (size_t i = 0; i < solids.size(); ++i) each_column(i, [&](int j) { ++cc.start[j + 1]; });
  for (int j = 0; j < columns; ++j) cc.start[j + 1] += cc.start[j];
  cc.items.resize(cc.start.back());
  std::vector<uint32_t> fill(cc.start.begin(), cc.start.end() - 1);
  for (size_t i = 0; i < solids.size(); ++i) each_column(i, [&](int j) { cc.items[fill[j]++] = &solids[i]; });
  return cc;
}

}  // namespace

std::array<double, kHdl32Beams> beam_elevations_deg() {
  std::array<double, kHdl32Beams> e{};
  for (int k = 0; k < kHdl32Beams; ++k) e[k] = (k - 23) * 4.0 / 3.0;
  return e;
}

LidarScan scan_hdl32(const Scene& scene, std::span<const Primitive> movers, const Eigen::Isometry3d& pose,
                     const Hdl32Config& cfg, uint64_t noise_key) {
  const int columns = cfg.azimuth_steps;
  std::vector<Solid> mover_solids;
  mover_solids.reserve(movers.size());
  for (const Primitive& p : movers) mover_solids.push_back(make_solid(p));
  const ColumnCandidates cand = cull_by_bearing(mover_solids, pose, columns, cfg.max_range);

  std::array<float, kHdl32Beams> sin_e{}, cos_e{};
  const auto elev = beam_elevations_deg();
  for (int k = 0; k < kHdl32Beams; ++k) {
    sin_e[k] = static_cast<float>(std::sin(elev[k] * std::numbers::pi / 180.0));
    cos_e[k] = static_cast<float>(std::cos(elev[k] * std::numbers::pi / 180.0));
  }
  const Eigen::Matrix3f R = pose.linear().cast<float>();
  const Eigen::Vector3f origin = pose.translation().cast<float>();

  // One slot per ray: measured range (< 0: no return) and label.
  const size_t rays = static_cast<size_t>(columns) * kHdl32Beams;
  std::vector<float> range(rays, -1.0f);
  std::vector<uint32_t> label(rays, 0);

  // Parallel over azimuth columns; each ray writes only its own slot.
#pragma omp parallel for schedule(dynamic, 8)
  for (int j = 0; j < columns; ++j) {
    const double a = -kTwoPi * j / columns;
    const float ca = static_cast<float>(std::cos(a)), sa = static_cast<float>(std::sin(a));
    const std::span<const Solid* const> extra(cand.items.data() + cand.start[j], cand.start[j + 1] - cand.start[j]);
    for (int k = 0; k < kHdl32Beams; ++k) {
      const size_t ray = static_cast<size_t>(j) * kHdl32Beams + k;
      const Eigen::Vector3f d_sensor(cos_e[k] * ca, cos_e[k] * sa, sin_e[k]);
      const Hit hit = scene.cast(origin, R * d_sensor, cfg.max_range, extra);
      if (!hit.valid() || hit.t < cfg.min_range) continue;
      if (hash_uniform(noise_key, ray) < cfg.dropout) continue;
      const float r = hit.t + cfg.range_sigma * hash_normal(noise_key, ray);
      if (r > cfg.max_range || r < cfg.min_range) continue;
      range[ray] = r;
      label[ray] = pack_label(hit.semantic, hit.instance);
    }
  }

  // Compaction in firing order.
  LidarScan out;
  size_t n = 0;
  for (float r : range) n += r >= 0.0f;
  out.xyz.reserve(3 * n);
  out.label.reserve(n);
  out.ring.reserve(n);
  for (int j = 0; j < columns; ++j) {
    const double a = -kTwoPi * j / columns;
    const float ca = static_cast<float>(std::cos(a)), sa = static_cast<float>(std::sin(a));
    for (int k = 0; k < kHdl32Beams; ++k) {
      const size_t ray = static_cast<size_t>(j) * kHdl32Beams + k;
      if (range[ray] < 0.0f) continue;
      const float r = range[ray];
      out.xyz.insert(out.xyz.end(), {r * cos_e[k] * ca, r * cos_e[k] * sa, r * sin_e[k]});
      out.label.push_back(label[ray]);
      out.ring.push_back(static_cast<uint8_t>(k));
    }
  }
  return out;
}

}  // namespace roctomap::sim
