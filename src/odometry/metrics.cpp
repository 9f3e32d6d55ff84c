#include "odometry/metrics.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace roctomap::odometry {
namespace {

void check_lengths(std::span<const Pose> truth, std::span<const Pose> estimate, const char* what) {
  if (truth.size() != estimate.size())
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(truth.size()) + " true poses for " +
                                std::to_string(estimate.size()) + " estimated ones");
}

// Distance along the ground-truth path up to each frame.
std::vector<double> distances(std::span<const Pose> poses) {
  std::vector<double> d(poses.size(), 0.0);
  for (size_t i = 1; i < poses.size(); ++i)
    d[i] = d[i - 1] + (poses[i].translation() - poses[i - 1].translation()).norm();
  return d;
}

// The rigid transform minimising sum |T src_i - dst_i|^2 (Kabsch / Umeyama
// without scale): R = U diag(1, 1, det(U V^T)) V^T from the SVD of the
// cross-covariance, t = mean(dst) - R mean(src). (Eigen::umeyama trips a
// false -Warray-bounds of g++ 12 under -march=native.)
Pose rigid_align(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    ms += src[i];
    md += dst[i];
  }
  ms /= static_cast<double>(src.size());
  md /= static_cast<double>(dst.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) C += (dst[i] - md) * (src[i] - ms).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  Pose T = Pose::Identity();
  T.linear() = svd.matrixU() * S * svd.matrixV().transpose();
  T.translation() = md - T.linear() * ms;
  return T;
}

}  // namespace

std::vector<DriftError> relative_errors(std::span<const Pose> truth, std::span<const Pose> estimate,
                                        std::span<const double> lengths) {
  check_lengths(truth, estimate, "relative_errors");
  const std::vector<double> dist = distances(truth);
  std::vector<DriftError> out;
  for (const double L : lengths) {
    DriftError e;
    e.length = L;
    double t_sum = 0, r_sum = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      const auto j_it = std::lower_bound(dist.begin() + static_cast<std::ptrdiff_t>(i), dist.end(), dist[i] + L);
      if (j_it == dist.end()) break;
      const size_t j = static_cast<size_t>(j_it - dist.begin());
      const Pose E = (truth[i].inverse() * truth[j]).inverse() * (estimate[i].inverse() * estimate[j]);
      t_sum += E.translation().norm() / L;
      r_sum += rotation_angle(E) / L;
      ++e.subsequences;
    }
    if (e.subsequences) {
      e.translation_pct = 100.0 * t_sum / static_cast<double>(e.subsequences);
      e.rotation_deg_per_m = r_sum / static_cast<double>(e.subsequences) * 180.0 / std::numbers::pi;
    }
    out.push_back(e);
  }
  return out;
}

DriftError mean_drift(std::span<const DriftError> errors) {
  DriftError m;
  for (const DriftError& e : errors) {
    m.translation_pct += e.translation_pct * static_cast<double>(e.subsequences);
    m.rotation_deg_per_m += e.rotation_deg_per_m * static_cast<double>(e.subsequences);
    m.subsequences += e.subsequences;
  }
  if (m.subsequences) {
    m.translation_pct /= static_cast<double>(m.subsequences);
    m.rotation_deg_per_m /= static_cast<double>(m.subsequences);
  }
  return m;
}

AbsoluteError absolute_trajectory_error(std::span<const Pose> truth, std::span<const Pose> estimate, bool align) {
  check_lengths(truth, estimate, "absolute_trajectory_error");
  AbsoluteError a;
  if (truth.empty()) return a;
  std::vector<Eigen::Vector3d> src(truth.size()), dst(truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    src[i] = estimate[i].translation();
    dst[i] = truth[i].translation();
  }
  if (align) a.alignment = rigid_align(src, dst);
  double sq = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    const double e = (a.alignment * src[i] - dst[i]).norm();
    sq += e * e;
    a.max = std::max(a.max, e);
  }
  a.rms = std::sqrt(sq / static_cast<double>(src.size()));
  return a;
}

double end_point_error(std::span<const Pose> truth, std::span<const Pose> estimate) {
  check_lengths(truth, estimate, "end_point_error");
  if (truth.empty()) return 0;
  const Pose E = (truth.front().inverse() * truth.back()).inverse() * (estimate.front().inverse() * estimate.back());
  return E.translation().norm();
}

double path_length(std::span<const Pose> poses) { return poses.empty() ? 0.0 : distances(poses).back(); }

}  // namespace roctomap::odometry
