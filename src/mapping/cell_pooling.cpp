// Eq. 7: the per-cell average pooling of one scan's point observations.
#include "mapping/cell_pooling.hpp"

#include <algorithm>
#include <tuple>

namespace roctomap::mapping {
namespace {

constexpr int64_t kClasses = std::tuple_size_v<decltype(CellView::probs)>;

// A [rows, cols] view of the front of a flat buffer, grown when too small.
nn::Tensor front_rows(nn::Tensor& flat, int64_t rows, int64_t cols) {
  const int64_t n = rows * cols, have = flat.data() ? flat.numel() : 0;
  if (have < std::max<int64_t>(n, 1)) flat = nn::Tensor::empty(nn::Shape{std::max<int64_t>(n, have + have / 2)});
  return flat.rows_view(0, n).reshape(nn::Shape{rows, cols});
}

// The observed cells (obs.keys, obs.points) and each point's cell.
void number_cells(const ScanInsertion& insertion, CellPooling& pooling, ScanObservations& obs) {
  const size_t n = insertion.point_valid.size();
  obs.keys.clear();
  obs.points.clear();
  pooling.scan_cell.clear();
  pooling.point_cell.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    if (!insertion.point_valid[i]) continue;
    const octomap::OcTreeKey& k = insertion.point_key[i];
    const auto [it, added] =
        pooling.scan_cell.try_emplace(OccupancyMap::pack(k), static_cast<int32_t>(obs.keys.size()));
    if (added) {
      obs.keys.push_back(k);
      obs.points.push_back(0);
    }
    ++obs.points[it->second];
    pooling.point_cell[i] = it->second;
  }
}

// The detector rows of each cell's points, cell by cell (offset [M + 1]).
void group_rows(const ScanDetection& detection, const ScanObservations& obs, CellPooling& pooling) {
  const auto M = static_cast<int64_t>(obs.keys.size());
  const size_t n = pooling.point_cell.size();
  pooling.offset.assign(M + 1, 0);
  for (int64_t c = 0; c < M; ++c) pooling.offset[c + 1] = pooling.offset[c] + obs.points[c];
  pooling.fill.assign(M, 0);
  pooling.detection_rows.resize(pooling.offset[M]);
  for (size_t i = 0; i < n; ++i)
    if (const int32_t c = pooling.point_cell[i]; c >= 0)
      pooling.detection_rows[pooling.offset[c] + pooling.fill[c]++] = detection.row(i);
}

}  // namespace

void pool_cells(const ScanInsertion& insertion, const ScanDetection& detection, CellPooling& pooling,
                ScanObservations& obs, bool mixtures) {
  number_cells(insertion, pooling, obs);
  group_rows(detection, obs, pooling);
  const auto M = static_cast<int64_t>(obs.keys.size());
  const int64_t F = detection.features.cols();
  obs.features = front_rows(pooling.features_buf, M, F);
  obs.probs = front_rows(pooling.probs_buf, M, kClasses);
  const float* det_f = detection.features.data();
  const float* det_p = detection.probs.data();
  if (mixtures) {
    obs.mix_begin.assign(pooling.offset.begin(), pooling.offset.end() - 1);
    obs.mix_count.resize(M);
    obs.mix_row.resize(pooling.offset[M]);
    obs.mix_weight.resize(pooling.offset[M]);
  } else {
    obs.mix_begin.clear();
    obs.mix_count.clear();
    obs.mix_row.clear();
    obs.mix_weight.clear();
  }
  // The mean per cell: each distinct row weighted by its number of points.
#pragma omp parallel for schedule(dynamic, 256) if (M >= 1024)
  for (int64_t c = 0; c < M; ++c) {
    int32_t* r = pooling.detection_rows.data() + pooling.offset[c];
    const int32_t count = obs.points[c];
    std::sort(r, r + count);
    float* f = obs.features.data() + c * F;
    float* p = obs.probs.data() + c * kClasses;
    std::fill(f, f + F, 0.0f);
    std::fill(p, p + kClasses, 0.0f);
    int32_t distinct = 0;
    for (int32_t a = 0; a < count;) {
      int32_t b = a + 1;
      while (b < count && r[b] == r[a]) ++b;
      const auto w = static_cast<float>(b - a);
      const float* src_f = det_f + static_cast<int64_t>(r[a]) * F;
      const float* src_p = det_p + static_cast<int64_t>(r[a]) * kClasses;
      for (int64_t j = 0; j < F; ++j) f[j] += w * src_f[j];
      for (int64_t j = 0; j < kClasses; ++j) p[j] += w * src_p[j];
      if (mixtures) {  // r[distinct] is no longer read: r[a..b) are past it
        obs.mix_row[pooling.offset[c] + distinct] = r[a];
        obs.mix_weight[pooling.offset[c] + distinct] = w / static_cast<float>(count);
      }
      ++distinct;
      a = b;
    }
    const float inv = 1.0f / static_cast<float>(count);
    for (int64_t j = 0; j < F; ++j) f[j] *= inv;
    for (int64_t j = 0; j < kClasses; ++j) p[j] *= inv;
    if (mixtures) obs.mix_count[c] = distinct;
  }
}

size_t CellPooling::memory_bytes() const {
  const auto tensor_bytes = [](const nn::Tensor& t) { return t.data() ? t.numel() * sizeof(float) : 0; };
  return tensor_bytes(features_buf) + tensor_bytes(probs_buf) + scan_cell.size() * 3 * sizeof(uint64_t) +
         scan_cell.bucket_count() * sizeof(void*) +
         (point_cell.capacity() + offset.capacity() + fill.capacity() + detection_rows.capacity()) * sizeof(int32_t);
}

}  // namespace roctomap::mapping
