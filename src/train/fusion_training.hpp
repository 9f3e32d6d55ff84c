#pragma once
// Training the shared-weight Nap-LSTM of the Recurrent-OctoMap (Sec. III-D,
// IV-B): sequence to sequence from a cell's observations to its labels, with
// the MNTD infinite (a sequence is the cell's observations only, so napping
// through unobserved frames is implicit), mini-batches of 32 sequences, each
// from a random start point to its end (fusion_batches.hpp), unrolled with
// truncated BPTT over segments of a fixed length (the state carried into the
// next segment detached), each segment packed: only the rows still running at
// a step are computed (make_packed_batch), 100 epochs of Adam with lr 0.001
// decayed by 0.95 per epoch, NLL loss. Validation steps every validation
// sequence from its start; early stopping keeps the best epoch's weights.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/thread_governor.hpp"
#include "mapping/mntd.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/weights_io.hpp"
#include "train/fusion_batches.hpp"
#include "train/observations.hpp"

namespace roctomap::nn {
class Adam;
}

namespace roctomap {

class ProgressBar;

struct FusionTrainConfig {
  // Optimisation (the paper: batch 32, 100 epochs, lr 0.001, decay 0.95).
  int epochs = 100;
  float lr = 0.001f;
  float lr_decay = 0.95f;
  int batch = 32;               // sequences per mini-batch
  int segment = 50;             // truncated BPTT: steps per unrolled segment
  float clip_grad_norm = 5.0f;  // 0: off
  // Inverse-frequency weights of the targets in the loss. Off by default, as
  // in the paper (plain NLL): with them the LSTM trades background precision
  // for object recall (docs/DESIGN.md, "Fusion training").
  bool class_weights = false;
  bool random_start = true;     // each sequence from a random start point (else from 0)
  // Length bucketing (fusion_batches.hpp): batches per pool of sequences
  // sorted by remaining length; 0: plain shuffled batches (each runs to its
  // longest remainder; packed segments compute none of the padding). Off by
  // default: with packed segments bucketing saves only ~10 % more and trains
  // another model, whose Table I dropped (Nap-LSTM mean IoU 53.9 -> 44.9;
  // docs/DESIGN.md, "Fusion training speed").
  int bucket_pool = 0;
  // Packed segments (make_packed_batch): only the rows still running at a
  // step are computed, so a segment costs its observed steps. false: padded
  // segments (every row runs every step; the same training up to rounding).
  bool packed = true;
  // The training MNTD: the state resets when a sequence's gap between two
  // observations exceeds it. The paper trains with MNTD = infinity (off).
  mapping::Mntd mntd = mapping::Mntd::infinite();
  // Early stopping: stop after this many epochs without a better validation
  // score (0: never); fusion.h5 is the best epoch's.
  int patience = 10;
  // The score: the validation mean accuracy (false, the default), or the
  // validation loss (lower is better). Neither is safe alone: on the small
  // preset with the ground-frame detector the mean accuracy once peaked at
  // epoch 5 of a run whose loss fell to epoch 16, and that model lost Table
  // I's overall accuracy to the Bayesian update; on the tiny test lot the
  // lowest loss came with the worst map (docs/DESIGN.md, "Height above the
  // ground").
  bool select_by_val_loss = false;
  int val_batch = 256;          // sequences per validation batch
  uint64_t seed = 1;
  // Output: DIR/checkpoint.h5 (every epoch), DIR/fusion.h5 (best epoch),
  // DIR/metrics.csv, DIR/loss.png, DIR/accuracy.png.
  std::string out_dir;
  bool resume = false;          // continue from DIR/checkpoint.h5 when present
  bool progress = true;
  // Each step's thread count (up to OpenMP's current count) chosen from the
  // steps' times; the weights are the same for every count. On unless the
  // user fixed the count (--threads N).
  bool adaptive_threads = core::adaptive_threads();
};

struct FusionEpoch {
  int epoch = 0;  // 1-based
  float lr = 0;
  double train_loss = 0, train_accuracy = 0, train_mean_accuracy = 0;
  double val_loss = 0, val_accuracy = 0, val_mean_accuracy = 0;
  double seconds = 0;
  double steps_per_second = 0;  // observation steps (not padding) trained per second
  // The fields in order: metrics.csv's columns, the checkpoint's history (TrainingLog).
  template <class Self, class F>
  static void fields(Self& e, F&& f) {
    f("epoch", e.epoch), f("lr", e.lr), f("train_loss", e.train_loss), f("train_accuracy", e.train_accuracy);
    f("train_mean_accuracy", e.train_mean_accuracy), f("val_loss", e.val_loss), f("val_accuracy", e.val_accuracy);
    f("val_mean_accuracy", e.val_mean_accuracy), f("seconds", e.seconds), f("steps_per_second", e.steps_per_second);
  }
};

struct FusionTrainResult {
  std::vector<FusionEpoch> history;  // every epoch so far (resumed ones included)
  int best_epoch = 0;                // whose weights are in fusion.h5 and in the model
  bool stopped_early = false;
};

// Per-step metrics of the model over every observation with a target, the
// state running through each sequence from its start (MNTD resets as given).
struct SequenceEval {
  double loss = 0, accuracy = 0, mean_accuracy = 0;
  int64_t steps = 0;
  std::vector<std::vector<int64_t>> confusion;  // [truth][predicted]
};
SequenceEval evaluate_sequences(const nn::FusionLstm& model, const ObservationSet& set, int batch = 256,
                                int segment = 50, const mapping::Mntd& mntd = mapping::Mntd::infinite());

// Trains `model` (initialised, or restored from the checkpoint when
// resuming). On return the model holds the best epoch's weights (the last
// epoch's without a validation set).
FusionTrainResult train_fusion(nn::FusionLstm& model, const ObservationSet& train, const ObservationSet& val,
                               const FusionTrainConfig& cfg);

// One epoch of training over `batches` (no validation, nothing written; the
// bench times exactly this): per batch, segments of cfg.segment steps, each an
// optimizer step on the rows still running. Advances `bar` per batch when given.
// `threads`: the run's thread choice, kept from epoch to epoch (null: one of
// the epoch's own, after cfg.adaptive_threads).
struct FusionEpochTrain {
  double loss = 0, accuracy = 0, mean_accuracy = 0;
  int64_t observed = 0;         // observation steps trained
  int64_t processed = 0;        // row-steps run (observed + padding)
  int64_t optimizer_steps = 0;
};
FusionEpochTrain train_fusion_epoch(nn::FusionLstm& model, nn::Adam& adam, const ObservationSet& train,
                                    std::span<const FusionBatch> batches, const FusionTrainConfig& cfg,
                                    ProgressBar* bar = nullptr, core::GovernedThreads* threads = nullptr);
// The batch plan of a training config (batch, random_start, bucket_pool, seed).
FusionBatchPlan batch_plan(const FusionTrainConfig& cfg);

// --- Batches (exposed for the tests) ---------------------------------------
// Steps [t0, t1) of a mini-batch, time-major for FusionLstm::forward: row b
// is sequence seqs[b] from its observation starts[b]; step t of the batch is
// its observation starts[b] + t. Past a sequence's end the row is padding:
// step mask 0 (the state naps, unchanged), target kIgnoreLabel (no loss), x 0.
// reset = 1 where the gap to the previous observation exceeds `mntd`.
struct SequenceBatch {
  nn::Tensor x;                  // [t1 - t0, B, feature_dim]
  std::vector<uint8_t> step;     // [(t1 - t0) * B]
  std::vector<uint8_t> reset;    // [(t1 - t0) * B]
  std::vector<int32_t> target;   // [(t1 - t0) * B]
  int64_t observed = 0;          // steps that are not padding
};
SequenceBatch make_sequence_batch(const ObservationSet& set, std::span<const size_t> seqs,
                                  std::span<const int64_t> starts, int64_t t0, int64_t t1,
                                  const mapping::Mntd& mntd = mapping::Mntd::infinite());

// The same steps packed (nn::lstm_layer_packed): only the rows still running
// at a step are stored, step t's rows after step t-1's. The rows must be in
// non-increasing order of remainder (length - start), as a FusionBatch's are,
// so that the rows running at every step are a prefix.
struct PackedSequenceBatch {
  nn::Tensor x;                      // [P, feature_dim]
  std::vector<int64_t> batch_sizes;  // [t1 - t0] rows running at each step (non-increasing)
  std::vector<uint8_t> reset;        // [P]
  std::vector<int32_t> target;       // [P]
  int64_t observed() const { return static_cast<int64_t>(target.size()); }
};
PackedSequenceBatch make_packed_batch(const ObservationSet& set, std::span<const size_t> seqs,
                                      std::span<const int64_t> starts, int64_t t0, int64_t t1,
                                      const mapping::Mntd& mntd = mapping::Mntd::infinite());

// Inverse-frequency class weights of a set's targets: total / (K * count_c),
// 0 for absent classes.
std::vector<float> target_class_weights(const ObservationSet& set);

// "lstm/256-128x2/4" weights meta for fusion.h5 (class names, model = fusion).
nn::WeightsMeta fusion_meta(const nn::FusionLstm& model);

}  // namespace roctomap
