// roctomap view as a job (pipeline/view_job): a saved map gives its occupied
// cells (all with all_cells), an infer folder one page day per day map, and
// inputs that are neither are refused with their name.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/temp_dir_test.hpp"
#include "mapping/map_export.hpp"
#include "mapping/semantic_map.hpp"
#include "pipeline/view_job.hpp"

namespace roctomap::pipeline {
namespace {

class ViewJobTest : public testing::TempDirTest {
 protected:
  // The page's description of its panels.
  nlohmann::json meta(const std::string& page) const {
    std::ifstream in(page);
    const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string open = "id=\"roctomap-meta\">";
    const size_t a = html.find(open) + open.size();
    return nlohmann::json::parse(html.substr(a, html.find("</script>", a) - a));
  }
};

TEST_F(ViewJobTest, SavedMapShowsItsOccupiedCells) {
  mapping::SemanticMapConfig config;
  config.fusion = mapping::FusionType::kBayes;
  config.occupancy.retention_s = 0;
  mapping::SemanticMap map(config, nullptr);
  // A wall at 6 m seen once, then three times through from 9 m: the first cells are freed.
  for (int s = 0; s < 4; ++s) {
    data::Scan scan;
    for (int i = 0; i < 20; ++i) scan.xyz.insert(scan.xyz.end(), {s == 0 ? 6.0f : 9.0f, -2.0f + 0.2f * i, 0.3f});
    mapping::ScanDetection d;
    d.cluster_of.assign(20, -1);
    d.ground.assign(20, 0);
    d.features = nn::Tensor::zeros(nn::Shape{1, 256});
    d.probs = nn::Tensor::full(nn::Shape{1, 4}, 0.25f);
    map.integrate(scan, data::Pose::Identity(), d, s, s);
  }
  map.save(path("map.h5"));
  size_t occupied = 0;
  for (const mapping::CellView& c : map.cells()) occupied += c.occupancy > 0.5f;
  ASSERT_GT(occupied, 0u);
  ASSERT_LT(occupied, map.num_cells());

  ViewJob job{path("map.h5"), path("out/page.html"), "", "", "", false};
  EXPECT_EQ(run_view(job).cells, occupied);
  EXPECT_EQ(meta(job.out)["panels"][0]["days"][0]["cells"], occupied);
  job.all_cells = true;
  EXPECT_EQ(run_view(job).cells, map.num_cells());
}

TEST_F(ViewJobTest, InferFolderGivesOneDayPerDayMap) {
  for (const char* day : {"03", "01"}) {
    std::filesystem::create_directories(dir_ / "run" / "days" / day);
    mapping::CellView c;
    c.key = octomap::OcTreeKey(32768, 32768, 32768);
    c.centre = Eigen::Vector3d(0.2, 0.2, 0.2);
    c.probs = {1, 0, 0, 0};
    std::vector<mapping::CellView> cells(day[1] == '1' ? 1 : 2, c);
    if (cells.size() == 2) cells[1].key[0] += 1, cells[1].centre.x() += 0.4;
    mapping::write_cells_ply((dir_ / "run" / "days" / day / "cells.ply").string(), cells, 0.4);
  }
  const ViewJob job{path("run"), path("page.html"), "", "", "", false};
  const ViewSummary s = run_view(job);
  EXPECT_EQ(s.days, 2u);
  EXPECT_EQ(s.cells, 3u);
  const nlohmann::json m = meta(job.out);
  ASSERT_EQ(m["panels"][0]["days"].size(), 2u);
  EXPECT_EQ(m["panels"][0]["days"][0]["name"], "01");
  EXPECT_EQ(m["panels"][0]["days"][1]["cells"], 2);
  EXPECT_EQ(m["panels"][0]["title"], "run");
  EXPECT_EQ(run_view({path("run"), path("page3.html"), "", "3", "", false}).cells, 2u);  // --days 3
  EXPECT_THROW(run_view({path("run"), path("page4.html"), "", "04", "", false}), std::invalid_argument);
}

TEST_F(ViewJobTest, RefusesWhatIsNeitherAMapNorAnInferFolder) {
  std::filesystem::create_directories(dir_ / "empty");
  for (const std::string& input : {path("missing"), path("empty")}) {
    try {
      run_view({input, path("page.html"), "", "", "", false});
      FAIL() << input;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(input), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(std::filesystem::exists(path("page.html")));
}

}  // namespace
}  // namespace roctomap::pipeline
