// Map evaluation (Sec. IV-C): the three metrics on hand-made confusion
// matrices (worked out by hand below), the absent-class rule, cell matching
// with "do not care" and missing cells, the JSON and the Table I markdown.
#include <gtest/gtest.h>

#include <octomap/OcTree.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "common/temp_dir_test.hpp"
#include "mapping/map_eval.hpp"
#include "mapping/map_export.hpp"

using namespace roctomap;
using namespace roctomap::mapping;

namespace {

ConfusionMatrix matrix(const std::array<std::array<int64_t, 4>, 4>& n) {
  ConfusionMatrix m;
  m.n = n;
  return m;
}

CellView cell(uint16_t x, uint16_t y, uint16_t z, int label) {
  CellView c;
  c.key = octomap::OcTreeKey(x, y, z);
  c.label = label;
  c.probs[label] = 1.0f;
  return c;
}

GroundTruthCell gt_cell(uint16_t x, uint16_t y, uint16_t z, int label) { return {{x, y, z}, label, 1}; }

}  // namespace

TEST(MapScores, HandMadeMatrixWithAbsentClass) {
  // truth \ pred  bg  car ped cyc      nt
  //   bg          50   5   0   5       60
  //   car         10  30   0   0       40
  //   ped          2   0   8   0       10
  //   cyc          0   0   0   0        0  (absent: out of the means)
  const MapScores s = map_scores(matrix({{{50, 5, 0, 5}, {10, 30, 0, 0}, {2, 0, 8, 0}, {0, 0, 0, 0}}}));
  EXPECT_EQ(s.classes_present, 3);
  EXPECT_NEAR(s.overall_accuracy, 88.0 / 110.0, 1e-12);
  // recalls 50/60, 30/40, 8/10
  EXPECT_NEAR(s.mean_accuracy, (50.0 / 60 + 30.0 / 40 + 8.0 / 10) / 3, 1e-12);
  // IoU: bg 50 / (60 + 62 - 50), car 30 / (40 + 35 - 30), ped 8 / (10 + 8 - 8);
  // the 5 cells predicted as cyclist only lower background's recall and IoU.
  EXPECT_NEAR(s.per_class[kBackground].iou, 50.0 / 72, 1e-12);
  EXPECT_NEAR(s.per_class[kCar].iou, 30.0 / 45, 1e-12);
  EXPECT_NEAR(s.per_class[kPedestrian].iou, 0.8, 1e-12);
  EXPECT_NEAR(s.mean_iou, (50.0 / 72 + 30.0 / 45 + 0.8) / 3, 1e-12);
  EXPECT_EQ(s.per_class[kCyclist].support, 0);
  EXPECT_TRUE(std::isnan(s.per_class[kCyclist].accuracy));
  EXPECT_TRUE(std::isnan(s.per_class[kCyclist].iou));
  EXPECT_EQ(s.per_class[kCar].support, 40);
}

TEST(MapScores, AllFourClasses) {
  // Every class present: n_cl = 4.
  const MapScores s = map_scores(matrix({{{8, 2, 0, 0}, {0, 4, 0, 0}, {0, 0, 3, 1}, {0, 0, 1, 1}}}));
  EXPECT_EQ(s.classes_present, 4);
  EXPECT_NEAR(s.overall_accuracy, 16.0 / 20, 1e-12);
  EXPECT_NEAR(s.mean_accuracy, (0.8 + 1.0 + 0.75 + 0.5) / 4, 1e-12);
  // IoU: 8/10, 4/6, 3/5, 1/3
  EXPECT_NEAR(s.mean_iou, (0.8 + 4.0 / 6 + 0.6 + 1.0 / 3) / 4, 1e-12);
}

TEST(MapScores, PerfectAndAllWrong) {
  const MapScores perfect = map_scores(matrix({{{7, 0, 0, 0}, {0, 3, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 1}}}));
  EXPECT_DOUBLE_EQ(perfect.overall_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(perfect.mean_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(perfect.mean_iou, 1.0);
  const MapScores wrong = map_scores(matrix({{{0, 7, 0, 0}, {3, 0, 0, 0}, {0, 0, 0, 2}, {0, 0, 1, 0}}}));
  EXPECT_DOUBLE_EQ(wrong.overall_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(wrong.mean_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(wrong.mean_iou, 0.0);
  EXPECT_EQ(wrong.classes_present, 4);
}

TEST(MapScores, EmptyMatrixIsUndefined) {
  const MapScores s = map_scores(ConfusionMatrix{});
  EXPECT_EQ(s.classes_present, 0);
  EXPECT_TRUE(std::isnan(s.overall_accuracy));
  EXPECT_TRUE(std::isnan(s.mean_accuracy));
  EXPECT_TRUE(std::isnan(s.mean_iou));
}

TEST(ConfusionMatrix, RejectsClassesOutOfRange) {
  ConfusionMatrix m;
  EXPECT_THROW(m.add(4, 0), std::invalid_argument);
  EXPECT_THROW(m.add(0, kIgnoreLabel), std::invalid_argument);
  m.add(1, 2, 3);
  EXPECT_EQ(m.n[1][2], 3);
  EXPECT_EQ(m.total(), 3);
}

TEST(EvaluateDay, DoNotCareMissingAndUnscoredCells) {
  GroundTruthMap gt(0.4);
  gt.add(gt_cell(1, 1, 1, kBackground));   // predicted background: correct
  gt.add(gt_cell(2, 1, 1, kCar));          // predicted background: wrong
  gt.add(gt_cell(3, 1, 1, kIgnoreLabel));  // predicted car: do not care, excluded
  gt.add(gt_cell(4, 1, 1, kPedestrian));   // not predicted: missing
  gt.add(gt_cell(5, 1, 1, kIgnoreLabel));  // not predicted either: do not care
  const std::vector<CellView> pred{cell(1, 1, 1, kBackground), cell(2, 1, 1, kBackground), cell(3, 1, 1, kCar),
                                   cell(9, 9, 9, kCar)};  // the last has no ground truth
  const DayEval d = evaluate_day(pred, gt);
  EXPECT_EQ(d.cells.evaluated, 2);
  EXPECT_EQ(d.cells.do_not_care, 2);
  EXPECT_EQ(d.cells.missing, 1);
  EXPECT_EQ(d.cells.unscored, 1);
  EXPECT_EQ(d.confusion.n[kBackground][kBackground], 1);
  EXPECT_EQ(d.confusion.n[kCar][kBackground], 1);
  EXPECT_EQ(d.confusion.total(), 2);
  // Classes present among the scored cells: background and car (the missing
  // pedestrian cell is not scored).
  EXPECT_EQ(d.scores.classes_present, 2);
  EXPECT_DOUBLE_EQ(d.scores.overall_accuracy, 0.5);
  EXPECT_DOUBLE_EQ(d.scores.mean_accuracy, 0.5);         // (1 + 0) / 2
  EXPECT_DOUBLE_EQ(d.scores.mean_iou, (0.5 + 0.0) / 2);  // bg 1 / (1 + 2 - 1), car 0
}

TEST(EvaluateDay, RejectsBadPredictions) {
  GroundTruthMap gt(0.4);
  gt.add(gt_cell(1, 1, 1, kBackground));
  EXPECT_THROW(evaluate_day({cell(1, 1, 1, kCar), cell(1, 1, 1, kCar)}, gt), std::invalid_argument);
  CellView bad = cell(1, 1, 1, kCar);
  bad.label = 7;
  EXPECT_THROW(evaluate_day({bad}, gt), std::invalid_argument);
}

TEST(EvaluationJson, ShapeNullsAndMeanOverDays) {
  DayEval a, b;
  a.confusion = matrix({{{50, 5, 0, 5}, {10, 30, 0, 0}, {2, 0, 8, 0}, {0, 0, 0, 0}}});
  a.scores = map_scores(a.confusion);
  a.cells = {110, 3, 4, 5};
  b.confusion = matrix({{{7, 0, 0, 0}, {0, 3, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 1}}});
  b.scores = map_scores(b.confusion);
  const nlohmann::json j = evaluation_json({{"08", a}, {"09", b}});
  const auto& d8 = j["per_day"]["08"];
  EXPECT_NEAR(d8["overall_accuracy"].get<double>(), 0.8, 1e-12);
  EXPECT_TRUE(d8["per_class"]["cyclist"]["accuracy"].is_null());
  EXPECT_TRUE(d8["per_class"]["cyclist"]["iou"].is_null());
  EXPECT_EQ(d8["per_class"]["cyclist"]["support"].get<int64_t>(), 0);
  EXPECT_NEAR(d8["per_class"]["car"]["accuracy"].get<double>(), 0.75, 1e-12);
  EXPECT_EQ(d8["cells"]["evaluated"].get<int64_t>(), 110);
  EXPECT_EQ(d8["cells"]["do_not_care"].get<int64_t>(), 3);
  EXPECT_EQ(d8["cells"]["missing"].get<int64_t>(), 4);
  EXPECT_EQ(d8["confusion"][1][0].get<int64_t>(), 10);
  EXPECT_NEAR(j["mean"]["overall_accuracy"].get<double>(), (0.8 + 1.0) / 2, 1e-12);
  EXPECT_NEAR(j["mean"]["mean_iou"].get<double>(), (a.scores.mean_iou + 1.0) / 2, 1e-12);
  // A day without any scored cell has null metrics and is left out of the mean.
  const nlohmann::json k = evaluation_json({{"08", a}, {"10", evaluate_day({}, GroundTruthMap(0.4))}});
  EXPECT_TRUE(k["per_day"]["10"]["mean_iou"].is_null());
  EXPECT_NEAR(k["mean"]["overall_accuracy"].get<double>(), 0.8, 1e-12);
}

TEST(TableMarkdown, TableOneShapeWithBoldBest) {
  DayEval good, bad;
  good.confusion = matrix({{{7, 0, 0, 0}, {0, 3, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 0}}});
  good.scores = map_scores(good.confusion);
  bad.confusion = matrix({{{50, 5, 0, 5}, {10, 30, 0, 0}, {2, 0, 8, 0}, {0, 0, 0, 0}}});
  bad.scores = map_scores(bad.confusion);
  const std::string t = table_markdown({{"Recurrent-OctoMap", evaluation_json({{"08", good}, {"09", good}})},
                                        {"Bayesian Update", evaluation_json({{"08", bad}})}});
  EXPECT_NE(t.find("| Metric | Method | day 08 | day 09 | Mean |"), std::string::npos) << t;
  EXPECT_NE(t.find("| Overall Acc. | Recurrent-OctoMap | **100.0%** | **100.0%** | **100.0%** |"), std::string::npos)
      << t;
  // Bayesian Update has no day 09: "-"; its mean is its only day.
  EXPECT_NE(t.find("|  | Bayesian Update | 80.0% | - | 80.0% |"), std::string::npos) << t;
  EXPECT_NE(t.find("| Mean IoU | Recurrent-OctoMap |"), std::string::npos) << t;
  EXPECT_NE(t.find("| Mean Acc. |"), std::string::npos) << t;
  // One method alone: nothing is bold.
  const std::string one = table_markdown({{"Bayesian Update", evaluation_json({{"08", bad}})}});
  EXPECT_EQ(one.find("**"), std::string::npos) << one;
  EXPECT_NE(one.find("| Mean Acc. | Bayesian Update | 79.4% | 79.4% |"), std::string::npos) << one;
}

// `roctomap eval` end to end on a predicted day and its ground truth (--gt),
// when the tool is built.
class EvalCommandTest : public roctomap::testing::TempDirTest {};

TEST_F(EvalCommandTest, ScoresPredictedDaysAgainstGroundTruthFiles) {
  const std::string tool = std::string(ROCTOMAP_BINARY_DIR) + "/roctomap";
  if (!std::filesystem::exists(tool)) GTEST_SKIP() << tool << " not built";
  const octomap::OcTree tree(0.4);
  auto at = [&](double x, int label) {
    CellView c = cell(0, 0, 0, label);
    c.key = tree.coordToKey(x, 0.1, 0.1);
    c.centre = Eigen::Vector3d(tree.keyToCoord(c.key[0]), tree.keyToCoord(c.key[1]), tree.keyToCoord(c.key[2]));
    return c;
  };
  // Day 08: 3 of 4 right; day 09: all right, one do-not-care cell.
  const std::vector<CellView> d8{at(0.1, kBackground), at(1.1, kCar), at(2.1, kCar), at(3.1, kPedestrian)};
  const std::vector<CellView> d9{at(0.1, kBackground), at(1.1, kCar)};
  for (const auto& [day, cells, truth] :
       {std::tuple{"08", d8, std::vector<int>{kBackground, kCar, kBackground, kPedestrian}},
        std::tuple{"09", d9, std::vector<int>{kBackground, kIgnoreLabel}}}) {
    std::filesystem::create_directories(dir_ / "pred" / "days" / day);
    std::filesystem::create_directories(dir_ / "gt");
    write_cells_ply((dir_ / "pred" / "days" / day / "cells.ply").string(), cells, 0.4);
    GroundTruthMap gt(0.4);
    for (size_t i = 0; i < truth.size(); ++i)
      gt.add({{cells[i].key[0], cells[i].key[1], cells[i].key[2]}, truth[i], 1});
    save_ground_truth((dir_ / "gt" / (std::string(day) + ".ply")).string(), gt);
  }
  const std::string cmd = tool + " eval --pred " + path("pred") + " --gt " + path("gt") + " --days 08-09 --json " +
                          path("eval.json") + " --markdown " + path("table.md") + " --name Ours > " + path("out.txt") +
                          " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream f(path("eval.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_DOUBLE_EQ(j["per_day"]["08"]["overall_accuracy"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(j["per_day"]["09"]["overall_accuracy"].get<double>(), 1.0);
  EXPECT_EQ(j["per_day"]["09"]["cells"]["do_not_care"].get<int>(), 1);
  EXPECT_TRUE(j["per_day"]["09"]["per_class"]["pedestrian"]["iou"].is_null());
  EXPECT_DOUBLE_EQ(j["mean"]["overall_accuracy"].get<double>(), 0.875);
  std::ifstream t(path("table.md"));
  const std::string table((std::istreambuf_iterator<char>(t)), {});
  EXPECT_NE(table.find("| Overall Acc. | Ours | 75.0% | 100.0% | 87.5% |"), std::string::npos) << table;
}
