#include "train/observations.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <utility>

#include "data/types.hpp"
#include "core/hash.hpp"
#include "core/hdf5_io.hpp"
#include "train/progress.hpp"

namespace roctomap {
namespace {

constexpr double kDay = 86400.0;
constexpr const char* kFormat = "roctomap-observations";

uint64_t pack_key(const uint16_t k[3]) { return uint64_t{k[0]} | uint64_t{k[1]} << 16 | uint64_t{k[2]} << 32; }

// splitmix64's finaliser: a well-mixed 64-bit hash of (key, seed).
uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
// Uniform in [0, 1), the same for a cell on every run.
double key_uniform(uint64_t key, uint64_t seed, uint64_t salt) {
  return static_cast<double>(mix(key ^ mix(seed * 0x100000001b3ull + salt)) >> 11) * (1.0 / 9007199254740992.0);
}

bool is_object(int32_t label) { return label == kCar || label == kPedestrian || label == kCyclist; }

// ------------------------------------------------------------- HDF5 cache
// Plumbing: core/hdf5_io.hpp; its core::Hdf5Error leaves the public functions
// as data::DataError (same message).

using core::Hdf5File;

// Faster: 8 bytes per multiply (the features are most of the file).
uint64_t checksum_words(const void* data, size_t bytes, uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = mix(h ^ w);
  }
  return core::fnv1a(p + i, bytes - i, h);  // FNV-1a over the tail
}

uint64_t set_checksum(const ObservationSet& s) {
  uint64_t h = 0xcbf29ce484222325ull;
  h = checksum_words(s.offsets.data(), s.offsets.size() * sizeof(int64_t), h);
  h = checksum_words(s.keys.data(), s.keys.size() * sizeof(s.keys[0]), h);
  h = checksum_words(s.features.data(), s.features.size() * sizeof(float), h);
  h = checksum_words(s.time.data(), s.time.size() * sizeof(double), h);
  h = checksum_words(s.frame.data(), s.frame.size() * sizeof(int64_t), h);
  h = checksum_words(s.target.data(), s.target.size() * sizeof(int32_t), h);
  return h;
}

// A dataset whose shape must be exactly `dims` (checked before out grows).
template <class T>
void read_vector(const Hdf5File& f, const std::string& path, const core::Dims& dims, std::vector<T>& out) {
  const core::Dataset d = core::open_dataset(f, path, core::elem_of<T>(), dims);
  size_t n = 1;
  for (const hsize_t k : dims) n *= k;
  out.resize(n);
  core::read_all(f, d, out.data());
}

// Opens an observation cache and checks format and version.
Hdf5File open_cache(const std::string& path) {
  Hdf5File f = core::open_file(path);
  if (!core::has_attr(f, "/", "format")) f.fail("missing attribute 'format' (not an observation cache)");
  const std::string format = core::read_attr_string(f, "/", "format");
  if (format != kFormat) f.fail("not an observation cache (format '" + format + "')");
  const int64_t version = core::read_attr_int(f, "/", "version");
  if (version != kObservationsFormatVersion)
    f.fail("observation cache version " + std::to_string(version) + ", this build reads version " +
           std::to_string(kObservationsFormatVersion));
  return f;
}

}  // namespace

// ------------------------------------------------------------- ObservationSet

void ObservationSet::reserve(size_t sequences, size_t n) {
  keys.reserve(sequences);
  offsets.reserve(sequences + 1);
  features.reserve(n * static_cast<size_t>(feature_dim));
  time.reserve(n);
  frame.reserve(n);
  target.reserve(n);
}

void ObservationSet::add_sequence(const std::array<uint16_t, 3>& key, const float* feats, const double* times,
                                  const int64_t* frames, const int32_t* targets, int64_t n) {
  keys.push_back(key);
  features.insert(features.end(), feats, feats + n * feature_dim);
  time.insert(time.end(), times, times + n);
  frame.insert(frame.end(), frames, frames + n);
  target.insert(target.end(), targets, targets + n);
  offsets.push_back(offsets.back() + n);
}

ObservationStats observation_stats(const ObservationSet& set) {
  ObservationStats st;
  st.sequences = static_cast<int64_t>(set.size());
  st.observations = set.observations();
  for (size_t s = 0; s < set.size(); ++s) {
    st.max_length = std::max(st.max_length, set.length(s));
    bool object = false;
    for (int64_t i = set.offsets[s]; i < set.offsets[s + 1]; ++i) object |= is_object(set.target[i]);
    st.object_sequences += object;
  }
  for (int32_t t : set.target) {
    if (t >= 0 && t < kNumClasses)
      ++st.targets[t];
    else
      ++st.ignored;
  }
  st.mean_length = st.sequences ? static_cast<double>(st.observations) / st.sequences : 0;
  return st;
}

std::pair<ObservationSet, ObservationSet> split_observations(const ObservationSet& set, double val_fraction,
                                                             uint64_t seed) {
  std::pair<ObservationSet, ObservationSet> out;
  out.first.feature_dim = out.second.feature_dim = set.feature_dim;
  for (size_t s = 0; s < set.size(); ++s) {
    const int64_t b = set.offsets[s];
    ObservationSet& dst = key_uniform(pack_key(set.keys[s].data()), seed, 2) < val_fraction ? out.second : out.first;
    dst.add_sequence(set.keys[s], set.feature(b), &set.time[b], &set.frame[b], &set.target[b], set.length(s));
  }
  return out;
}

std::pair<ObservationSet, ObservationSet> split_observations(ObservationSet&& set, double val_fraction,
                                                             uint64_t seed) {
  std::pair<ObservationSet, ObservationSet> out;
  ObservationSet& val = out.second;
  val.feature_dim = set.feature_dim;
  const int64_t dim = set.feature_dim;
  std::vector<uint8_t> to_val(set.size());
  int64_t val_obs = 0;
  size_t val_seqs = 0;
  for (size_t s = 0; s < set.size(); ++s) {
    to_val[s] = key_uniform(pack_key(set.keys[s].data()), seed, 2) < val_fraction;
    if (to_val[s]) val_obs += set.length(s), ++val_seqs;
  }
  val.reserve(val_seqs, static_cast<size_t>(val_obs));
  // Training sequences move down over the ones that left (the write point
  // never passes the read point), in their order.
  size_t seqs = 0;
  int64_t obs = 0;
  for (size_t s = 0; s < set.size(); ++s) {
    const int64_t b = set.offsets[s], n = set.length(s);
    if (to_val[s]) {
      val.add_sequence(set.keys[s], set.feature(b), &set.time[b], &set.frame[b], &set.target[b], n);
      continue;
    }
    if (obs != b) {
      std::copy_n(set.features.begin() + b * dim, n * dim, set.features.begin() + obs * dim);
      std::copy_n(set.time.begin() + b, n, set.time.begin() + obs);
      std::copy_n(set.frame.begin() + b, n, set.frame.begin() + obs);
      std::copy_n(set.target.begin() + b, n, set.target.begin() + obs);
    }
    set.keys[seqs] = set.keys[s];
    obs += n;
    set.offsets[++seqs] = obs;
  }
  set.keys.resize(seqs);
  set.offsets.resize(seqs + 1);
  set.features.resize(static_cast<size_t>(obs * dim));
  set.time.resize(obs);
  set.frame.resize(obs);
  set.target.resize(obs);
  out.first = std::move(set);
  return out;
}

// ------------------------------------------------------------- ObservationRecorder

ObservationRecorder::ObservationRecorder(const ObservationRecorderConfig& config,
                                         const std::vector<const mapping::GroundTruthMap*>& training_days)
    : config_(config) {
  std::unordered_set<uint64_t> background;
  for (const mapping::GroundTruthMap* gt : training_days)
    for (const mapping::GroundTruthCell& c : gt->cells())
      if (is_object(c.label)) objects_.insert(pack_key(c.key));
  for (const mapping::GroundTruthMap* gt : training_days)
    for (const mapping::GroundTruthCell& c : gt->cells())
      if (c.label == kBackground && !objects_.count(pack_key(c.key))) background.insert(pack_key(c.key));
  if (config_.background_fraction >= 0)
    background_fraction_ = std::min(1.0, config_.background_fraction);
  else if (!background.empty())
    background_fraction_ = std::min(1.0, config_.background_per_object * static_cast<double>(objects_.size()) /
                                             static_cast<double>(background.size()));
  else
    background_fraction_ = 1.0;
}

bool ObservationRecorder::keep(uint64_t key) {
  return objects_.count(key) || key_uniform(key, config_.seed, 1) < background_fraction_;
}

void ObservationRecorder::add(const mapping::ScanObservations& obs, const mapping::GroundTruthMap& day_gt) {
  const int64_t m = static_cast<int64_t>(obs.keys.size());
  ++scans_;
  seen_ += m;
  if (m == 0) return;
  const int64_t dim = obs.features.cols();
  if (obs.features.rows() != m)
    throw std::invalid_argument("ObservationRecorder::add: " + std::to_string(m) + " keys but " +
                                std::to_string(obs.features.rows()) + " feature rows");
  if (feature_dim_ < 0) feature_dim_ = dim;
  if (dim != feature_dim_)
    throw std::invalid_argument("ObservationRecorder::add: feature width " + std::to_string(dim) + ", expected " +
                                std::to_string(feature_dim_));
  const int64_t day = static_cast<int64_t>(std::floor(obs.time / kDay));
  for (int64_t i = 0; i < m; ++i) {
    uint16_t k[3] = {obs.keys[i][0], obs.keys[i][1], obs.keys[i][2]};
    const uint64_t key = pack_key(k);
    int32_t label = day_gt.label_at(k);
    if (label == mapping::GroundTruthMap::kNoCell) label = kIgnoreLabel;
    if (is_object(label)) objects_.insert(key);
    if (!keep(key)) continue;
    Cell& c = cells_[key];
    if (c.day != day) {
      c.day = day;
      c.day_count = 0;
    }
    if (config_.max_per_day > 0 && c.day_count >= config_.max_per_day) continue;
    ++c.day_count;
    const float* f = obs.features.data() + i * dim;
    c.features.insert(c.features.end(), f, f + dim);
    c.time.push_back(obs.time);
    c.frame.push_back(obs.frame);
    c.target.push_back(label);
    ++kept_;
  }
}

ObservationSet ObservationRecorder::finish() {
  ObservationSet set;
  set.feature_dim = feature_dim_ > 0 ? feature_dim_ : 256;
  std::vector<uint64_t> keys;
  keys.reserve(cells_.size());
  for (const auto& [k, c] : cells_) {
    // A sequence without a single target teaches nothing.
    if (std::any_of(c.target.begin(), c.target.end(), [](int32_t t) { return t >= 0; })) keys.push_back(k);
  }
  std::sort(keys.begin(), keys.end());
  // Exact sizes first: a vector that doubles while the cells still hold
  // their copies would need up to twice the set at once.
  size_t total = 0;
  for (uint64_t k : keys) total += cells_.at(k).time.size();
  set.reserve(keys.size(), total);
  for (uint64_t k : keys) {
    Cell& c = cells_.at(k);
    const std::array<uint16_t, 3> key{static_cast<uint16_t>(k), static_cast<uint16_t>(k >> 16),
                                      static_cast<uint16_t>(k >> 32)};
    set.add_sequence(key, c.features.data(), c.time.data(), c.frame.data(), c.target.data(),
                     static_cast<int64_t>(c.time.size()));
    c = Cell{};  // free as we go: peak memory is the set plus one cell
  }
  cells_.clear();
  return set;
}

// ------------------------------------------------------------- recording

ObservationSet record_observations(const std::string& root, const std::vector<std::string>& days,
                                   const mapping::Detector& detector,
                                   const std::vector<mapping::GroundTruthMap>& ground_truth,
                                   const RecordObservationsConfig& config) {
  if (ground_truth.size() != days.size())
    throw std::invalid_argument("record_observations: " + std::to_string(days.size()) + " days but " +
                                std::to_string(ground_truth.size()) + " ground truths");
  std::vector<const mapping::GroundTruthMap*> gts;
  for (const auto& gt : ground_truth) gts.push_back(&gt);
  ObservationRecorder recorder(config.recorder, gts);
  spdlog::info("recording observations of {} days: every object cell, {:.3f} of the background cells", days.size(),
               recorder.background_fraction());

  mapping::SemanticMapConfig map_config = config.map;
  map_config.fusion = mapping::FusionType::kBayes;
  mapping::SemanticMap map(map_config, nullptr);
  size_t day_index = 0;
  std::unique_ptr<ProgressBar> bar;
  mapping::MapRunCallbacks callbacks;
  callbacks.day_start = [&](const mapping::DayInfo& day) {
    bar = std::make_unique<ProgressBar>("recording day " + day.name, static_cast<int64_t>(day.scans),
                                        config.progress ? stderr : nullptr);
  };
  callbacks.scan = [&](const mapping::ScanRecord& r) {
    recorder.add(r.observations, ground_truth[day_index]);
    bar->update(static_cast<int64_t>(r.index + 1),
                std::to_string(recorder.observations_kept()) + " observations kept");
  };
  callbacks.day_end = [&](const mapping::DayInfo&) {
    bar->finish(std::to_string(recorder.observations_kept()) + " observations kept");
    ++day_index;
  };
  mapping::map_days(root, days, detector, map, config.run, callbacks);
  spdlog::info("{} scans, {} cell observations, {} kept", recorder.scans(), recorder.observations_seen(),
               recorder.observations_kept());
  return recorder.finish();
}

// ------------------------------------------------------------- cache

void save_observations(const std::string& path, const ObservationSet& set, const std::string& inputs) {
  const int64_t S = static_cast<int64_t>(set.size()), N = set.observations();
  if (static_cast<int64_t>(set.offsets.size()) != S + 1 ||
      static_cast<int64_t>(set.features.size()) != N * set.feature_dim ||
      static_cast<int64_t>(set.time.size()) != N || static_cast<int64_t>(set.frame.size()) != N ||
      static_cast<int64_t>(set.target.size()) != N)
    throw std::invalid_argument("save_observations: inconsistent set");
  core::rethrow_as<data::DataError>([&] {
    core::write_file(path, [&](const Hdf5File& f) {
      core::write_attr_fixed_string(f, "/", "format", kFormat);
      core::write_attr_i64(f, "/", "version", kObservationsFormatVersion);
      core::write_attr_i64(f, "/", "feature_dim", set.feature_dim);
      core::write_attr_fixed_string(f, "/", "inputs", inputs);
      core::write_attr_u64(f, "/", "checksum", set_checksum(set));
      const auto s = static_cast<hsize_t>(S), n = static_cast<hsize_t>(N);
      core::write_dataset(f, "/offsets", {s + 1}, set.offsets.data());
      core::write_dataset(f, "/keys", {s, 3}, reinterpret_cast<const uint16_t*>(set.keys.data()));
      core::write_dataset(f, "/features", {n, static_cast<hsize_t>(set.feature_dim)}, set.features.data());
      core::write_dataset(f, "/time", {n}, set.time.data());
      core::write_dataset(f, "/frame", {n}, set.frame.data());
      core::write_dataset(f, "/target", {n}, set.target.data());
    });
  });
}

std::string read_observations_inputs(const std::string& path) {
  core::QuietHdf5 quiet;
  return core::rethrow_as<data::DataError>([&] { return core::read_attr_string(open_cache(path), "/", "inputs"); });
}

std::optional<ObservationSet> load_observations(const std::string& path, const std::string& expected_inputs) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  core::QuietHdf5 quiet;
  return core::rethrow_as<data::DataError>([&]() -> std::optional<ObservationSet> {
    const Hdf5File f = open_cache(path);
    if (core::read_attr_string(f, "/", "inputs") != expected_inputs) return std::nullopt;
    ObservationSet set;
    set.feature_dim = core::read_attr_int(f, "/", "feature_dim");
    if (set.feature_dim <= 0) f.fail("feature_dim " + std::to_string(set.feature_dim));
    const uint64_t checksum = core::read_attr_u64(f, "/", "checksum");

    // The sequence count from /offsets' own shape; everything else must agree.
    const hsize_t noff = core::dataset_length(f, "/offsets");
    if (noff < 1) f.fail("dataset /offsets is empty");
    read_vector(f, "/offsets", {noff}, set.offsets);
    const hsize_t S = noff - 1;
    if (set.offsets[0] != 0) f.fail("offsets do not start at 0");
    for (hsize_t s = 0; s < S; ++s)
      if (set.offsets[s + 1] < set.offsets[s]) f.fail("offsets decrease at sequence " + std::to_string(s));
    const auto N = static_cast<hsize_t>(set.offsets.back()), D = static_cast<hsize_t>(set.feature_dim);
    std::vector<uint16_t> keys;
    read_vector(f, "/keys", {S, 3}, keys);
    set.keys.resize(S);
    for (hsize_t s = 0; s < S; ++s) set.keys[s] = {keys[3 * s], keys[3 * s + 1], keys[3 * s + 2]};
    read_vector(f, "/features", {N, D}, set.features);
    read_vector(f, "/time", {N}, set.time);
    read_vector(f, "/frame", {N}, set.frame);
    read_vector(f, "/target", {N}, set.target);
    if (set_checksum(set) != checksum) f.fail("checksum mismatch (corrupt file)");
    for (int32_t t : set.target)
      if (t != kIgnoreLabel && (t < 0 || t >= kNumClasses)) f.fail("target " + std::to_string(t) + " is not a class");
    return set;
  });
}

}  // namespace roctomap
