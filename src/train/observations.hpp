#pragma once
// The fusion network's training data (Sec. IV-B): for each map cell, the
// sequence of its semantic observations f_cell (Eq. 7, one per scan that
// observes the cell) over all training days in time order, each with the
// cell's ground-truth label on the day of the observation as its target.
// The Nap-LSTM is trained sequence to sequence on these (train_fusion).
//
// Memory: every observed cell of seven days is GBs of 256-float features, so
// the recorder keeps
//   - every cell that is an object (car, pedestrian, cyclist) in any training
//     day's ground truth, and
//   - a seeded random fraction of the other cells, chosen by a hash of the
//     cell key (the same cells on every run and every day), by default so
//     that background sequences are a minority (background_per_object);
// and optionally at most max_per_day observations of a cell per day (its
// first ones of the day). Sequences with no target at all (never in any
// day's ground truth, or "do not care" throughout) are dropped.
#include <array>
#include <climits>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "mapping/detector.hpp"
#include "mapping/ground_truth.hpp"
#include "mapping/mapping_run.hpp"
#include "mapping/semantic_map.hpp"
#include "core/classes.hpp"

namespace roctomap {

// Sequences of observations in flat arrays: sequence s holds observations
// [offsets[s], offsets[s + 1]) in time order.
struct ObservationSet {
  int64_t feature_dim = 256;
  std::vector<int64_t> offsets{0};          // [S + 1]
  std::vector<std::array<uint16_t, 3>> keys;  // [S] the cell (OcTreeKey)
  std::vector<float> features;              // [N, feature_dim]
  std::vector<double> time;                 // [N] map time (s, with the day offset)
  std::vector<int64_t> frame;               // [N] run frame
  std::vector<int32_t> target;              // [N] class on the observation's day, or kIgnoreLabel

  size_t size() const { return keys.size(); }  // sequences
  int64_t observations() const { return offsets.back(); }
  int64_t length(size_t s) const { return offsets[s + 1] - offsets[s]; }
  const float* feature(int64_t obs) const { return features.data() + obs * feature_dim; }
  // Room for that many sequences and observations (feature_dim set first).
  void reserve(size_t sequences, size_t observations);
  // Appends one sequence (features [n * feature_dim]).
  void add_sequence(const std::array<uint16_t, 3>& key, const float* feats, const double* times,
                    const int64_t* frames, const int32_t* targets, int64_t n);
};

struct ObservationStats {
  int64_t sequences = 0, observations = 0;
  int64_t object_sequences = 0;     // sequences with an object target on some day
  int64_t max_length = 0;
  double mean_length = 0;
  std::array<int64_t, kNumClasses> targets{};  // observations per target class
  int64_t ignored = 0;                         // observations with target kIgnoreLabel
};
ObservationStats observation_stats(const ObservationSet& set);

// Validation split by cell: a sequence goes to the second set when a hash of
// (its key, seed) falls below val_fraction; the same cells on every run.
std::pair<ObservationSet, ObservationSet> split_observations(const ObservationSet& set, double val_fraction,
                                                             uint64_t seed);
// The same split, consuming `set`: the training side is `set` compacted in
// place (its buffers kept), so the peak is the set plus the validation side
// rather than two copies of it. Equal to the copying split, field by field.
std::pair<ObservationSet, ObservationSet> split_observations(ObservationSet&& set, double val_fraction,
                                                             uint64_t seed);

struct ObservationRecorderConfig {
  // Background cells kept: background_fraction when in [0, 1]; otherwise (< 0)
  // chosen so that about background_per_object background cells are kept per
  // object cell of the ground truths given to the recorder (all of them when
  // no ground truth was given up front).
  double background_fraction = -1;
  double background_per_object = 0.5;
  // Observations of a cell per day (its first ones; a day is floor(time /
  // 86400 s) of the map time, which carries the day's offset); 0: no cap.
  int64_t max_per_day = 0;
  uint64_t seed = 1;
};

// Collects the observations of the training days' scans, in order:
//   ObservationRecorder rec(cfg, {&gt_day1, ..., &gt_day7});
//   per scan: rec.add(observations, that day's ground truth);
//   ObservationSet set = rec.finish();
// The ground truths given up front decide the kept cells (a cell that becomes
// a car on day 5 is recorded from day 1 on). A cell that is an object in a
// day's ground truth passed to add() is kept from then on even when it was
// not given up front.
class ObservationRecorder {
 public:
  explicit ObservationRecorder(const ObservationRecorderConfig& config = {},
                               const std::vector<const mapping::GroundTruthMap*>& training_days = {});
  // One scan's observations (one per observed cell) and its day's ground truth.
  void add(const mapping::ScanObservations& obs, const mapping::GroundTruthMap& day_gt);
  // Sequences in key order; the recorder is empty afterwards.
  ObservationSet finish();

  double background_fraction() const { return background_fraction_; }
  int64_t scans() const { return scans_; }
  int64_t observations_seen() const { return seen_; }
  int64_t observations_kept() const { return kept_; }

 private:
  struct Cell {
    std::vector<float> features;
    std::vector<double> time;
    std::vector<int64_t> frame;
    std::vector<int32_t> target;
    int64_t day = INT64_MIN;  // of the last observation (max_per_day)
    int64_t day_count = 0;
  };
  bool keep(uint64_t key);

  ObservationRecorderConfig config_;
  double background_fraction_ = 1.0;
  int64_t feature_dim_ = -1;
  std::unordered_set<uint64_t> objects_;
  std::unordered_map<uint64_t, Cell> cells_;
  int64_t scans_ = 0, seen_ = 0, kept_ = 0;
};

// --- Recording from the training days ------------------------------------
struct RecordObservationsConfig {
  // The map the observations come from; its fusion is set to bayes (the
  // observations do not depend on the fusion, and no LSTM is needed yet).
  mapping::SemanticMapConfig map;
  mapping::MapRunConfig run;
  ObservationRecorderConfig recorder;
  bool progress = true;
};

// Maps `days` of ROOT in order with `detector` into one map and records every
// scan's observations with that day's ground truth (ground_truth[i] is the
// ground truth of days[i], at the map's resolution). DataError from the
// readers; std::invalid_argument when the counts differ.
ObservationSet record_observations(const std::string& root, const std::vector<std::string>& days,
                                   const mapping::Detector& detector,
                                   const std::vector<mapping::GroundTruthMap>& ground_truth,
                                   const RecordObservationsConfig& config);

// --- The HDF5 cache ----------------------------------------------------------
// One file: /offsets, /keys, /features, /time, /frame, /target, and root
// attributes format = "roctomap-observations", version, feature_dim, a
// checksum over every dataset, and `inputs`: a text the caller writes to
// describe what the set was recorded from (detector weights checksum, data
// root, days, recorder config). Written atomically.
inline constexpr int kObservationsFormatVersion = 1;

void save_observations(const std::string& path, const ObservationSet& set, const std::string& inputs);

// The set, or std::nullopt when the file does not exist or was recorded from
// other inputs than `expected_inputs` (then its data is not read): the caller
// records again. data::DataError naming the file for a truncated or foreign
// file, another version, or a checksum mismatch.
std::optional<ObservationSet> load_observations(const std::string& path, const std::string& expected_inputs);

// The `inputs` text of a cache file (DataError as above).
std::string read_observations_inputs(const std::string& path);

}  // namespace roctomap
