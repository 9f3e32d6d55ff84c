#pragma once
// The mini-batches of one epoch of fusion training (train_fusion): which
// sequences train together, from which start point, in which order.
//
// A batch runs until its longest remainder ends, so batches of random
// remainders are mostly padding (the small preset's remainders are 1 to a
// few hundred steps, most of them short). The plan buckets by length: the
// shuffled sequences are cut into pools of `pool` batches, each pool sorted
// by remaining length (longest first, ties in shuffled order), cut into
// batches, and the batches of all pools shuffled. Within a batch the rows are
// thus in non-increasing order of remainder, so the rows still running at any
// step are a prefix of the batch (train_fusion drops the finished rows at
// every segment boundary). Everything depends on (seed, epoch) alone.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "train/observations.hpp"

namespace roctomap {

struct FusionBatch {
  std::vector<size_t> seqs;        // [B] sequence indices
  std::vector<int64_t> starts;     // [B] first observation of each row
  std::vector<int64_t> remaining;  // [B] length - start, non-increasing
  int64_t steps() const { return remaining.empty() ? 0 : remaining.front(); }
  // Rows still running at step t (a prefix of the batch).
  int64_t rows_at(int64_t t) const;
};

struct FusionBatchPlan {
  int batch = 32;            // sequences per batch
  bool random_start = true;  // each sequence from a random start point (else from 0)
  int pool = 64;             // batches per length-sorting pool; 0: no sorting (plain shuffle)
  uint64_t seed = 1;
};

// Every sequence of `set` exactly once. The shuffle and the start points are
// the same for every `pool` (the stream of the unbucketed plan).
std::vector<FusionBatch> plan_fusion_batches(const ObservationSet& set, const FusionBatchPlan& plan, int epoch);

}  // namespace roctomap
