#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>

namespace roctomap::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kTMin = 1e-3f;        // hits closer than this along a ray are ignored
constexpr float kWireFraction = 0.2f;  // share of a mesh's pitch covered by wire, per direction

// Intersection of [t0, t1] with the ray's slab |p + t d| <= h.
bool clip_slab(float p, float d, float h, float& t0, float& t1) {
  if (std::fabs(d) < 1e-12f) return std::fabs(p) <= h;
  float ta = (-h - p) / d, tb = (h - p) / d;
  if (ta > tb) std::swap(ta, tb);
  t0 = std::max(t0, ta);
  t1 = std::min(t1, tb);
  return t0 <= t1;
}

bool on_wire(float u, float pitch) {
  const float f = u / pitch;
  return f - std::floor(f) < kWireFraction;
}

// Half extents of the solid's axis-aligned bounding box in x and y.
Eigen::Vector2f xy_extent(const Solid& s) {
  if (s.shape == Shape::kCylinder) return {s.hx, s.hx};
  const float c = std::fabs(s.cos_yaw), n = std::fabs(s.sin_yaw);
  return {c * s.hx + n * s.hy, n * s.hx + c * s.hy};
}

}  // namespace

uint16_t Ground::semantic_at(float x, float y) const {
  for (const GroundRegion& r : regions)
    if (x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1) return r.semantic;
  return default_semantic;
}

Solid make_solid(const Primitive& p) {
  Solid s{};
  s.shape = p.shape;
  s.cx = p.centre.x();
  s.cy = p.centre.y();
  s.cz = p.centre.z();
  s.hx = p.half.x();
  s.hy = p.shape == Shape::kCylinder ? p.half.x() : p.half.y();
  s.hz = p.half.z();
  const float yaw = p.shape == Shape::kCylinder ? 0.0f : p.yaw;
  s.cos_yaw = std::cos(yaw);
  s.sin_yaw = std::sin(yaw);
  s.mesh_pitch = p.mesh_pitch;
  s.radius_xy = p.shape == Shape::kCylinder ? s.hx : std::hypot(s.hx, s.hy);
  s.semantic = p.semantic;
  s.instance = p.instance;
  return s;
}

bool intersect(const Solid& s, const Ray& ray, float t_max, float& t) {
  const float px = ray.o.x() - s.cx, py = ray.o.y() - s.cy, pz = ray.o.z() - s.cz;
  const float dx = ray.d.x(), dy = ray.d.y(), dz = ray.d.z();
  // Quick rejection: the ray's closest approach to the bounding circle.
  const float a2 = dx * dx + dy * dy;
  if (a2 > 1e-12f) {
    const float tc = -(px * dx + py * dy) / a2;
    if (tc < 0.0f) {
      if (px * px + py * py > s.radius_xy * s.radius_xy) return false;
    } else {
      const float qx = px + tc * dx, qy = py + tc * dy;
      if (qx * qx + qy * qy > s.radius_xy * s.radius_xy) return false;
    }
  }
  float t0 = -kInf, t1 = kInf;
  switch (s.shape) {
    case Shape::kBox: {
      const float lx = s.cos_yaw * px + s.sin_yaw * py, ly = -s.sin_yaw * px + s.cos_yaw * py;
      const float ex = s.cos_yaw * dx + s.sin_yaw * dy, ey = -s.sin_yaw * dx + s.cos_yaw * dy;
      if (!clip_slab(lx, ex, s.hx, t0, t1) || !clip_slab(ly, ey, s.hy, t0, t1) || !clip_slab(pz, dz, s.hz, t0, t1))
        return false;
      if (t0 <= kTMin || t0 >= t_max) return false;
      if (s.mesh_pitch > 0.0f) {
        // Wires run along the mesh's long side and up.
        const float u = s.hx >= s.hy ? lx + t0 * ex : ly + t0 * ey;
        const float v = pz + t0 * dz + s.hz;
        if (!on_wire(u, s.mesh_pitch) && !on_wire(v, s.mesh_pitch)) return false;
      }
      t = t0;
      return true;
    }
    case Shape::kCylinder: {
      const float c = px * px + py * py - s.hx * s.hx;
      if (a2 <= 1e-12f) {
        if (c > 0.0f) return false;
      } else {
        const float b = px * dx + py * dy;  // half of the quadratic's b
        const float disc = b * b - a2 * c;
        if (disc < 0.0f) return false;
        const float root = std::sqrt(disc);
        t0 = (-b - root) / a2;
        t1 = (-b + root) / a2;
      }
      if (!clip_slab(pz, dz, s.hz, t0, t1)) return false;
      if (t0 <= kTMin || t0 >= t_max) return false;
      t = t0;
      return true;
    }
    case Shape::kEllipsoid: {
      const float lx = (s.cos_yaw * px + s.sin_yaw * py) / s.hx, ly = (-s.sin_yaw * px + s.cos_yaw * py) / s.hy;
      const float lz = pz / s.hz;
      const float ex = (s.cos_yaw * dx + s.sin_yaw * dy) / s.hx, ey = (-s.sin_yaw * dx + s.cos_yaw * dy) / s.hy;
      const float ez = dz / s.hz;
      const float a = ex * ex + ey * ey + ez * ez;
      const float b = lx * ex + ly * ey + lz * ez;
      const float c = lx * lx + ly * ly + lz * lz - 1.0f;
      if (c <= 0.0f) return false;  // origin inside
      const float disc = b * b - a * c;
      if (disc < 0.0f) return false;
      t0 = (-b - std::sqrt(disc)) / a;
      if (t0 <= kTMin || t0 >= t_max) return false;
      t = t0;
      return true;
    }
  }
  return false;
}

Scene::Scene(Ground ground, const std::vector<Primitive>& primitives, float cell) : ground_(std::move(ground)) {
  solids_.reserve(primitives.size());
  for (const Primitive& p : primitives) solids_.push_back(make_solid(p));
  cell_ = cell;
  if (solids_.empty()) return;

  // Grid bounds: the union of the solids' boxes.
  float xmin = kInf, ymin = kInf, xmax = -kInf, ymax = -kInf;
  for (const Solid& s : solids_) {
    const Eigen::Vector2f e = xy_extent(s);
    xmin = std::min(xmin, s.cx - e.x());
    xmax = std::max(xmax, s.cx + e.x());
    ymin = std::min(ymin, s.cy - e.y());
    ymax = std::max(ymax, s.cy + e.y());
    top_ = std::max(top_, s.cz + s.hz);
  }
  x0_ = xmin - cell_;
  y0_ = ymin - cell_;
  nx_ = static_cast<int>(std::ceil((xmax - x0_) / cell_)) + 1;
  ny_ = static_cast<int>(std::ceil((ymax - y0_) / cell_)) + 1;

  // Counting pass, prefix sum, filling pass (solids stay in input order per cell).
  auto cell_range = [&](const Solid& s, int& ix0, int& ix1, int& iy0, int& iy1) {
    const Eigen::Vector2f e = xy_extent(s);
    ix0 = std::clamp(static_cast<int>(std::floor((s.cx - e.x() - x0_) / cell_)), 0, nx_ - 1);
    ix1 = std::clamp(static_cast<int>(std::floor((s.cx + e.x() - x0_) / cell_)), 0, nx_ - 1);
    iy0 = std::clamp(static_cast<int>(std::floor((s.cy - e.y() - y0_) / cell_)), 0, ny_ - 1);
    iy1 = std::clamp(static_cast<int>(std::floor((s.cy + e.y() - y0_) / cell_)), 0, ny_ - 1);
  };
  cell_start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (const Solid& s : solids_) {
    int ix0, ix1, iy0, iy1;
    cell_range(s, ix0, ix1, iy0, iy1);
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix) ++cell_start_[static_cast<size_t>(iy) * nx_ + ix + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_items_.resize(cell_start_.back());
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (uint32_t i = 0; i < solids_.size(); ++i) {
    int ix0, ix1, iy0, iy1;
    cell_range(solids_[i], ix0, ix1, iy0, iy1);
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix) cell_items_[fill[static_cast<size_t>(iy) * nx_ + ix]++] = i;
  }
}

Ray Scene::to_ground_frame(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir) const {
  Ray r;
  r.o = {origin.x(), origin.y(), origin.z() - ground_.height(origin.x(), origin.y())};
  r.d = {dir.x(), dir.y(), dir.z() - ground_.slope_x * dir.x() - ground_.slope_y * dir.y()};
  return r;
}

Hit Scene::cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_range,
                std::span<const Solid* const> extra) const {
  const Ray r = to_ground_frame(origin, dir);
  Hit best;
  auto consider = [&](const Solid& s) {
    float t;
    if (intersect(s, r, std::min(best.t, max_range), t)) {
      best.t = t;
      best.semantic = s.semantic;
      best.instance = s.instance;
    }
  };

  // The ground bounds every later search.
  if (r.d.z() < 0.0f) {
    const float tg = -r.o.z() / r.d.z();
    if (tg > kTMin && tg < max_range) {
      best.t = tg;
      best.semantic = ground_.semantic_at(r.o.x() + tg * r.d.x(), r.o.y() + tg * r.d.y());
    }
  }
  for (const Solid* s : extra) consider(*s);
  if (nx_ == 0) return best;

  // Upward rays leave the scene above its highest solid.
  float t_end = std::min(best.t, max_range);
  if (r.d.z() > 0.0f) t_end = std::min(t_end, (top_ - r.o.z()) / r.d.z());
  if (t_end <= 0.0f) return best;

  // 2D grid traversal (Amanatides and Woo) over [t0, t1], nearest cell first;
  // stops once the best hit lies within the cells already visited.
  const float ox = r.o.x() - x0_, oy = r.o.y() - y0_, dx = r.d.x(), dy = r.d.y();
  float t0 = 0.0f, t1 = t_end;
  if (!clip_slab(ox - 0.5f * nx_ * cell_, dx, 0.5f * nx_ * cell_, t0, t1)) return best;
  if (!clip_slab(oy - 0.5f * ny_ * cell_, dy, 0.5f * ny_ * cell_, t0, t1)) return best;
  if (t0 > t1) return best;
  int ix = std::clamp(static_cast<int>(std::floor((ox + t0 * dx) / cell_)), 0, nx_ - 1);
  int iy = std::clamp(static_cast<int>(std::floor((oy + t0 * dy) / cell_)), 0, ny_ - 1);
  const bool move_x = std::fabs(dx) > 1e-9f, move_y = std::fabs(dy) > 1e-9f;
  const int sx = dx > 0.0f ? 1 : -1, sy = dy > 0.0f ? 1 : -1;
  float tnx = move_x ? ((ix + (dx > 0.0f ? 1 : 0)) * cell_ - ox) / dx : kInf;
  float tny = move_y ? ((iy + (dy > 0.0f ? 1 : 0)) * cell_ - oy) / dy : kInf;
  const float tdx = move_x ? cell_ / std::fabs(dx) : kInf, tdy = move_y ? cell_ / std::fabs(dy) : kInf;
  for (;;) {
    const size_t c = static_cast<size_t>(iy) * nx_ + ix;
    for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) consider(solids_[cell_items_[k]]);
    const float t_cell_end = std::min(tnx, tny);
    if (best.t <= t_cell_end || t_cell_end >= t1) break;
    if (tnx < tny) {
      ix += sx;
      tnx += tdx;
      if (ix < 0 || ix >= nx_) break;
    } else {
      iy += sy;
      tny += tdy;
      if (iy < 0 || iy >= ny_) break;
    }
  }
  return best;
}

}  // namespace roctomap::sim
