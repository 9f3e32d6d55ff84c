// 16-bit cell states (mapping/state_precision.hpp) through the whole map: a
// simulated day mapped with fp16 and bf16 states predicts what the fp32 map
// predicts, within a tolerance; 16-bit maps save and load bit-exactly in 16
// bits (and their files are smaller); an old fp32 file (format version 1, the
// format before the precision was recorded) still loads; a bad precision in a
// file is refused naming the file.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/sim_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "core/half.hpp"
#include "data/types.hpp"
#include "mapping/detector.hpp"
#include "mapping/mapping_run.hpp"
#include "mapping/semantic_map_cells.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"

namespace roctomap::mapping {
namespace {

struct Models {
  nn::ParamStore store;
  nn::FusionLstm lstm{store};
  Detector detector{DetectorConfig{}, 3};
  Models() {
    nn::Rng rng(5);
    lstm.init(rng);
  }
};

// One simulated day of 4 coarse scans, mapped once in each precision and
// shared by the tests of this file.
class MapPrecision : public testing::TempDirTest {
 protected:
  static void SetUpTestSuite() {
    sim_dir_ = new std::string((std::filesystem::temp_directory_path() /
                                ("roctomap_MapPrecision_" + std::to_string(::getpid()))).string());
    roctomap::testing::simulate_tiny_lot(*sim_dir_, 1, 4, 128);
    models_ = new Models;
    for (const StatePrecision p : {StatePrecision::kF32, StatePrecision::kF16, StatePrecision::kBF16})
      maps_[static_cast<int>(p)] = map_day(p).release();
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*sim_dir_);
    for (SemanticMap*& m : maps_) delete m, m = nullptr;
    delete sim_dir_;
    delete models_;
  }
  static const SemanticMap& mapped(StatePrecision p) { return *maps_[static_cast<int>(p)]; }
  static std::unique_ptr<SemanticMap> map_day(StatePrecision p, FusionType fusion = FusionType::kNap) {
    SemanticMapConfig config;
    config.fusion = fusion;
    config.state_precision = p;
    auto map = std::make_unique<SemanticMap>(config, &models_->lstm);
    map_days(*sim_dir_, {"01"}, models_->detector, *map, MapRunConfig{}, {});
    return map;
  }
  static std::string* sim_dir_;
  static Models* models_;
  static SemanticMap* maps_[3];  // by StatePrecision
};
std::string* MapPrecision::sim_dir_ = nullptr;
Models* MapPrecision::models_ = nullptr;
SemanticMap* MapPrecision::maps_[3] = {};

void expect_same_map(const SemanticMap& a, const SemanticMap& b) {
  const auto ca = a.cells(), cb = b.cells();
  ASSERT_EQ(ca.size(), cb.size());
  for (size_t i = 0; i < ca.size(); ++i) {
    ASSERT_EQ(ca[i].key, cb[i].key);
    ASSERT_EQ(ca[i].probs, cb[i].probs);
    ASSERT_EQ(ca[i].last_time, cb[i].last_time);
    ASSERT_EQ(ca[i].last_frame, cb[i].last_frame);
    ASSERT_EQ(ca[i].observations, cb[i].observations);
    std::vector<float> ha, sa, hb, sb;
    ASSERT_EQ(a.cell_state(ca[i].key, &ha, &sa), b.cell_state(cb[i].key, &hb, &sb));
    ASSERT_EQ(ha, hb);
    ASSERT_EQ(sa, sb);
  }
}

// Rewrites a root attribute of an HDF5 file (int64 or string).
void set_root_attr(const std::string& file, const char* name, const int64_t* i, const char* s) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0) << file;
  if (H5Aexists(f, name) > 0) H5Adelete(f, name);
  if (i || s) {
    const hid_t space = H5Screate(H5S_SCALAR);
    hid_t type = H5T_STD_I64LE;
    if (s) {
      type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, H5T_VARIABLE);
      H5Tset_cset(type, H5T_CSET_UTF8);
    }
    const hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (s) H5Awrite(a, type, &s);
    else H5Awrite(a, H5T_NATIVE_INT64, i);
    H5Aclose(a);
    if (s) H5Tclose(type);
    H5Sclose(space);
  }
  H5Fclose(f);
}

// The element size and class of /cells/state.
std::pair<size_t, H5T_class_t> state_type(const std::string& file) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, "/cells/state", H5P_DEFAULT);
  const hid_t t = H5Dget_type(d);
  const std::pair<size_t, H5T_class_t> r{H5Tget_size(t), H5Tget_class(t)};
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
  return r;
}

TEST_F(MapPrecision, SixteenBitStatesPredictLikeFp32OnASimulatedDay) {
  const SemanticMap* ref = &mapped(StatePrecision::kF32);
  const auto ref_cells = ref->cells();
  ASSERT_GT(ref_cells.size(), 200u);
  EXPECT_EQ(ref->payload_bytes_per_cell(), 2096u);
  for (const StatePrecision p : {StatePrecision::kF16, StatePrecision::kBF16}) {
    SCOPED_TRACE(state_precision_name(p));
    const SemanticMap* map = &mapped(p);
    EXPECT_EQ(map->config().state_precision, p);
    EXPECT_EQ(map->payload_bytes_per_cell(), 1072u);
    EXPECT_LE(map->payload_bytes_per_cell(), 1100u);
    const auto cells = map->cells();
    ASSERT_EQ(cells.size(), ref_cells.size());
    float worst_prob = 0, worst_state = 0;
    size_t same_label = 0;
    for (size_t i = 0; i < cells.size(); ++i) {
      ASSERT_EQ(cells[i].key, ref_cells[i].key);
      ASSERT_EQ(cells[i].observations, ref_cells[i].observations);
      for (int k = 0; k < 4; ++k) worst_prob = std::max(worst_prob, std::abs(cells[i].probs[k] - ref_cells[i].probs[k]));
      same_label += cells[i].label == ref_cells[i].label;
      std::vector<float> h, c, rh, rc;
      ASSERT_TRUE(map->cell_state(cells[i].key, &h, &c));
      ASSERT_TRUE(ref->cell_state(cells[i].key, &rh, &rc));
      for (size_t j = 0; j < h.size(); ++j)
        worst_state = std::max({worst_state, std::abs(h[j] - rh[j]), std::abs(c[j] - rc[j])});
    }
    std::cout << state_precision_name(p) << ": " << cells.size() << " cells, largest probability difference "
              << worst_prob << ", largest state difference " << worst_state << ", same label "
              << 100.0 * same_label / cells.size() << " %\n";
    EXPECT_GT(worst_state, 0.0f);  // the states are rounded ...
    EXPECT_LT(worst_state, p == StatePrecision::kF16 ? 5e-3f : 5e-2f);
    EXPECT_LT(worst_prob, p == StatePrecision::kF16 ? 1e-3f : 1e-2f);  // ... and predict the same
    EXPECT_GE(same_label, cells.size() * 99 / 100);
  }
}

TEST_F(MapPrecision, SixteenBitMapsRoundTripBitExactInSixteenBits) {
  mapped(StatePrecision::kF32).save(path("fp32.h5"));
  EXPECT_EQ(state_type(path("fp32.h5")), std::make_pair(size_t{4}, H5T_FLOAT));
  for (const StatePrecision p : {StatePrecision::kF16, StatePrecision::kBF16}) {
    SCOPED_TRACE(state_precision_name(p));
    const SemanticMap* map = &mapped(p);
    const std::string file = path(state_precision_name(p) + ".h5");
    map->save(file);
    EXPECT_EQ(state_type(file), std::make_pair(size_t{2}, H5T_INTEGER));  // the bit patterns
    // The file shrinks by the 1 KiB of state per cell that fp32 adds.
    const auto bytes = std::filesystem::file_size(file), bytes32 = std::filesystem::file_size(path("fp32.h5"));
    EXPECT_LT(bytes + map->num_cells() * 1000, bytes32) << bytes << " vs " << bytes32;
    const auto loaded = SemanticMap::load(file, &models_->lstm);
    EXPECT_EQ(loaded->config().state_precision, p);
    expect_same_map(*map, *loaded);
    // Saved again, the states are the same bits.
    loaded->save(path("again.h5"));
    expect_same_map(*map, *SemanticMap::load(path("again.h5"), &models_->lstm));
  }
  // A bayes map keeps no state, whatever its precision.
  const auto bayes = map_day(StatePrecision::kBF16, FusionType::kBayes);
  bayes->save(path("bayes.h5"));
  expect_same_map(*bayes, *SemanticMap::load(path("bayes.h5"), nullptr));
}

// Format version 1 is version 2 without the state_precision attribute, with
// fp32 states: the fp32 writer's file, marked as version 1, is an old file.
TEST_F(MapPrecision, OldFp32FilesStillLoad) {
  const SemanticMap* map = &mapped(StatePrecision::kF32);
  const std::string file = path("v1.h5");
  map->save(file);
  const int64_t one = 1;
  set_root_attr(file, "format_version", &one, nullptr);
  set_root_attr(file, "state_precision", nullptr, nullptr);
  const auto loaded = SemanticMap::load(file, &models_->lstm);
  EXPECT_EQ(loaded->config().state_precision, StatePrecision::kF32);
  expect_same_map(*map, *loaded);
  double resolution = 0;
  EXPECT_EQ(read_map_cells(file, &resolution).size(), map->num_cells());
}

TEST_F(MapPrecision, RefusesABadPrecisionAndNonFiniteStates) {
  const SemanticMap* map = &mapped(StatePrecision::kF16);
  const std::string file = path("bad.h5");
  map->save(file);
  std::filesystem::copy_file(file, path("inf.h5"));
  set_root_attr(file, "state_precision", nullptr, "fp8");
  try {
    SemanticMap::load(file, &models_->lstm);
    ADD_FAILURE() << "loaded a map with state precision fp8";
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("state precision 'fp8'"), std::string::npos) << e.what();
  }
  // An fp16 inf in the first cell's state.
  {
    const hid_t f = H5Fopen(path("inf.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "/cells/state", H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    const hsize_t start[4] = {0, 1, 0, 5}, one[4] = {1, 1, 1, 1};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, one, nullptr);
    const hid_t mem = H5Screate(H5S_SCALAR);
    const uint16_t inf = 0x7c00;
    EXPECT_GE(H5Dwrite(d, H5T_NATIVE_UINT16, mem, space, H5P_DEFAULT, &inf), 0);
    H5Sclose(mem);
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
  }
  try {
    SemanticMap::load(path("inf.h5"), &models_->lstm);
    ADD_FAILURE() << "loaded a map with an infinite state";
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("the LSTM state of cell 0 is not finite"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace roctomap::mapping
