// The simulator's output is a valid SemanticKITTI-layout dataset: the reader
// of src/data opens every day, and the labels map to our classes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "data/class_map.hpp"
#include "data/semantickitti.hpp"
#include "sim/simulate.hpp"
#include "core/classes.hpp"
#include "common/sim_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap;

TEST(SimulatorOutput, ReadsBackThroughTheSemanticKittiReader) {
  const fs::path dir = fs::temp_directory_path() / ("roctomap_sim_reader_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  roctomap::testing::simulate_tiny_lot(dir.string(), 2, 5, 256);

  const std::vector<std::string> seqs = data::list_sequences(dir.string());
  ASSERT_EQ(seqs, (std::vector<std::string>{"01", "02"}));
  const data::ClassMap cm = data::default_semantickitti_class_map();
  std::vector<int64_t> per_class(kNumClasses, 0);
  for (const std::string& s : seqs) {
    const auto seq = data::SemanticKittiSequence::open(dir.string(), s, cm);
    ASSERT_EQ(seq.size(), 5u) << "sequence " << s;
    ASSERT_TRUE(seq.has_labels());
    double last_time = -1;
    for (size_t i = 0; i < seq.size(); ++i) {
      const data::Scan scan = seq.scan(i);
      ASSERT_GT(scan.size(), 1000u);
      ASSERT_EQ(scan.label.size(), scan.size());
      EXPECT_GT(seq.time(i), last_time);
      last_time = seq.time(i);
      for (int32_t l : scan.label)
        if (l >= 0) ++per_class[l];
    }
  }
  // A parking lot: mostly background, many car points.
  EXPECT_GT(per_class[kBackground], per_class[kCar]);
  EXPECT_GT(per_class[kCar], 0);
  fs::remove_all(dir);
}
