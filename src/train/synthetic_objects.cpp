#include "train/synthetic_objects.hpp"

#include <algorithm>
#include <cmath>

#include "core/classes.hpp"

namespace roctomap {
namespace {

constexpr float kSensorHeight = 1.7f;  // m above the ground

constexpr float kPi = 3.14159265358979f;

// A surface point generator in the object frame: returns a point and its
// outward normal, so points facing away from the sensor can be dropped.
struct SurfacePoint {
  float p[3];
  float n[3];
};

SurfacePoint on_box(float L, float W, float H, nn::Rng& rng) {
  // Pick a face by area (sides and top; the bottom is never seen).
  const float a_side_l = L * H, a_side_w = W * H, a_top = L * W;
  const float total = 2 * a_side_l + 2 * a_side_w + a_top;
  float u = rng.uniform() * total;
  SurfacePoint s{};
  const float x = rng.uniform(-L / 2, L / 2), y = rng.uniform(-W / 2, W / 2), z = rng.uniform(0, H);
  if ((u -= 2 * a_side_l) < 0) {
    const float sy = u < -a_side_l ? 1.0f : -1.0f;
    s = {{x, sy * W / 2, z}, {0, sy, 0}};
  } else if ((u -= 2 * a_side_w) < 0) {
    const float sx = u < -a_side_w ? 1.0f : -1.0f;
    s = {{sx * L / 2, y, z}, {sx, 0, 0}};
  } else {
    s = {{x, y, H}, {0, 0, 1}};
  }
  return s;
}

SurfacePoint on_cylinder(float r, float z0, float z1, float cx, float cy, nn::Rng& rng) {
  const float t = rng.uniform(0, 2 * kPi);
  return {{cx + r * std::cos(t), cy + r * std::sin(t), rng.uniform(z0, z1)}, {std::cos(t), std::sin(t), 0}};
}

SurfacePoint on_ellipsoid(float a, float b, float c, float cz, nn::Rng& rng) {
  const float u = rng.uniform(-1, 1), t = rng.uniform(0, 2 * kPi), s = std::sqrt(1 - u * u);
  return {{a * s * std::cos(t), b * s * std::sin(t), cz + c * u}, {s * std::cos(t) / a, s * std::sin(t) / b, u / c}};
}

// Car: a lower body box and a cabin on top.
SurfacePoint car_point(float scale, nn::Rng& rng) {
  const float L = 4.2f * scale, W = 1.8f * scale;
  if (rng.uniform() < 0.7f) return on_box(L, W, 0.9f, rng);
  SurfacePoint s = on_box(0.55f * L, 0.9f * W, 0.55f, rng);
  s.p[2] += 0.9f;
  return s;
}

// Pedestrian: legs, torso, head.
SurfacePoint pedestrian_point(float scale, nn::Rng& rng) {
  const float u = rng.uniform();
  if (u < 0.35f) return on_cylinder(0.09f * scale, 0, 0.85f * scale, 0, (u < 0.175f ? -0.1f : 0.1f) * scale, rng);
  if (u < 0.85f) return on_ellipsoid(0.16f * scale, 0.24f * scale, 0.33f * scale, 1.2f * scale, rng);
  return on_ellipsoid(0.1f * scale, 0.1f * scale, 0.12f * scale, 1.63f * scale, rng);
}

// Cyclist: two wheels (thin discs in the x-z plane), frame, rider.
SurfacePoint cyclist_point(float scale, nn::Rng& rng) {
  const float u = rng.uniform();
  if (u < 0.4f) {
    const float cx = (u < 0.2f ? -0.55f : 0.55f) * scale, r = 0.35f * scale;
    const float t = rng.uniform(0, 2 * kPi), rr = r * std::sqrt(rng.uniform(0.7f, 1.0f));
    const float side = rng.uniform() < 0.5f ? 1.0f : -1.0f;
    return {{cx + rr * std::cos(t), side * 0.03f, r + rr * std::sin(t)}, {0, side, 0}};
  }
  if (u < 0.5f) {
    SurfacePoint s = on_box(1.0f * scale, 0.08f, 0.1f, rng);
    s.p[2] += 0.6f * scale;
    return s;
  }
  SurfacePoint s = on_ellipsoid(0.25f * scale, 0.2f * scale, 0.4f * scale, 1.2f * scale, rng);
  return s;
}

// Background: walls, poles, bushes, kerbs, tree trunks with crowns, and
// fragments of large structures.
SurfacePoint background_point(int kind, const float* dims, nn::Rng& rng) {
  switch (kind) {
    case 0: return on_box(dims[0], 0.25f, dims[1], rng);                      // wall
    case 1: return on_cylinder(0.08f, 0, dims[1], 0, 0, rng);                 // pole
    case 2: return on_ellipsoid(dims[0] / 2, dims[2] / 2, dims[1] / 2, dims[1] / 2, rng);  // bush
    case 3: return on_box(dims[0], 0.3f, 0.18f, rng);                          // kerb
    case 4: {                                                                  // tree
      if (rng.uniform() < 0.4f) return on_cylinder(0.15f, 0, 2.5f, 0, 0, rng);
      return on_ellipsoid(1.5f, 1.5f, 1.2f, 3.5f, rng);
    }
    default: return on_box(dims[0], dims[2], dims[1], rng);                    // structure
  }
}

}  // namespace

void centre_points(std::vector<float>& pts, float ground_z) {
  const size_t n = pts.size() / 3;
  if (n == 0) return;
  double c[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c[k] += pts[3 * i + k];
  float mean[3];
  for (int k = 0; k < 3; ++k) mean[k] = static_cast<float>(c[k] / n);
  if (std::isfinite(ground_z)) mean[2] = ground_z;
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) pts[3 * i + k] -= mean[k];
}

void rotate_yaw(std::vector<float>& pts, float yaw) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  for (size_t i = 0; i + 2 < pts.size(); i += 3) {
    const float x = pts[i], y = pts[i + 1];
    pts[i] = c * x - s * y;
    pts[i + 1] = s * x + c * y;
  }
}

ObjectSample simulate_object(int label, const SyntheticObjectConfig& cfg, nn::Rng& rng) {
  ObjectSample out;
  out.label = label;
  out.ground_z = -kSensorHeight;
  const float range = cfg.min_range + (cfg.max_range - cfg.min_range) * rng.uniform() * rng.uniform();
  const float bearing = rng.uniform(-kPi, kPi), yaw = rng.uniform(-kPi, kPi);
  const float scale = rng.uniform(0.85f, 1.15f);
  const int bg_kind = static_cast<int>(rng.below(6));
  const float bg_dims[3] = {rng.uniform(0.5f, 6.0f), rng.uniform(0.3f, 3.0f), rng.uniform(0.5f, 3.0f)};
  // A 32-beam sensor returns fewer points with range (about 1 / r^2).
  const int target = std::clamp(static_cast<int>(40000.0f / (range * range) * rng.uniform(0.6f, 1.4f)),
                                cfg.min_points, cfg.max_points);
  const float cx = range * std::cos(bearing), cy = range * std::sin(bearing);
  const float cyaw = std::cos(yaw), syaw = std::sin(yaw);
  int tries = 0;
  while (static_cast<int>(out.points.size() / 3) < target && tries++ < target * 20) {
    SurfacePoint s;
    switch (label) {
      case kCar: s = car_point(scale, rng); break;
      case kPedestrian: s = pedestrian_point(scale, rng); break;
      case kCyclist: s = cyclist_point(scale, rng); break;
      default: s = background_point(bg_kind, bg_dims, rng); break;
    }
    // Object frame -> sensor frame.
    const float wx = cx + cyaw * s.p[0] - syaw * s.p[1], wy = cy + syaw * s.p[0] + cyaw * s.p[1];
    const float wz = s.p[2] - kSensorHeight;
    const float nx = cyaw * s.n[0] - syaw * s.n[1], ny = syaw * s.n[0] + cyaw * s.n[1], nz = s.n[2];
    // Keep surfaces facing the sensor (self-occlusion).
    const float r = std::sqrt(wx * wx + wy * wy + wz * wz);
    if ((nx * wx + ny * wy + nz * wz) / r > -0.05f) continue;
    const float k = 1.0f + cfg.range_noise * rng.normal() / r;
    out.points.insert(out.points.end(), {wx * k, wy * k, wz * k});
  }
  return out;
}

std::vector<ObjectSample> simulate_object_set(int per_class, const SyntheticObjectConfig& cfg, uint64_t seed) {
  nn::Rng rng(seed);
  std::vector<ObjectSample> set;
  for (int label = 0; label < kNumClasses; ++label)
    for (int i = 0; i < per_class; ++i) set.push_back(simulate_object(label, cfg, rng));
  for (size_t i = set.size(); i > 1; --i) std::swap(set[i - 1], set[rng.below(i)]);
  return set;
}

}  // namespace roctomap
