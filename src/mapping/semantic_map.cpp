// The Recurrent-OctoMap (Sec. III-C, III-D): occupancy, Eq. 7 pooling, fusion,
// and the map's HDF5 file (semantic_map_file.cpp).
#include "mapping/semantic_map.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "mapping/cell_store.hpp"
#include "mapping/fusion.hpp"
#include "mapping/semantic_map_file.hpp"
#include "core/timing.hpp"

namespace roctomap::mapping {

struct SemanticMap::Impl {
  Impl(const SemanticMapConfig& config, const nn::FusionLstm* lstm, int64_t layers, int64_t hidden, int64_t classes)
      : store(layers, hidden, classes, config.fusion != FusionType::kBayes),
        fusion(config.fusion, config.mntd, config.bayes_min_prob, lstm) {}

  CellStore store;
  Fusion fusion;
  // Per-scan buffers, reused.
  ScanObservations obs;
  std::vector<float> world;                        // [n, 3]
  ScanInsertion insertion;
  std::unordered_map<uint64_t, int32_t> scan_cell;  // packed key -> observation row
  std::vector<uint64_t> packed;                    // [M]
  std::vector<int32_t> point_cell;                 // [n] observation row, -1 when not inserted
  std::vector<int32_t> offset, fill;               // [M + 1], [M]
  std::vector<int32_t> detection_rows;             // detector rows of the cells' points, grouped by cell
  std::vector<uint32_t> slots;                     // [M]
  nn::Tensor features_buf, probs_buf;              // flat, grown as needed
};

namespace {

using core::Clock;
using core::ms_since;

constexpr int64_t kClasses = 4;  // CellView::probs

// A [rows, cols] view of the front of a flat buffer, grown when too small.
nn::Tensor front_rows(nn::Tensor& flat, int64_t rows, int64_t cols) {
  const int64_t n = rows * cols, have = flat.data() ? flat.numel() : 0;
  if (have < std::max<int64_t>(n, 1)) flat = nn::Tensor::empty(nn::Shape{std::max<int64_t>(n, have + have / 2)});
  return flat.rows_view(0, n).reshape(nn::Shape{rows, cols});
}

}  // namespace

// ---------------------------------------------------------------- the map

SemanticMap::SemanticMap(const SemanticMapConfig& config, const nn::FusionLstm* lstm)
    : config_(config), lstm_(lstm), occupancy_(config.occupancy) {
  if (config.fusion != FusionType::kBayes) {
    if (!lstm) throw std::invalid_argument("SemanticMap: fusion '" + fusion_type_name(config.fusion) + "' needs a fusion LSTM");
    if (lstm->config().num_classes != kClasses)
      throw std::invalid_argument("SemanticMap: the fusion LSTM " + lstm->architecture() + " does not have 4 classes");
  }
  const bool with_lstm = config.fusion != FusionType::kBayes;
  impl_ = std::make_shared<Impl>(config, lstm, with_lstm ? lstm->config().num_layers : 0,
                                 with_lstm ? lstm->config().hidden : 0, kClasses);
}

const ScanObservations& SemanticMap::integrate(const data::Scan& scan, const data::Pose& pose,
                                               const ScanDetection& detection, double time, int64_t frame,
                                               ScanTimings* timings) {
  Impl& m = *impl_;
  const size_t n = scan.size();
  const int64_t rows = detection.num_clusters() + 1;
  const int64_t F = detection.features.cols();
  if (detection.cluster_of.size() != n || detection.features.rows() != rows || detection.probs.rows() != rows ||
      detection.probs.cols() != kClasses)
    throw std::invalid_argument("SemanticMap::integrate: the detection does not match the scan (" + std::to_string(n) +
                                " points, " + std::to_string(rows - 1) + " clusters)");
  if (lstm_ && config_.fusion != FusionType::kBayes && F != lstm_->config().input)
    throw std::invalid_argument("SemanticMap::integrate: detector features of width " + std::to_string(F) +
                                ", the fusion LSTM takes " + std::to_string(lstm_->config().input));
  const auto t_start = Clock::now();

  // Transform to the world frame (Sec. III-C: the odometry T_t).
  auto t0 = Clock::now();
  m.world.resize(3 * n);
  const Eigen::Matrix3d R = pose.linear();
  const Eigen::Vector3d T = pose.translation();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = R * scan.point(i).cast<double>() + T;
    for (int k = 0; k < 3; ++k) m.world[3 * i + k] = static_cast<float>(p[k]);
  }
  const double transform_ms = ms_since(t0);

  // Occupancy: ray casting and the log-odds update (non-finite points skipped).
  t0 = Clock::now();
  occupancy_.insert(m.world.data(), n, T, time, &m.insertion);
  const double insert_ms = ms_since(t0);

  // Eq. 7: one observation per observed cell, the mean of its points' detector
  // features and probabilities. Cells are numbered in the order of their first
  // point; a cell's points are grouped by detector row, so a cell inside one
  // cluster costs one row of the feature table, not one per point.
  t0 = Clock::now();
  ScanObservations& obs = m.obs;
  obs.keys.clear();
  obs.points.clear();
  obs.time = time;
  obs.frame = frame;
  m.packed.clear();
  m.scan_cell.clear();
  m.point_cell.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    if (!m.insertion.point_valid[i]) continue;
    const octomap::OcTreeKey& k = m.insertion.point_key[i];
    const auto [it, added] = m.scan_cell.try_emplace(OccupancyMap::pack(k), static_cast<int32_t>(obs.keys.size()));
    if (added) {
      obs.keys.push_back(k);
      m.packed.push_back(it->first);
      obs.points.push_back(0);
    }
    ++obs.points[it->second];
    m.point_cell[i] = it->second;
  }
  const auto M = static_cast<int64_t>(obs.keys.size());
  m.offset.assign(M + 1, 0);
  for (int64_t c = 0; c < M; ++c) m.offset[c + 1] = m.offset[c] + obs.points[c];
  m.fill.assign(M, 0);
  m.detection_rows.resize(m.offset[M]);
  for (size_t i = 0; i < n; ++i)
    if (const int32_t c = m.point_cell[i]; c >= 0) m.detection_rows[m.offset[c] + m.fill[c]++] = detection.row(i);
  obs.features = front_rows(m.features_buf, M, F);
  obs.probs = front_rows(m.probs_buf, M, kClasses);
  const float* det_f = detection.features.data();
  const float* det_p = detection.probs.data();
#pragma omp parallel for schedule(dynamic, 256) if (M >= 1024)
  for (int64_t c = 0; c < M; ++c) {
    int32_t* r = m.detection_rows.data() + m.offset[c];
    const int32_t count = obs.points[c];
    std::sort(r, r + count);
    float* f = obs.features.data() + c * F;
    float* p = obs.probs.data() + c * kClasses;
    std::fill(f, f + F, 0.0f);
    std::fill(p, p + kClasses, 0.0f);
    for (int32_t a = 0; a < count;) {
      int32_t b = a + 1;
      while (b < count && r[b] == r[a]) ++b;
      const auto w = static_cast<float>(b - a);
      const float* src_f = det_f + static_cast<int64_t>(r[a]) * F;
      const float* src_p = det_p + static_cast<int64_t>(r[a]) * kClasses;
      for (int64_t j = 0; j < F; ++j) f[j] += w * src_f[j];
      for (int64_t j = 0; j < kClasses; ++j) p[j] += w * src_p[j];
      a = b;
    }
    const float inv = 1.0f / static_cast<float>(count);
    for (int64_t j = 0; j < F; ++j) f[j] *= inv;
    for (int64_t j = 0; j < kClasses; ++j) p[j] *= inv;
  }
  const double pooling_ms = ms_since(t0);

  // Fusion of the observations into the cells' payloads.
  t0 = Clock::now();
  m.slots.resize(M);
  for (int64_t c = 0; c < M; ++c) m.slots[c] = m.store.find_or_add(m.packed[c]);
  m.fusion.fuse(obs, m.slots, m.store);
  const double fusion_ms = ms_since(t0);

  if (timings) {
    timings->transform_ms = transform_ms;
    timings->insert_ms = insert_ms;
    timings->pooling_ms = pooling_ms;
    timings->fusion_ms = fusion_ms;
    timings->total_ms = ms_since(t_start);
    timings->insertion.occupied_updates = m.insertion.occupied_updates;
    timings->insertion.free_updates = m.insertion.free_updates;
    timings->insertion.retained = m.insertion.retained;
    timings->insertion.raycast_ms = m.insertion.raycast_ms;
    timings->insertion.update_ms = m.insertion.update_ms;
    timings->insertion.point_key.clear();
    timings->insertion.point_valid.clear();
  }
  return obs;
}

double SemanticMap::fuse(const ScanObservations& obs) {
  Impl& m = *impl_;
  const auto M = static_cast<int64_t>(obs.keys.size());
  if (lstm_ && config_.fusion != FusionType::kBayes && M > 0 && obs.features.cols() != lstm_->config().input)
    throw std::invalid_argument("SemanticMap::fuse: observation features of width " +
                                std::to_string(obs.features.cols()) + ", the fusion LSTM takes " +
                                std::to_string(lstm_->config().input));
  const auto t0 = Clock::now();
  m.slots.resize(M);
  for (int64_t c = 0; c < M; ++c) m.slots[c] = m.store.find_or_add(OccupancyMap::pack(obs.keys[c]));
  m.fusion.fuse(obs, m.slots, m.store);
  return ms_since(t0);
}

size_t SemanticMap::num_cells() const { return impl_->store.size(); }

std::vector<CellView> SemanticMap::cells() const {
  const CellStore& s = impl_->store;
  const octomap::OcTree& tree = occupancy_.tree();
  std::vector<CellView> out;
  out.reserve(s.size());
  for (const uint32_t slot : s.slots_by_key()) {
    CellView v;
    v.key = OccupancyMap::unpack(s.key(slot));
    const octomap::point3d c = tree.keyToCoord(v.key);
    v.centre = Eigen::Vector3d(c.x(), c.y(), c.z());
    // A pruned leaf answers with its parent, which holds the same value.
    const octomap::OcTreeNode* node = tree.search(v.key);
    v.occupancy = node ? static_cast<float>(node->getOccupancy()) : 0.0f;
    std::copy(s.probs(slot), s.probs(slot) + kClasses, v.probs.begin());
    v.label = static_cast<int32_t>(std::max_element(v.probs.begin(), v.probs.end()) - v.probs.begin());
    v.last_time = s.last_time(slot);
    v.last_frame = s.last_frame(slot);
    v.observations = s.observations(slot);
    out.push_back(v);
  }
  return out;
}

bool SemanticMap::cell_state(const octomap::OcTreeKey& key, std::vector<float>* h, std::vector<float>* c) const {
  const CellStore& s = impl_->store;
  const int64_t slot = s.find(OccupancyMap::pack(key));
  if (slot < 0 || !s.with_state()) return false;
  const int64_t n = s.layers() * s.hidden();
  const auto i = static_cast<uint32_t>(slot);
  if (h) h->assign(s.h(i), s.h(i) + n);
  if (c) c->assign(s.c(i), s.c(i) + n);
  return true;
}

size_t SemanticMap::memory_bytes() const {
  const Impl& m = *impl_;
  const auto tensor_bytes = [](const nn::Tensor& t) { return t.data() ? t.numel() * sizeof(float) : 0; };
  return occupancy_.memory_bytes() + m.store.memory_bytes() + m.fusion.memory_bytes() +
         tensor_bytes(m.features_buf) + tensor_bytes(m.probs_buf) +
         m.scan_cell.size() * 3 * sizeof(uint64_t) + m.scan_cell.bucket_count() * sizeof(void*) +
         m.world.capacity() * sizeof(float) +
         (m.point_cell.capacity() + m.offset.capacity() + m.fill.capacity() + m.detection_rows.capacity()) *
             sizeof(int32_t) +
         m.packed.capacity() * sizeof(uint64_t) + m.slots.capacity() * sizeof(uint32_t);
}

size_t SemanticMap::payload_bytes_per_cell() const { return impl_->store.payload_bytes_per_cell(); }

// ---------------------------------------------------------------- save / load
// The file itself: semantic_map_file.cpp.

void SemanticMap::save(const std::string& path) const { map_file::save(path, *this, lstm_, impl_->store); }

std::unique_ptr<SemanticMap> SemanticMap::load(const std::string& path, const nn::FusionLstm* lstm) {
  return map_file::load(path, lstm, [](SemanticMap& m) { return map_file::MapParts{m.occupancy_, m.impl_->store}; });
}

}  // namespace roctomap::mapping
