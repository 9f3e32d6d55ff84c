#pragma once
// Scores of a predicted map against a day's ground truth (Sec. IV-C), on
// voxels: with n[i][j] the cells of true class i predicted as j and
// nt_i = sum_j n[i][j],
//   overall accuracy  sum_i n_ii / sum_i nt_i
//   mean accuracy     (1/n_cl) sum_i n_ii / nt_i
//   mean IoU          (1/n_cl) sum_i n_ii / (nt_i + sum_j n_ji - n_ii)
// A class with no ground-truth cell that day (nt_i = 0) is left out of the
// means, so n_cl counts the classes present (the paper's rule for days 9, 11
// and 13, which have no cyclist); its accuracy and IoU are undefined (NaN,
// null in JSON). Cells predicted as an absent class still count as errors of
// their true class.
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "mapping/ground_truth.hpp"
#include "mapping/semantic_map.hpp"
#include "core/classes.hpp"

namespace roctomap::mapping {

struct ConfusionMatrix {
  std::array<std::array<int64_t, kNumClasses>, kNumClasses> n{};  // [truth][pred]
  // std::invalid_argument for a class outside [0, kNumClasses).
  void add(int truth, int pred, int64_t count = 1);
  int64_t total() const;
  int64_t support(int truth) const;  // nt_i
};

struct ClassScore {
  int64_t support = 0;  // ground-truth cells of the class (nt_i)
  double accuracy = 0;  // recall n_ii / nt_i; NaN when support = 0
  double iou = 0;       // NaN when support = 0
};

struct MapScores {
  double overall_accuracy = 0, mean_accuracy = 0, mean_iou = 0;  // in [0, 1]; NaN without any cell
  std::array<ClassScore, kNumClasses> per_class{};
  int classes_present = 0;  // n_cl
};

MapScores map_scores(const ConfusionMatrix& m);

// Where the cells of a day went.
struct EvalCellCounts {
  int64_t evaluated = 0;    // scored: in both maps, ground truth not "do not care"
  int64_t do_not_care = 0;  // ground-truth cells labelled kIgnoreLabel (excluded)
  int64_t missing = 0;      // labelled ground-truth cells the prediction lacks (excluded)
  int64_t unscored = 0;     // predicted cells without a ground-truth cell (not scored)
};

struct DayEval {
  ConfusionMatrix confusion;
  MapScores scores;
  EvalCellCounts cells;
};

// Matches cells by OcTreeKey (both maps at the same resolution: the caller
// checks). std::invalid_argument for a predicted label outside the classes or
// a key predicted twice.
DayEval evaluate_day(const std::vector<CellView>& pred, const GroundTruthMap& gt);

// {"overall_accuracy", "mean_accuracy", "mean_iou",
//  "per_class": {"car": {"accuracy", "iou", "support"}, ...},
//  "cells": {"evaluated", "do_not_care", "missing", "unscored"},
//  "confusion": [[...] per true class]}; undefined values are null.
nlohmann::json day_eval_json(const DayEval& day);

// {"per_day": {"08": day_eval_json, ...}, "mean": {the three metrics averaged
// over the days (Table I's "mean" column), null when no day defines one}}.
nlohmann::json evaluation_json(const std::vector<std::pair<std::string, DayEval>>& days);

// Table I's shape in Markdown: one row per metric and method, one column per
// day (the union of the methods' days, in order) and "Mean"; percentages with
// one decimal, "-" where undefined; with several methods the best value of a
// column per metric is bold (all tied values). `methods`: (name,
// evaluation_json) pairs.
std::string table_markdown(const std::vector<std::pair<std::string, nlohmann::json>>& methods);

}  // namespace roctomap::mapping
