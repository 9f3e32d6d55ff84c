// The fusion training data: recording the observation sequences of the map's
// cells with each day's ground-truth targets, and their HDF5 cache.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <vector>

#include "common/temp_dir_test.hpp"
#include "data/types.hpp"
#include "data/semantickitti.hpp"
#include "nn/weights_io.hpp"
#include "sim/simulate.hpp"
#include "train/observations.hpp"
#include "common/sim_testing.hpp"

using namespace roctomap;
using roctomap::mapping::GroundTruthCell;
using roctomap::mapping::GroundTruthMap;
using roctomap::mapping::ScanObservations;

namespace {

constexpr double kDay = 86400.0;

GroundTruthCell cell(uint16_t x, int32_t label) { return GroundTruthCell{{x, 7, 9}, label, 10}; }

// One scan observing cells x = xs, feature value = base + x (every column).
ScanObservations scan(const std::vector<uint16_t>& xs, double time, int64_t frame, int64_t dim = 4, float base = 0) {
  ScanObservations o;
  std::vector<float> f;
  for (uint16_t x : xs) {
    o.keys.emplace_back(x, 7, 9);
    for (int64_t d = 0; d < dim; ++d) f.push_back(base + x + 0.01f * d);
  }
  o.features = roctomap::nn::Tensor::from(f, roctomap::nn::Shape{static_cast<int64_t>(xs.size()), dim});
  o.time = time;
  o.frame = frame;
  return o;
}

int find_sequence(const ObservationSet& set, uint16_t x) {
  for (size_t s = 0; s < set.size(); ++s)
    if (set.keys[s][0] == x && set.keys[s][1] == 7 && set.keys[s][2] == 9) return static_cast<int>(s);
  return -1;
}

ObservationSet small_set() {
  ObservationSet set;
  set.feature_dim = 3;
  for (uint16_t s = 0; s < 5; ++s) {
    std::vector<float> f;
    std::vector<double> t;
    std::vector<int64_t> fr;
    std::vector<int32_t> y;
    for (int i = 0; i <= s; ++i) {
      for (int d = 0; d < 3; ++d) f.push_back(s * 10.0f + i + 0.5f * d);
      t.push_back(1000.0 * s + i);
      fr.push_back(10 * s + i);
      y.push_back(i == 1 ? kIgnoreLabel : (s + i) % kNumClasses);
    }
    set.add_sequence({s, static_cast<uint16_t>(s + 1), 3}, f.data(), t.data(), fr.data(), y.data(), s + 1);
  }
  return set;
}

}  // namespace

TEST(ObservationRecorder, KeepsACellThatIsAnObjectOnAnyDayFromTheFirstDayOn) {
  // Cell 1 is background on day 1 and a car on day 2; cell 2 is unknown on
  // day 1 (not in the ground truth) and a pedestrian on day 2.
  GroundTruthMap d1, d2;
  d1.add(cell(1, kBackground));
  d2.add(cell(1, kCar));
  d2.add(cell(2, kPedestrian));
  ObservationRecorderConfig cfg;
  cfg.background_fraction = 0;  // objects only
  ObservationRecorder rec(cfg, {&d1, &d2});
  rec.add(scan({1, 2, 3}, 9 * 3600.0, 0), d1);
  rec.add(scan({1, 2}, 9 * 3600.0 + 1, 1), d1);
  rec.add(scan({1, 2, 3}, kDay + 9 * 3600.0, 2), d2);
  const ObservationSet set = rec.finish();
  ASSERT_EQ(set.size(), 2u) << "cell 3 is never an object and no background is kept";
  const int s1 = find_sequence(set, 1), s2 = find_sequence(set, 2);
  ASSERT_GE(s1, 0);
  ASSERT_GE(s2, 0);
  ASSERT_EQ(set.length(s1), 3);
  const int64_t b1 = set.offsets[s1];
  EXPECT_EQ(set.target[b1 + 0], kBackground);
  EXPECT_EQ(set.target[b1 + 1], kBackground);
  EXPECT_EQ(set.target[b1 + 2], kCar);
  EXPECT_EQ(set.frame[b1 + 2], 2);
  EXPECT_DOUBLE_EQ(set.time[b1 + 1], 9 * 3600.0 + 1);
  EXPECT_FLOAT_EQ(set.feature(b1)[0], 1.0f);
  EXPECT_FLOAT_EQ(set.feature(b1)[3], 1.03f);
  const int64_t b2 = set.offsets[s2];
  EXPECT_EQ(set.target[b2 + 0], kIgnoreLabel) << "no ground-truth cell on day 1: do not care";
  EXPECT_EQ(set.target[b2 + 2], kPedestrian);

  const ObservationStats st = observation_stats(set);
  EXPECT_EQ(st.sequences, 2);
  EXPECT_EQ(st.observations, 6);
  EXPECT_EQ(st.object_sequences, 2);
  EXPECT_EQ(st.targets[kBackground], 2);
  EXPECT_EQ(st.targets[kCar], 1);
  EXPECT_EQ(st.targets[kPedestrian], 1);
  EXPECT_EQ(st.ignored, 2);
  EXPECT_EQ(st.max_length, 3);
}

TEST(ObservationRecorder, KeepsASeededKeyHashedFractionOfBackground) {
  GroundTruthMap gt;
  std::vector<uint16_t> xs;
  for (uint16_t x = 0; x < 2000; ++x) {
    gt.add(cell(x, x < 100 ? kCar : kBackground));
    xs.push_back(x);
  }
  auto record = [&](const ObservationRecorderConfig& cfg) {
    ObservationRecorder rec(cfg, {&gt});
    rec.add(scan(xs, 100, 0), gt);
    rec.add(scan(xs, 101, 1), gt);
    return rec.finish();
  };
  // Default: about background_per_object (0.5) background cells per object cell.
  const ObservationSet def = record({});
  const ObservationStats st = observation_stats(def);
  EXPECT_EQ(st.object_sequences, 100);
  const int64_t bg = st.sequences - st.object_sequences;
  EXPECT_GT(bg, 30);
  EXPECT_LT(bg, 75);
  EXPECT_LT(bg, st.object_sequences) << "background is a minority of the sequences";
  for (size_t s = 0; s < def.size(); ++s) EXPECT_EQ(def.length(s), 2) << "a kept cell keeps all its observations";

  ObservationRecorderConfig a;
  a.background_fraction = 0.3;
  const ObservationSet s1 = record(a), s1b = record(a);
  EXPECT_EQ(s1.keys, s1b.keys) << "same seed, same cells";
  const int64_t kept = static_cast<int64_t>(s1.size()) - 100;
  EXPECT_NEAR(static_cast<double>(kept) / 1900, 0.3, 0.04);
  a.seed = 2;
  EXPECT_NE(record(a).keys, s1.keys) << "another seed, other cells";
}

TEST(ObservationRecorder, CapsObservationsPerCellPerDayAndDropsSequencesWithoutTargets) {
  GroundTruthMap d1;
  d1.add(cell(1, kCar));
  d1.add(cell(2, kIgnoreLabel));
  ObservationRecorderConfig cfg;
  cfg.max_per_day = 3;
  cfg.background_fraction = 1;
  ObservationRecorder rec(cfg, {&d1});
  for (int i = 0; i < 10; ++i) rec.add(scan({1, 2, 5}, 9 * 3600.0 + i, i), d1);
  for (int i = 0; i < 10; ++i) rec.add(scan({1}, kDay + 9 * 3600.0 + i, 10 + i), d1);
  const ObservationSet set = rec.finish();
  ASSERT_EQ(set.size(), 1u) << "cell 2 is do-not-care throughout, cell 5 has no ground truth";
  ASSERT_EQ(set.length(0), 6) << "three per day";
  const std::vector<int64_t> frames(set.frame.begin(), set.frame.end());
  EXPECT_EQ(frames, (std::vector<int64_t>{0, 1, 2, 10, 11, 12})) << "the first ones of each day";
  EXPECT_EQ(rec.observations_seen(), 40);
}

TEST(ObservationRecorder, RefusesFeatureRowsThatDoNotMatchTheKeys) {
  GroundTruthMap gt;
  ObservationRecorder rec;
  ScanObservations o = scan({1, 2}, 0, 0);
  o.keys.pop_back();
  EXPECT_THROW(rec.add(o, gt), std::invalid_argument);
}

TEST(ObservationSplit, SplitsByCellDeterministically) {
  ObservationSet set;
  set.feature_dim = 1;
  for (uint16_t s = 0; s < 400; ++s) {
    const float f = s;
    const double t = 0;
    const int64_t fr = 0;
    const int32_t y = 0;
    set.add_sequence({s, 0, 0}, &f, &t, &fr, &y, 1);
  }
  const auto [train, val] = split_observations(set, 0.25, 3);
  EXPECT_EQ(train.size() + val.size(), 400u);
  EXPECT_NEAR(static_cast<double>(val.size()) / 400, 0.25, 0.07);
  std::set<std::array<uint16_t, 3>> a(train.keys.begin(), train.keys.end());
  for (const auto& k : val.keys) EXPECT_FALSE(a.count(k));
  EXPECT_EQ(split_observations(set, 0.25, 3).second.keys, val.keys);
  // Each sequence's data goes with it.
  for (size_t s = 0; s < val.size(); ++s) EXPECT_FLOAT_EQ(val.features[s], val.keys[s][0]);
}

// The consuming split (training side compacted in place) gives exactly the
// copying split's two sets, on sequences of unequal lengths.
TEST(ObservationSplit, InPlaceSplitEqualsTheCopyingSplit) {
  ObservationSet set;
  set.feature_dim = 3;
  for (uint16_t s = 0; s < 300; ++s) {
    const int64_t n = 1 + s % 7;
    std::vector<float> f(static_cast<size_t>(n * 3));
    std::vector<double> t(n);
    std::vector<int64_t> fr(n);
    std::vector<int32_t> y(n);
    for (int64_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) f[i * 3 + k] = 1000.0f * s + 10.0f * i + k;
      t[i] = s + 0.01 * i;
      fr[i] = 100 * s + i;
      y[i] = (s + i) % 4;
    }
    set.add_sequence({s, static_cast<uint16_t>(s * 3), 1}, f.data(), t.data(), fr.data(), y.data(), n);
  }
  const auto [train, val] = split_observations(set, 0.3, 5);
  ASSERT_GT(val.size(), 0u);
  ASSERT_GT(train.size(), 0u);
  ObservationSet copy = set;
  const auto [train2, val2] = split_observations(std::move(copy), 0.3, 5);
  auto same = [](const ObservationSet& a, const ObservationSet& b) {
    EXPECT_EQ(a.feature_dim, b.feature_dim);
    EXPECT_EQ(a.offsets, b.offsets);
    EXPECT_EQ(a.keys, b.keys);
    EXPECT_EQ(a.features, b.features);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.target, b.target);
  };
  same(train2, train);
  same(val2, val);
}

class ObservationCache : public roctomap::testing::TempDirTest {};

TEST_F(ObservationCache, RoundTripsExactlyAndReportsTheInputs) {
  const ObservationSet set = small_set();
  const std::string path = this->path("obs.h5");
  save_observations(path, set, "detector=abc days=01-07");
  EXPECT_EQ(read_observations_inputs(path), "detector=abc days=01-07");
  const std::optional<ObservationSet> back = load_observations(path, "detector=abc days=01-07");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->feature_dim, set.feature_dim);
  EXPECT_EQ(back->offsets, set.offsets);
  EXPECT_EQ(back->keys, set.keys);
  EXPECT_EQ(back->features, set.features);
  EXPECT_EQ(back->time, set.time);
  EXPECT_EQ(back->frame, set.frame);
  EXPECT_EQ(back->target, set.target);
  // Other inputs (another detector): not used, the caller records again.
  EXPECT_FALSE(load_observations(path, "detector=def days=01-07").has_value());
  EXPECT_FALSE(load_observations(this->path("absent.h5"), "x").has_value());
  // An empty set round-trips too.
  ObservationSet empty;
  save_observations(path, empty, "");
  const auto e = load_observations(path, "");
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->size(), 0u);
}

TEST_F(ObservationCache, TruncatedOrForeignFilesAreDataErrorsNamingTheFile) {
  const std::string path = this->path("obs.h5");
  save_observations(path, small_set(), "in");
  const auto size = std::filesystem::file_size(path);
  auto expect_data_error = [](const std::string& p, const std::string& why) {
    try {
      load_observations(p, "in");
      ADD_FAILURE() << why << ": no error";
    } catch (const data::DataError& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << why << ": " << e.what();
    }
  };
  for (const auto keep : {size / 2, size - 40, uintmax_t{100}}) {
    const std::string cut = this->path("cut_" + std::to_string(keep) + ".h5");
    std::filesystem::copy_file(path, cut);
    std::filesystem::resize_file(cut, keep);
    expect_data_error(cut, "truncated to " + std::to_string(keep));
  }
  const std::string text = this->path("text.h5");
  std::ofstream(text) << "not hdf5 at all\n";
  expect_data_error(text, "text file");
  // An HDF5 file of another kind: a weight file.
  roctomap::nn::ParamStore store;
  store.add("w", roctomap::nn::Shape{2});
  roctomap::nn::WeightsMeta meta;
  meta.architecture = "x";
  const std::string weights = this->path("weights.h5");
  roctomap::nn::save_weights(weights, store, meta);
  expect_data_error(weights, "weight file");
  EXPECT_THROW(read_observations_inputs(weights), data::DataError);
}

TEST_F(ObservationCache, DetectsCorruptedData) {
  // Flip one byte in the middle of the features: the checksum catches it.
  const ObservationSet set = small_set();
  const std::string path = this->path("obs.h5");
  save_observations(path, set, "in");
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // The features are float32 values s * 10 + i + 0.5 d; 31.5 is s = 3, i = 1, d = 1.
  const float needle = 31.5f;
  const std::string pat(reinterpret_cast<const char*>(&needle), 4);
  const size_t at = bytes.find(pat);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 3] ^= 0x01;
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  EXPECT_THROW(load_observations(path, "in"), data::DataError);
}

class RecordObservations : public roctomap::testing::TempDirTest {};

TEST_F(RecordObservations, MapsTheDaysAndLabelsEveryObservationWithItsDaysGroundTruth) {
  // Two simulated days through an (untrained) detector and a Bayes map.
  roctomap::testing::simulate_tiny_lot(path("sim"), 2, 3, 256);
  const std::vector<std::string> days{"01", "02"};
  std::vector<GroundTruthMap> gts;
  for (const auto& d : days)
    gts.push_back(mapping::build_ground_truth(
        data::SemanticKittiSequence::open(path("sim"), d, data::default_semantickitti_class_map()), {}));
  const mapping::Detector detector;
  RecordObservationsConfig cfg;
  cfg.progress = false;
  const ObservationSet set = record_observations(path("sim"), days, detector, gts, cfg);
  ASSERT_GT(set.size(), 0u);
  EXPECT_EQ(set.feature_dim, 256);
  const ObservationStats st = observation_stats(set);
  EXPECT_GT(st.object_sequences, 0);
  EXPECT_GT(st.targets[kCar], 0);
  EXPECT_LT(st.sequences - st.object_sequences, st.object_sequences) << "background is the minority";
  for (size_t s = 0; s < set.size(); ++s) {
    for (int64_t i = set.offsets[s]; i < set.offsets[s + 1]; ++i) {
      if (i > set.offsets[s]) {
        ASSERT_GT(set.frame[i], set.frame[i - 1]) << "time order";
      }
      const size_t day = set.time[i] >= 86400.0 ? 1 : 0;
      int32_t want = gts[day].label_at(set.keys[s].data());
      if (want == GroundTruthMap::kNoCell) want = kIgnoreLabel;
      ASSERT_EQ(set.target[i], want) << "sequence " << s << " observation " << i;
    }
  }
}
