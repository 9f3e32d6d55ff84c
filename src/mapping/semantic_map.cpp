// The Recurrent-OctoMap (Sec. III-C, III-D): occupancy, Eq. 7 pooling, fusion,
// and the map's HDF5 file (semantic_map_file.cpp).
#include "mapping/semantic_map.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "mapping/cell_pooling.hpp"
#include "mapping/cell_store.hpp"
#include "mapping/fusion.hpp"
#include "mapping/semantic_map_file.hpp"
#include "core/timing.hpp"

namespace roctomap::mapping {

struct SemanticMap::Impl {
  Impl(const SemanticMapConfig& config, const nn::FusionLstm* lstm, int64_t layers, int64_t hidden, int64_t classes)
      : store(layers, hidden, classes, config.fusion != FusionType::kBayes, config.state_precision),
        fusion(config.fusion, config.mntd, config.bayes_min_prob, lstm) {}

  CellStore store;
  Fusion fusion;
  // Per-scan buffers, reused.
  ScanObservations obs;
  std::vector<float> world;                        // [n, 3]
  ScanInsertion insertion;
  CellPooling pooling;                             // Eq. 7
  nn::Tensor row_gates_buf;                        // flat [S + 1, 4H]: the LSTM's input product per detector row
  const nn::FusionLstm* gates_lstm = nullptr;      // pool_input_gates_for
  std::vector<uint32_t> slots;                     // [M]
};

namespace {

using core::Clock;
using core::ms_since;

constexpr int64_t kClasses = 4;  // CellView::probs


}  // namespace

// ---------------------------------------------------------------- the map

namespace {

// The detector's output for the scan: a row per point, S cluster rows plus
// the background row of features [S + 1, F] and probabilities [S + 1, 4]; F
// the LSTM's input width when there is one.
void check_detection(const data::Scan& scan, const ScanDetection& detection, const nn::FusionLstm* lstm) {
  const size_t n = scan.size();
  const int64_t rows = detection.num_clusters() + 1;
  const int64_t F = detection.features.cols();
  if (detection.cluster_of.size() != n || detection.features.rows() != rows || detection.probs.rows() != rows ||
      detection.probs.cols() != kClasses)
    throw std::invalid_argument("SemanticMap::integrate: the detection does not match the scan (" + std::to_string(n) +
                                " points, " + std::to_string(rows - 1) + " clusters)");
  if (lstm && F != lstm->config().input)
    throw std::invalid_argument("SemanticMap::integrate: detector features of width " + std::to_string(F) +
                                ", the fusion LSTM takes " + std::to_string(lstm->config().input));
}

// Sec. III-C: the scan's points in the world frame, R x + T with the
// odometry pose T_t (in double), as float [n, 3].
void transform_to_world(const data::Scan& scan, const data::Pose& pose, std::vector<float>& world) {
  const size_t n = scan.size();
  world.resize(3 * n);
  const Eigen::Matrix3d R = pose.linear();
  const Eigen::Vector3d T = pose.translation();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = R * scan.point(i).cast<double>() + T;
    for (int k = 0; k < 3; ++k) world[3 * i + k] = static_cast<float>(p[k]);
  }
}

// Sec. III-D: the observed cells' slots in the store (a cell observed for
// the first time gets a new one), then one batched step of the fusion over
// all of them.
void fuse_cells(const ScanObservations& obs, Fusion& fusion, CellStore& store, std::vector<uint32_t>& slots) {
  slots.resize(obs.keys.size());
  for (size_t c = 0; c < obs.keys.size(); ++c) slots[c] = store.find_or_add(OccupancyMap::pack(obs.keys[c]));
  fusion.fuse(obs, slots, store);
}

// The step times and the insertion's counts and times (its per-point
// vectors cleared).
void report_timings(const ScanTimings& t, const ScanInsertion& insertion, ScanTimings& out) {
  out.transform_ms = t.transform_ms;
  out.insert_ms = t.insert_ms;
  out.pooling_ms = t.pooling_ms;
  out.fusion_ms = t.fusion_ms;
  out.total_ms = t.total_ms;
  out.insertion.occupied_updates = insertion.occupied_updates;
  out.insertion.free_updates = insertion.free_updates;
  out.insertion.retained = insertion.retained;
  out.insertion.raycast_ms = insertion.raycast_ms;
  out.insertion.update_ms = insertion.update_ms;
  out.insertion.point_key.clear();
  out.insertion.point_valid.clear();
}

}  // namespace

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
  check_detection(scan, detection, config_.fusion != FusionType::kBayes ? lstm_ : nullptr);
  Impl& m = *impl_;
  const auto t_start = Clock::now();
  ScanTimings t;
  // Transform to the world frame (Sec. III-C: the odometry T_t).
  auto t0 = Clock::now();
  transform_to_world(scan, pose, m.world);
  t.transform_ms = ms_since(t0);
  // Insert into the occupancy: ray casting and the log-odds update.
  t0 = Clock::now();
  occupancy_.insert(m.world.data(), scan.size(), pose.translation(), time, &m.insertion);
  t.insert_ms = ms_since(t0);
  // Pool the point features per cell (Eq. 7, average pooling).
  t0 = Clock::now();
  m.obs.time = time;
  m.obs.frame = frame;
  const nn::FusionLstm* gates_lstm = config_.fusion != FusionType::kBayes ? lstm_ : m.gates_lstm;
  if (gates_lstm && detection.features.cols() == gates_lstm->config().input) {
    // The first LSTM layer's input product once per detector row (cluster),
    // pooled per cell with the features (docs/DESIGN.md, "Speed per scan").
    const int64_t R = detection.features.rows(), G = 4 * gates_lstm->config().hidden;
    const int64_t have = m.row_gates_buf.data() ? m.row_gates_buf.numel() : 0;
    if (have < R * G) m.row_gates_buf = nn::Tensor::empty(nn::Shape{std::max(R * G, have + have / 2)});
    m.obs.row_gates = m.row_gates_buf.rows_view(0, R * G).reshape(nn::Shape{R, G});
    gates_lstm->input_gates(detection.features, m.obs.row_gates);
    pool_cells(m.insertion, detection, m.pooling, m.obs, true);
    m.obs.input_gates_of = gates_lstm;
  } else {
    pool_cells(m.insertion, detection, m.pooling, m.obs);
    m.obs.row_gates = nn::Tensor();
    m.obs.input_gates_of = nullptr;
  }
  t.pooling_ms = ms_since(t0);
  // Fuse: one batched LSTM step (nap, lstm) or Eq. 1 (bayes) per observed cell.
  t0 = Clock::now();
  fuse_cells(m.obs, m.fusion, m.store, m.slots);
  t.fusion_ms = ms_since(t0);
  t.total_ms = ms_since(t_start);
  if (timings) report_timings(t, m.insertion, *timings);
  return m.obs;
}

double SemanticMap::fuse(const ScanObservations& obs) {
  Impl& m = *impl_;
  const auto M = static_cast<int64_t>(obs.keys.size());
  if (lstm_ && config_.fusion != FusionType::kBayes && M > 0 && obs.features.cols() != lstm_->config().input)
    throw std::invalid_argument("SemanticMap::fuse: observation features of width " +
                                std::to_string(obs.features.cols()) + ", the fusion LSTM takes " +
                                std::to_string(lstm_->config().input));
  const auto t0 = Clock::now();
  fuse_cells(obs, m.fusion, m.store, m.slots);
  return ms_since(t0);
}

void SemanticMap::pool_input_gates_for(const nn::FusionLstm* lstm) { impl_->gates_lstm = lstm; }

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
  std::vector<float> hs(static_cast<size_t>(n)), cs(static_cast<size_t>(n));
  s.read_state(i, hs.data(), cs.data());
  if (h) *h = std::move(hs);
  if (c) *c = std::move(cs);
  return true;
}

size_t SemanticMap::memory_bytes() const {
  const Impl& m = *impl_;
  return occupancy_.memory_bytes() + m.store.memory_bytes() + m.fusion.memory_bytes() + m.pooling.memory_bytes() +
         (m.row_gates_buf.data() ? m.row_gates_buf.numel() * sizeof(float) : 0) + m.world.capacity() * sizeof(float) + m.slots.capacity() * sizeof(uint32_t);
}

size_t SemanticMap::payload_bytes_per_cell() const { return impl_->store.payload_bytes_per_cell(); }

// ---------------------------------------------------------------- save / load
// The file itself: semantic_map_file.cpp.

void SemanticMap::save(const std::string& path) const { map_file::save(path, *this, lstm_, impl_->store); }

std::unique_ptr<SemanticMap> SemanticMap::load(const std::string& path, const nn::FusionLstm* lstm) {
  return map_file::load(path, lstm, [](SemanticMap& m) { return map_file::MapParts{m.occupancy_, m.impl_->store}; });
}

}  // namespace roctomap::mapping
