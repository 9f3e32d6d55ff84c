#include "sim/path.hpp"

#include <algorithm>
#include <cmath>

namespace roctomap::sim {

Path2::Path2(const std::vector<Eigen::Vector2d>& w, double corner_radius) {
  if (w.empty()) return;
  constexpr int kArcSamples = 12;
  pts_.push_back(w.front());
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    const Eigen::Vector2d in = w[i] - w[i - 1], out = w[i + 1] - w[i];
    const double cut = std::min({corner_radius, 0.5 * in.norm(), 0.5 * out.norm()});
    if (cut <= 1e-6) {
      pts_.push_back(w[i]);
      continue;
    }
    const Eigen::Vector2d a = w[i] - in.normalized() * cut, b = w[i] + out.normalized() * cut;
    for (int k = 0; k <= kArcSamples; ++k) {
      const double u = static_cast<double>(k) / kArcSamples;
      pts_.push_back((1 - u) * (1 - u) * a + 2 * u * (1 - u) * w[i] + u * u * b);
    }
  }
  if (w.size() > 1) pts_.push_back(w.back());
  s_.resize(pts_.size(), 0.0);
  for (size_t i = 1; i < pts_.size(); ++i) s_[i] = s_[i - 1] + (pts_[i] - pts_[i - 1]).norm();
}

Eigen::Vector2d Path2::at(double s, double* heading) const {
  if (pts_.size() < 2) {
    if (heading) *heading = 0.0;
    return pts_.empty() ? Eigen::Vector2d::Zero() : pts_[0];
  }
  s = std::clamp(s, 0.0, s_.back());
  size_t i = static_cast<size_t>(std::upper_bound(s_.begin(), s_.end(), s) - s_.begin());
  i = std::clamp<size_t>(i, 1, pts_.size() - 1);
  // Skip zero-length segments for the heading.
  size_t j = i;
  while (j + 1 < pts_.size() && s_[j] - s_[j - 1] < 1e-9) ++j;
  const Eigen::Vector2d d = pts_[j] - pts_[j - 1];
  if (heading) *heading = std::atan2(d.y(), d.x());
  const double len = s_[i] - s_[i - 1];
  const double u = len > 1e-12 ? (s - s_[i - 1]) / len : 0.0;
  return pts_[i - 1] + u * (pts_[i] - pts_[i - 1]);
}

std::vector<Eigen::Vector2d> offset_right(const std::vector<Eigen::Vector2d>& p, double offset) {
  if (p.size() < 2) return p;
  auto right = [](const Eigen::Vector2d& d) { return Eigen::Vector2d(d.y(), -d.x()).normalized(); };
  std::vector<Eigen::Vector2d> out(p.size());
  out.front() = p.front() + offset * right(p[1] - p[0]);
  out.back() = p.back() + offset * right(p.back() - p[p.size() - 2]);
  for (size_t i = 1; i + 1 < p.size(); ++i) {
    const Eigen::Vector2d n1 = right(p[i] - p[i - 1]), n2 = right(p[i + 1] - p[i]);
    const Eigen::Vector2d sum = n1 + n2;
    const Eigen::Vector2d m = sum.norm() > 1e-9 ? sum.normalized() : n1;
    const double c = std::max(0.2, m.dot(n1));  // mitre length 1 / cos(half angle)
    out[i] = p[i] + offset / c * m;
  }
  return out;
}

}  // namespace roctomap::sim
