#include "data/hdl32.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace roctomap::data {

std::vector<double> hdl32_elevations_deg() {
  // -30.67 = -92/3: the datasheet's 1.33 is 4/3 rounded.
  std::vector<double> e(32);
  for (int k = 0; k < 32; ++k) e[k] = (4.0 * k - 92.0) / 3.0;
  return e;
}

double elevation_deg(const Eigen::Vector3f& p) {
  const double x = p.x(), y = p.y(), z = p.z();
  return std::atan2(z, std::sqrt(x * x + y * y)) * (180.0 / std::numbers::pi);
}

namespace {

int nearest_ring(double elev, const std::vector<double>& elevations, double tolerance_deg) {
  if (elevations.empty() || !std::isfinite(elev)) return -1;
  const auto it = std::lower_bound(elevations.begin(), elevations.end(), elev);
  int k = static_cast<int>(it - elevations.begin());
  if (k == static_cast<int>(elevations.size()) || (k > 0 && elev - elevations[k - 1] < elevations[k] - elev)) --k;
  return std::abs(elev - elevations[k]) <= tolerance_deg ? k : -1;
}

}  // namespace

int ring_of(const Eigen::Vector3f& p, const std::vector<double>& elevations, double tolerance_deg) {
  return nearest_ring(elevation_deg(p), elevations, tolerance_deg);
}

Scan convert_to_hdl32(const Scan& scan, const Hdl32Config& config, std::vector<int32_t>* kept_indices,
                      std::vector<int>* rings) {
  std::vector<double> elevations = hdl32_elevations_deg();
  for (double& e : elevations) e += config.elevation_offset_deg;
  const size_t n = scan.size();
  const Eigen::Vector3f origin(0.0f, 0.0f, static_cast<float>(config.sensor_height_offset));
  const bool has_intensity = scan.intensity.size() == n;
  const bool has_label = scan.label.size() == n;
  const bool has_instance = scan.instance.size() == n;

  Scan out;
  out.time = scan.time;
  out.index = scan.index;
  if (kept_indices) kept_indices->clear();
  if (rings) rings->clear();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = scan.point(i);
    const int ring = ring_of(p - origin, elevations, config.tolerance_deg);
    if (ring < 0 || elevations[ring] < config.source_min_elevation_deg ||
        elevations[ring] > config.source_max_elevation_deg)
      continue;
    out.xyz.insert(out.xyz.end(), {p.x(), p.y(), p.z()});
    if (has_intensity) out.intensity.push_back(scan.intensity[i]);
    if (has_label) out.label.push_back(scan.label[i]);
    if (has_instance) out.instance.push_back(scan.instance[i]);
    if (kept_indices) kept_indices->push_back(static_cast<int32_t>(i));
    if (rings) rings->push_back(ring);
  }
  return out;
}

}  // namespace roctomap::data
