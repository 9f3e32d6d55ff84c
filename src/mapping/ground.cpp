#include "mapping/ground.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>

namespace roctomap::mapping {

namespace {

// n . p + d = 0 with |n| = 1 and n.z > 0: n . p + d is the height above it.
struct Plane {
  Eigen::Vector3f n = Eigen::Vector3f::UnitZ();
  float d = 0.0f;
  bool valid = false;
  float height(const Eigen::Vector3f& p) const { return n.dot(p) + d; }
  // z of the plane above (x, y).
  float z_at(float x, float y) const { return -(n.x() * x + n.y() * y + d) / n.z(); }
};

// Least-squares plane (total least squares: the normal is the covariance's
// smallest eigenvector) through the points `idx` of `scan`.
Plane fit_plane(const data::Scan& scan, const std::vector<int32_t>& idx) {
  Plane plane;
  if (idx.size() < 3) return plane;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int32_t i : idx) mean += scan.point(i).cast<double>();
  mean /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int32_t i : idx) {
    const Eigen::Vector3d q = scan.point(i).cast<double>() - mean;
    cov += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0);  // eigenvalues ascending
  if (n.z() < 0) n = -n;
  if (n.z() < 1e-6) return plane;
  plane.n = n.cast<float>();
  plane.d = static_cast<float>(-n.dot(mean));
  plane.valid = true;
  return plane;
}

// Steps 1-2 of the header for one cell's points.
Plane fit_cell(const data::Scan& scan, std::vector<int32_t> idx, const GroundConfig& config) {
  const size_t lpr_n = std::min<size_t>(static_cast<size_t>(std::max(config.lpr_count, 1)), idx.size());
  std::vector<float> z(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) z[k] = scan.xyz[3 * idx[k] + 2];
  std::nth_element(z.begin(), z.begin() + static_cast<long>(lpr_n - 1), z.end());
  float lpr = 0.0f;
  for (size_t k = 0; k < lpr_n; ++k) lpr += z[k];
  lpr /= static_cast<float>(lpr_n);

  std::vector<int32_t> inliers;
  for (int32_t i : idx)
    if (scan.xyz[3 * i + 2] < lpr + config.seed_height) inliers.push_back(i);
  Plane plane = fit_plane(scan, inliers);
  for (int it = 0; it < config.fit_iterations && plane.valid; ++it) {
    inliers.clear();
    for (int32_t i : idx)
      if (std::abs(plane.height(scan.point(i))) < config.distance_threshold) inliers.push_back(i);
    const Plane refit = fit_plane(scan, inliers);
    if (!refit.valid) break;
    plane = refit;
  }
  return plane;
}

// The grid cell of coordinate v along one axis; beyond the grid, the border
// cell (clamped before the cast, so a huge coordinate is no overflow).
int grid_cell(float v, float grid_radius, float cell_size, int side) {
  return static_cast<int>(std::clamp(std::floor((v + grid_radius) / cell_size), 0.0f, static_cast<float>(side - 1)));
}

}  // namespace

std::vector<uint8_t> ground_mask(const data::Scan& scan, const GroundConfig& config, GroundPlanes* out_planes) {
  const size_t n = scan.size();
  const int side = std::max(1, static_cast<int>(std::ceil(2.0f * config.grid_radius / config.cell_size)));
  auto cell_coord = [&](float v) { return grid_cell(v, config.grid_radius, config.cell_size, side); };
  auto centre = [&](int c) { return -config.grid_radius + (static_cast<float>(c) + 0.5f) * config.cell_size; };

  // Bin the points
  std::vector<int32_t> cell_of(n);
  std::vector<std::vector<int32_t>> cells(static_cast<size_t>(side) * side);
  for (size_t i = 0; i < n; ++i) {
    const int c = cell_coord(scan.xyz[3 * i + 1]) * side + cell_coord(scan.xyz[3 * i]);
    cell_of[i] = c;
    cells[c].push_back(static_cast<int32_t>(i));
  }

  // Fit a plane per cell, steps 1-3 (slope)
  const float min_nz = std::cos(config.max_slope_deg * std::numbers::pi_v<float> / 180.0f);
  std::vector<Plane> planes(cells.size());
  for (size_t c = 0; c < cells.size(); ++c) {
    if (static_cast<int>(cells[c].size()) < config.min_cell_points) continue;
    planes[c] = fit_cell(scan, cells[c], config);
    if (planes[c].valid && planes[c].n.z() < min_nz) planes[c].valid = false;
  }

  // Step 3 (step): compare with the median of the 8 neighbours' predictions
  std::vector<uint8_t> keep(cells.size(), 0);
  std::vector<float> predicted;
  for (int cy = 0; cy < side; ++cy)
    for (int cx = 0; cx < side; ++cx) {
      const int c = cy * side + cx;
      if (!planes[c].valid) continue;
      const float x = centre(cx), y = centre(cy);
      predicted.clear();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = cx + dx, ny = cy + dy;
          if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= side || ny >= side) continue;
          if (planes[ny * side + nx].valid) predicted.push_back(planes[ny * side + nx].z_at(x, y));
        }
      bool ok = true;
      if (!predicted.empty()) {
        std::nth_element(predicted.begin(), predicted.begin() + predicted.size() / 2, predicted.end());
        ok = planes[c].z_at(x, y) <= predicted[predicted.size() / 2] + config.max_step;
      }
      keep[c] = ok ? 1 : 0;
    }
  for (size_t c = 0; c < cells.size(); ++c)
    if (!keep[c]) planes[c].valid = false;

  // Step 4: cells without a plane inherit the nearest one (breadth-first)
  std::deque<int> queue;
  for (size_t c = 0; c < cells.size(); ++c)
    if (planes[c].valid) queue.push_back(static_cast<int>(c));
  std::vector<uint8_t> has(cells.size(), 0);
  for (int c : queue) has[c] = 1;
  while (!queue.empty()) {
    const int c = queue.front();
    queue.pop_front();
    const int cx = c % side, cy = c / side;
    const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& d : nb) {
      const int nx = cx + d[0], ny = cy + d[1];
      if (nx < 0 || ny < 0 || nx >= side || ny >= side || has[ny * side + nx]) continue;
      has[ny * side + nx] = 1;
      planes[ny * side + nx] = planes[c];
      queue.push_back(ny * side + nx);
    }
  }

  // Label the points
  std::vector<uint8_t> mask(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const Plane& plane = planes[cell_of[i]];
    mask[i] = plane.valid && plane.height(scan.point(i)) < config.distance_threshold ? 1 : 0;
  }
  if (out_planes) {
    out_planes->grid_radius = config.grid_radius;
    out_planes->cell_size = config.cell_size;
    out_planes->side = side;
    out_planes->planes.resize(planes.size());
    for (size_t c = 0; c < planes.size(); ++c)
      out_planes->planes[c] = planes[c].valid ? Eigen::Vector4f(planes[c].n.x(), planes[c].n.y(), planes[c].n.z(), planes[c].d)
                                              : Eigen::Vector4f::Zero();
    // The ground points by cell (counting sort on the cell index).
    std::vector<int32_t>& begin = out_planes->ground_begin;
    begin.assign(cells.size() + 1, 0);
    for (size_t i = 0; i < n; ++i) begin[cell_of[i] + 1] += mask[i];
    for (size_t c = 0; c < cells.size(); ++c) begin[c + 1] += begin[c];
    out_planes->ground_points.resize(static_cast<size_t>(begin.back()));
    std::vector<int32_t> fill(begin.begin(), begin.end() - 1);
    for (size_t i = 0; i < n; ++i)
      if (mask[i]) out_planes->ground_points[fill[cell_of[i]]++] = static_cast<int32_t>(i);
    out_planes->level_radius = config.level_radius;
    out_planes->level_min_points = std::max(1, config.level_min_points);
    out_planes->level_max_slope = std::tan(config.max_slope_deg * std::numbers::pi_v<float> / 180.0f);
  }
  return mask;
}

float GroundPlanes::z_at(float x, float y) const {
  if (side <= 0 || planes.empty() || !std::isfinite(x) || !std::isfinite(y))
    return std::numeric_limits<float>::quiet_NaN();
  const Eigen::Vector4f& p = planes[static_cast<size_t>(grid_cell(y, grid_radius, cell_size, side)) * side +
                                    grid_cell(x, grid_radius, cell_size, side)];
  if (p.z() <= 0) return std::numeric_limits<float>::quiet_NaN();
  return -(p.x() * x + p.y() * y + p.w()) / p.z();
}

namespace {

constexpr int64_t kLevelSamples = 1024;  // ground points a level looks at, about
constexpr double kLevelMinSpread = 0.5;   // metres: the points' spread (standard deviation) a slope needs each way
constexpr float kFootprintMargin = 0.15f; // metres around the object's points: its own lowest points, not the road

// The level at (x, y) from the ground points around it outside `footprint`
// (min x, min y, max x, max y), as the header says; NaN with fewer than
// level_min_points of them.
float ground_around(const data::Scan& scan, const GroundPlanes& planes, float x, float y,
                    const Eigen::Vector4f& footprint) {
  const float r = planes.level_radius;
  if (planes.side <= 0 || planes.ground_begin.size() != planes.planes.size() + 1 || !(r > 0))
    return std::numeric_limits<float>::quiet_NaN();
  const int x0 = grid_cell(x - r, planes.grid_radius, planes.cell_size, planes.side);
  const int x1 = grid_cell(x + r, planes.grid_radius, planes.cell_size, planes.side);
  const int y0 = grid_cell(y - r, planes.grid_radius, planes.cell_size, planes.side);
  const int y1 = grid_cell(y + r, planes.grid_radius, planes.cell_size, planes.side);
  // Near the sensor the cells hold thousands of ground points: every
  // stride-th of them is plenty for a median.
  int64_t candidates = 0;
  for (int cy = y0; cy <= y1; ++cy)
    candidates += planes.ground_begin[static_cast<size_t>(cy) * planes.side + x1 + 1] -
                  planes.ground_begin[static_cast<size_t>(cy) * planes.side + x0];
  const int32_t stride = static_cast<int32_t>(std::max<int64_t>(1, candidates / kLevelSamples));
  thread_local std::vector<Eigen::Vector3f> g;  // reused: one call a cluster; x, y relative to (x, y)
  thread_local std::vector<float> z;
  g.clear();
  for (int cy = y0; cy <= y1; ++cy)
    for (int cx = x0; cx <= x1; ++cx) {
      const size_t c = static_cast<size_t>(cy) * planes.side + cx;
      for (int32_t k = planes.ground_begin[c]; k < planes.ground_begin[c + 1]; k += stride) {
        const float* p = &scan.xyz[3 * static_cast<size_t>(planes.ground_points[k])];
        const bool under = p[0] >= footprint[0] && p[0] <= footprint[2] && p[1] >= footprint[1] && p[1] <= footprint[3];
        const float dx = p[0] - x, dy = p[1] - y;
        if (!under && dx * dx + dy * dy <= r * r) g.emplace_back(dx, dy, p[2]);
      }
    }
  if (static_cast<int>(g.size()) < planes.level_min_points) return std::numeric_limits<float>::quiet_NaN();
  z.resize(g.size());
  for (size_t k = 0; k < g.size(); ++k) z[k] = g[k].z();
  std::nth_element(z.begin(), z.begin() + static_cast<long>(z.size() / 2), z.end());
  const float median = z[z.size() / 2];
  // A plane z = a + b dx + c dy through the points near the median, then
  // through those near the plane: the road's slope, evaluated under the object.
  Eigen::Vector3d abc(median, 0, 0);
  for (float tol : {0.25f, 0.1f}) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int used = 0;
    for (const Eigen::Vector3f& q : g) {
      const double pred = abc[0] + abc[1] * q.x() + abc[2] * q.y();
      if (std::abs(q.z() - pred) > tol) continue;
      const Eigen::Vector3d u(1.0, q.x(), q.y());
      A += u * u.transpose(), rhs += u * static_cast<double>(q.z()), ++used;
    }
    if (used < planes.level_min_points) break;
    // The slope needs points spread both ways: far away the ground around an
    // object is an arc of one or two rings, and the plane would tilt about it.
    const Eigen::Vector2d mean = A.block<2, 1>(1, 0) / A(0, 0);
    const Eigen::Matrix2d cov = A.block<2, 2>(1, 1) / A(0, 0) - mean * mean.transpose();
    if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues()[0] < kLevelMinSpread * kLevelMinSpread) break;
    Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success) break;
    const Eigen::Vector3d next = ldlt.solve(rhs);
    if (!next.allFinite() || std::hypot(next[1], next[2]) > planes.level_max_slope) break;
    abc = next;
  }
  return static_cast<float>(abc[0]);
}

}  // namespace

float ground_level(const data::Scan& scan, const GroundPlanes& planes, const std::vector<int32_t>& indices) {
  if (indices.empty()) return std::numeric_limits<float>::quiet_NaN();
  double cx = 0, cy = 0;
  Eigen::Vector4f footprint(std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity());
  for (int32_t i : indices) {
    const float x = scan.xyz[3 * i], y = scan.xyz[3 * i + 1];
    cx += x, cy += y;
    footprint = Eigen::Vector4f(std::min(footprint[0], x), std::min(footprint[1], y), std::max(footprint[2], x),
                                std::max(footprint[3], y));
  }
  footprint += Eigen::Vector4f(-kFootprintMargin, -kFootprintMargin, kFootprintMargin, kFootprintMargin);
  const double inv = 1.0 / static_cast<double>(indices.size());
  const float around =
      ground_around(scan, planes, static_cast<float>(cx * inv), static_cast<float>(cy * inv), footprint);
  if (std::isfinite(around)) return around;

  double sum = 0;
  size_t found = 0;
  float lowest = std::numeric_limits<float>::infinity(), below = 0;
  for (int32_t i : indices) {
    const float x = scan.xyz[3 * i], y = scan.xyz[3 * i + 1], z = scan.xyz[3 * i + 2];
    lowest = std::min(lowest, z);
    const float g = planes.z_at(x, y);
    if (!std::isfinite(g)) continue;
    sum += g, ++found;
    below = std::min(below, z - g);
  }
  // A plane above a point of the object (fitted partly on the object's own
  // lowest points, where it hides the ground around it) is too high by at
  // least that much.
  return found ? static_cast<float>(sum / static_cast<double>(found)) + below : lowest;
}

}  // namespace roctomap::mapping
