#pragma once
// Semantic fusion (Sec. III-D and the baselines of Sec. IV-B): one scan's cell
// observations (Eq. 7) into the payloads of their cells (cell_store.hpp).
//   nap    Nap-LSTM: a cell's state is kept while Mntd::keeps says so, else
//          zeroed; then one batched FusionLstm step over all observed cells.
//   lstm   the same step, but the state is kept only when the cell was also
//          observed in the previous frame (MNTD = 0 frames).
//   bayes  Eq. 1 on the averaged detector probabilities, in log space, from a
//          uniform prior, each class clamped to at least bayes_min_prob.
#include <cstdint>
#include <span>

#include "mapping/cell_store.hpp"
#include "mapping/semantic_map.hpp"

namespace roctomap::mapping {

// Eq. 1 for one cell: posterior <- normalise(posterior * observation), in
// log space (double), then the clamp: every class below min_prob is set to
// min_prob and the others are scaled to fill the rest, until none is below.
// `first`: no earlier observation, the prior is uniform. Observation
// probabilities of 0 count as 1e-30 so that no log is -inf.
// min_prob must lie in [0, 1 / classes).
void bayes_update(float* posterior, const float* observation, int64_t classes, float min_prob, bool first);

class Fusion {
 public:
  // lstm: required for nap and lstm (std::invalid_argument when missing).
  Fusion(FusionType type, const Mntd& mntd, float bayes_min_prob, const nn::FusionLstm* lstm);

  FusionType type() const { return type_; }
  // Whether a cell keeps its state across the gap: the MNTD rule for nap,
  // 0 frames for lstm (unused by bayes).
  const Mntd& nap_rule() const { return rule_; }

  // Fuses row m of obs into slots[m] (distinct slots): state (nap, lstm),
  // probs, last time and frame (obs.time, obs.frame), observations + 1. A slot
  // with no observation yet starts from the zero state / the uniform prior.
  void fuse(const ScanObservations& obs, std::span<const uint32_t> slots, CellStore& store);

  // Bytes of the reused batch buffers.
  size_t memory_bytes() const;

 private:
  void fuse_lstm(const ScanObservations& obs, std::span<const uint32_t> slots, CellStore& store);
  void fuse_bayes(const ScanObservations& obs, std::span<const uint32_t> slots, CellStore& store) const;

  FusionType type_;
  Mntd rule_;
  float bayes_min_prob_;
  const nn::FusionLstm* lstm_;
  // Batch buffers, grown as needed and reused by every scan (flat; a scan
  // uses a [layers, N, hidden] / [N, classes] view of their front).
  nn::Tensor h_, c_, probs_;
};

}  // namespace roctomap::mapping
