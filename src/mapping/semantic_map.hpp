#pragma once
// The Recurrent-OctoMap (Sec. III-C, III-D): occupancy from OccupancyMap and,
// per occupied cell, a semantic payload: the fusion state (two LSTM layers, h
// and c, 128 each), the latest class probabilities, and the time and frame of
// the last observation. The payload lives in a slot-indexed store keyed by
// OcTreeKey (cell_store.hpp), not in the tree's nodes: the LSTM step gathers
// the states of all cells observed in a scan into one batch.
//
// Per scan (integrate): transform to the world frame, update occupancy,
// average the detector's point features per cell (Eq. 7: one observation per
// observed cell per scan), then fuse with the selected strategy:
//   nap    Nap-LSTM: a cell keeps its state while it naps up to MNTD (mntd.hpp)
//   lstm   the same LSTM without napping: the state resets to zeros whenever a
//          frame passes without an observation of the cell (MNTD = 0 frames)
//   bayes  Eq. 1 on the detector's probabilities, in log space, uniform prior,
//          clamped so that no class reaches probability 0
#include <octomap/OcTree.h>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "data/types.hpp"
#include "mapping/detector.hpp"
#include "mapping/mntd.hpp"
#include "mapping/occupancy.hpp"
#include "mapping/state_precision.hpp"
#include "nn/models/fusion_lstm.hpp"

namespace roctomap::mapping {

enum class FusionType { kNap, kLstm, kBayes };
FusionType parse_fusion_type(const std::string& s);  // "nap" | "lstm" | "bayes"; std::invalid_argument
std::string fusion_type_name(FusionType t);

struct SemanticMapConfig {
  OccupancyConfig occupancy;
  FusionType fusion = FusionType::kNap;
  Mntd mntd = Mntd::seconds(86400.0);  // one day (the paper's test setting)
  float bayes_min_prob = 1e-4f;        // clamp of each fused class probability
  // How the cells keep their LSTM states (nap, lstm): 16 bits halve the
  // payload; the step itself is fp32 (docs/DESIGN.md, "16-bit cell states").
  StatePrecision state_precision = StatePrecision::kF16;
};

// The observations of one scan, one per observed cell (Eq. 7).
struct ScanObservations {
  std::vector<octomap::OcTreeKey> keys;  // [M]
  nn::Tensor features;                   // [M, 256] mean of the points' features
  nn::Tensor probs;                      // [M, classes] mean of the points' detector probabilities
  std::vector<int32_t> points;           // [M] points per cell
  // The cells' inputs as mixtures of the detector's rows, set by integrate
  // for the LSTM `input_gates_of` (else that is null): row_gates [S + 1, 4H]
  // is its first input product of each detector row (FusionLstm::input_gates)
  // and cell m's product is the sum of mix_weight[k] * row_gates[mix_row[k]]
  // over k in [mix_begin[m], mix_begin[m] + mix_count[m]): the product of
  // the cell's mean feature up to rounding, for the cost of a few adds.
  nn::Tensor row_gates;
  std::vector<int32_t> mix_begin, mix_count, mix_row;
  std::vector<float> mix_weight;
  const nn::FusionLstm* input_gates_of = nullptr;
  double time = 0;
  int64_t frame = 0;
};

struct ScanTimings {
  double transform_ms = 0, insert_ms = 0, pooling_ms = 0, fusion_ms = 0, total_ms = 0;
  ScanInsertion insertion;  // counts (point_key/point_valid cleared)
};

// A cell of the map with its payload, for exports and evaluation.
struct CellView {
  octomap::OcTreeKey key;
  Eigen::Vector3d centre;
  float occupancy = 0;  // probability
  int32_t label = 0;    // argmax of probs
  std::array<float, 4> probs{};
  double last_time = 0;
  int64_t last_frame = 0;
  int64_t observations = 0;
};

class SemanticMap {
 public:
  // `lstm` (not owned, must outlive the map) is required for nap and lstm
  // fusion and ignored for bayes.
  SemanticMap(const SemanticMapConfig& config, const nn::FusionLstm* lstm);

  // One scan in the sensor frame with its world pose, the detector's output
  // for it, its time (seconds, with the day offset added) and its frame number
  // over the whole run. Returns this scan's observations (valid until the next
  // call), which the fusion training records.
  const ScanObservations& integrate(const data::Scan& scan, const data::Pose& pose, const ScanDetection& detection,
                                    double time, int64_t frame, ScanTimings* timings = nullptr);

  // Fuses observations made by another map (its integrate() result) without
  // touching this map's occupancy: several fusion strategies or MNTDs over one
  // run share the detection, occupancy and pooling (the experiment's methods).
  // Returns the milliseconds spent. An LSTM fusion steps from
  // observations.input_gates when they were pooled for its LSTM, else from
  // the features (the same up to rounding).
  double fuse(const ScanObservations& observations);

  // integrate() pools the first input product of `lstm` per cell
  // (ScanObservations::input_gates) also when this map's own fusion needs none
  // (Bayes): maps that fuse() its observations with that LSTM then give the
  // same bits as when they integrate themselves. Null: only for its own LSTM.
  void pool_input_gates_for(const nn::FusionLstm* lstm);

  const SemanticMapConfig& config() const { return config_; }
  const OccupancyMap& occupancy() const { return occupancy_; }
  size_t num_cells() const;  // cells with a payload
  // Every cell that has a payload (observed at least once), in key order,
  // with its current occupancy. A day's predicted map is the cells observed
  // that day (last_time >= the day's start) with the prediction of their last
  // observation; the evaluator compares those with the day's ground truth.
  std::vector<CellView> cells() const;
  // A cell's fusion state, h and c [layers][hidden] each; false (h, c
  // untouched) when the cell has no payload or the map keeps no state (bayes).
  bool cell_state(const octomap::OcTreeKey& key, std::vector<float>* h, std::vector<float>* c) const;
  // Bytes: tree, payload store, indices, batch buffers; and the payload of
  // one cell (state, probs, times, count, key; without the key index).
  size_t memory_bytes() const;
  size_t payload_bytes_per_cell() const;

  // The whole map (occupancy, payload, times, config) in one HDF5 file, atomic.
  // load() refuses with data::DataError naming the file a truncated or foreign
  // file, another format version, or (when given) an LSTM of another
  // architecture; it restores the config the map was saved with.
  void save(const std::string& path) const;
  static std::unique_ptr<SemanticMap> load(const std::string& path, const nn::FusionLstm* lstm);

 private:
  struct Impl;
  SemanticMapConfig config_;
  const nn::FusionLstm* lstm_;
  OccupancyMap occupancy_;
  std::shared_ptr<Impl> impl_;
};

}  // namespace roctomap::mapping
