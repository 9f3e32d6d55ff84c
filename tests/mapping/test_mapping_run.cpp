// Mapping a run of days: the map does not depend on the thread count, fixed
// or chosen scan by scan (the thread governor), so choosing it changes only
// the time.
#include <gtest/gtest.h>
#include <omp.h>

#include <vector>

#include "common/sim_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "data/day_list.hpp"
#include "mapping/mapping_run.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"

namespace roctomap::mapping {
namespace {

class MappingRun : public testing::TempDirTest {};

struct RunResult {
  std::vector<CellView> cells;
  std::vector<std::vector<float>> states;
  std::vector<int> threads;  // OpenMP's count seen by each scan's callback
};

RunResult map_tiny_lot(const std::string& root, int threads, bool adaptive) {
  nn::ParamStore store;
  nn::FusionLstm lstm(store);
  nn::Rng rng(3);
  lstm.init(rng);
  const Detector detector(DetectorConfig{}, 7);
  SemanticMapConfig cfg;
  SemanticMap map(cfg, &lstm);
  MapRunConfig run;
  run.adaptive_threads = adaptive;
  RunResult r;
  MapRunCallbacks cb;
  cb.scan = [&](const ScanRecord&) { r.threads.push_back(omp_get_max_threads()); };
  omp_set_num_threads(threads);
  map_days(root, {"01", "02"}, detector, map, run, cb);
  EXPECT_EQ(omp_get_max_threads(), threads) << "the caller's thread count is restored";
  r.cells = map.cells();
  for (const CellView& c : r.cells) {
    std::vector<float> h, cs;
    EXPECT_TRUE(map.cell_state(c.key, &h, &cs));
    h.insert(h.end(), cs.begin(), cs.end());
    r.states.push_back(h);
  }
  return r;
}

TEST_F(MappingRun, SameMapForEveryThreadCountFixedOrChosen) {
  const std::string root = path("lot");
  roctomap::testing::simulate_tiny_lot(root, 2, 5, 256);
  const RunResult one = map_tiny_lot(root, 1, false);
  const RunResult two = map_tiny_lot(root, 2, false);
  const RunResult chosen = map_tiny_lot(root, 2, true);
  ASSERT_GT(one.cells.size(), 100u);
  for (const RunResult* r : {&two, &chosen}) {
    ASSERT_EQ(r->cells.size(), one.cells.size());
    for (size_t i = 0; i < one.cells.size(); ++i) {
      ASSERT_EQ(r->cells[i].key, one.cells[i].key);
      ASSERT_EQ(r->cells[i].probs, one.cells[i].probs) << "cell " << i;
      ASSERT_EQ(r->cells[i].observations, one.cells[i].observations);
      ASSERT_EQ(r->cells[i].occupancy, one.cells[i].occupancy);
      ASSERT_EQ(r->states[i], one.states[i]) << "cell " << i;
    }
  }
  // Fixed: every scan on the caller's count. Chosen: both counts were tried.
  for (int t : two.threads) EXPECT_EQ(t, 2);
  bool ran_one = false, ran_two = false;
  for (int t : chosen.threads) ran_one |= t == 1, ran_two |= t == 2;
  EXPECT_TRUE(ran_one && ran_two);
}

}  // namespace
}  // namespace roctomap::mapping
