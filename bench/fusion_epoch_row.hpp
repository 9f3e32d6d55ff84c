#pragma once
// The fusion_train_epoch row of bench_engine: one epoch of train_fusion_epoch
// (the Nap-LSTM's training: the default batch plan of 32 sequences, packed
// segments of 50 steps (truncated BPTT), cross-entropy, clipping at norm 5, Adam) over a fixed set of
// observation sequences, written to a file that torch_bench.py trains on too
// (the same sequences, batches and start points: the same work).
#include <cstdint>
#include <memory>
#include <string>

namespace fusion_bench {

// --- shapes shared with torch_bench.py ---
inline constexpr int kBatch = 32, kSegment = 50;
inline constexpr float kClip = 5.0f;
inline constexpr int64_t kSequences = 4000;  // about a tenth of the small preset's training cells

struct Row;
struct RowDeleter {
  void operator()(Row* r) const;
};
// Loads the sequences from an observation cache (observations != ""), or
// generates kSequences synthetic ones with the small preset's lengths; writes
// them and the epoch's batch plan to `sequences_out` when given. pool: the
// batch plan's length-sorting pool (FusionTrainConfig::bucket_pool; < 0: its default);
// packed: FusionTrainConfig::packed (false: the padded segments, for comparison).
std::unique_ptr<Row, RowDeleter> make_row(const std::string& observations, const std::string& sequences_out,
                                          int pool = -1, bool packed = true);
// One training epoch; returns the observation steps trained.
int64_t run_epoch(Row& row);
// A line of facts about the set and the plan (for stderr).
std::string describe(const Row& row);

}  // namespace fusion_bench
