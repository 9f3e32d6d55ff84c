// The jobs' shared pieces: the one ground-truth lookup (its order and the
// source it names) and the observation cache's key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/temp_dir_test.hpp"
#include "core/hash.hpp"
#include "data/types.hpp"
#include "mapping/detector.hpp"
#include "pipeline/ground_truth_job.hpp"
#include "pipeline/train_fusion_job.hpp"
#include "sim/simulate.hpp"
#include "common/sim_testing.hpp"

namespace roctomap {
namespace {

namespace fs = std::filesystem;
using pipeline::GroundTruthSource;

class GroundTruthLookup : public roctomap::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    roctomap::testing::simulate_tiny_lot(path("sim"), 2, 2, 128);
  }
  // A one-cell map, unlike anything built from the scans.
  static mapping::GroundTruthMap one_cell() {
    mapping::GroundTruthMap m(0.4);
    m.add({{32768, 32768, 32768}, kCar, 3});
    return m;
  }
};

TEST_F(GroundTruthLookup, FirstFoundOfTheGivenFolderTheDatasetCacheAndTheLabelledScans) {
  GroundTruthSource s;
  s.data_root = path("sim");
  // Nothing saved: built from the labelled scans.
  const pipeline::DayGroundTruth built = pipeline::day_ground_truth(s, "01", 0.4);
  EXPECT_EQ(built.source, "labelled scans of " + (fs::path(path("sim")) / "sequences" / "01").string());
  ASSERT_GT(built.map.cells().size(), 1u);

  // The dataset's cache comes before the scans.
  fs::create_directories(path("sim/groundtruth"));
  const std::string cached = path("sim/groundtruth/01.ply");
  mapping::save_ground_truth(cached, built.map);
  const pipeline::DayGroundTruth from_cache = pipeline::day_ground_truth(s, "01", 0.4);
  EXPECT_EQ(from_cache.source, cached + " (" + core::file_fingerprint(cached) + ")");
  EXPECT_EQ(from_cache.map.cells().size(), built.map.cells().size());

  // The given folder comes first; a day it lacks falls through to the cache.
  fs::create_directories(path("gt"));
  mapping::save_ground_truth(path("gt/01.ply"), one_cell());
  s.dir = path("gt");
  EXPECT_EQ(pipeline::day_ground_truth(s, "01", 0.4).map.cells().size(), 1u);
  EXPECT_EQ(pipeline::day_ground_truth(s, "02", 0.4).source.rfind("labelled scans of ", 0), 0u);

  // Without a dataset, a day the folder lacks is an error naming the file.
  s.data_root.clear();
  try {
    pipeline::day_ground_truth(s, "02", 0.4);
    FAIL() << "no ground truth of day 02";
  } catch (const data::DataError& e) {
    EXPECT_EQ(e.path(), path("gt/02.ply"));
  }
}

TEST_F(GroundTruthLookup, TheObservationCacheKeyIsTheCommandsTextForm) {
  const std::string detector = path("detector.h5");
  std::ofstream(detector) << "weights";
  pipeline::TrainFusionJob job;
  job.data_root = path("sim");
  job.detector = detector;
  job.scan_stride = 2;
  job.recorder.background_fraction = 0.25;
  job.recorder.seed = 7;
  const std::string key = pipeline::observation_cache_key(job, 0.4, {"01", "02"}, {"A (1)", "labelled scans of B"});
  // The detector's input cap and its clustering are part of what the
  // observations were recorded with.
  EXPECT_EQ(key, "detector " + fs::absolute(detector).string() + " fnv64 " + core::file_fingerprint(detector) +
                     " max_points_per_cluster " +
                     std::to_string(mapping::DetectorConfig{}.max_points_per_cluster) + " band_merge 1\ndata " +
                     fs::absolute(path("sim")).string() +
                     "\nresolution 0.4 scan_stride 2\n"
                     "recorder background_fraction 0.25 background_per_object 0.5 max_per_day 0 seed 7\n"
                     "day 01 ground truth A (1)\nday 02 ground truth labelled scans of B\n");
}

}  // namespace
}  // namespace roctomap
