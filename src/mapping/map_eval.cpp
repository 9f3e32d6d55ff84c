#include "mapping/map_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_set>

namespace roctomap::mapping {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

double number_or_nan(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : kNaN; }

uint64_t pack_key(const octomap::OcTreeKey& k) { return uint64_t{k[0]} | uint64_t{k[1]} << 16 | uint64_t{k[2]} << 32; }

// The metrics of Table I, in its order, with their JSON names.
constexpr std::array<std::pair<const char*, const char*>, 3> kMetrics{
    {{"overall_accuracy", "Overall Acc."}, {"mean_accuracy", "Mean Acc."}, {"mean_iou", "Mean IoU"}}};

std::string percent(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f%%", 100.0 * v);
  return buf;
}

}  // namespace

void ConfusionMatrix::add(int truth, int pred, int64_t count) {
  if (truth < 0 || truth >= kNumClasses || pred < 0 || pred >= kNumClasses)
    throw std::invalid_argument("ConfusionMatrix::add: class out of range (truth " + std::to_string(truth) +
                                ", prediction " + std::to_string(pred) + ")");
  n[truth][pred] += count;
}

int64_t ConfusionMatrix::total() const {
  int64_t t = 0;
  for (const auto& row : n)
    for (int64_t v : row) t += v;
  return t;
}

int64_t ConfusionMatrix::support(int truth) const {
  int64_t t = 0;
  for (int64_t v : n.at(truth)) t += v;
  return t;
}

MapScores map_scores(const ConfusionMatrix& m) {
  MapScores s;
  int64_t correct = 0;
  double sum_acc = 0, sum_iou = 0;
  for (int i = 0; i < kNumClasses; ++i) {
    int64_t predicted = 0;  // sum_j n_ji
    for (int j = 0; j < kNumClasses; ++j) predicted += m.n[j][i];
    ClassScore& c = s.per_class[i];
    c.support = m.support(i);
    correct += m.n[i][i];
    if (c.support == 0) {  // absent from the day's ground truth: left out of the means
      c.accuracy = c.iou = kNaN;
      continue;
    }
    c.accuracy = static_cast<double>(m.n[i][i]) / static_cast<double>(c.support);
    c.iou = static_cast<double>(m.n[i][i]) / static_cast<double>(c.support + predicted - m.n[i][i]);
    sum_acc += c.accuracy;
    sum_iou += c.iou;
    ++s.classes_present;
  }
  const int64_t total = m.total();
  s.overall_accuracy = total > 0 ? static_cast<double>(correct) / static_cast<double>(total) : kNaN;
  s.mean_accuracy = s.classes_present > 0 ? sum_acc / s.classes_present : kNaN;
  s.mean_iou = s.classes_present > 0 ? sum_iou / s.classes_present : kNaN;
  return s;
}

DayEval evaluate_day(const std::vector<CellView>& pred, const GroundTruthMap& gt) {
  DayEval d;
  std::unordered_map<uint64_t, int32_t> predicted;
  predicted.reserve(pred.size());
  for (const CellView& c : pred) {
    if (c.label < 0 || c.label >= kNumClasses)
      throw std::invalid_argument("evaluate_day: predicted label " + std::to_string(c.label) + " is not a class");
    if (!predicted.emplace(pack_key(c.key), c.label).second)
      throw std::invalid_argument("evaluate_day: cell (" + std::to_string(c.key[0]) + ", " + std::to_string(c.key[1]) +
                                  ", " + std::to_string(c.key[2]) + ") is predicted twice");
  }
  int64_t matched = 0;  // predicted cells with a ground-truth cell (labelled or not)
  for (const GroundTruthCell& g : gt.cells()) {
    const auto it = predicted.find(uint64_t{g.key[0]} | uint64_t{g.key[1]} << 16 | uint64_t{g.key[2]} << 32);
    if (it != predicted.end()) ++matched;
    if (g.label == kIgnoreLabel) {
      ++d.cells.do_not_care;
    } else if (it == predicted.end()) {
      ++d.cells.missing;
    } else {
      d.confusion.add(g.label, it->second);
      ++d.cells.evaluated;
    }
  }
  d.cells.unscored = static_cast<int64_t>(predicted.size()) - matched;
  d.scores = map_scores(d.confusion);
  return d;
}

nlohmann::json day_eval_json(const DayEval& day) {
  const MapScores& s = day.scores;
  nlohmann::json per_class = nlohmann::json::object();
  for (int i = 0; i < kNumClasses; ++i) {
    const ClassScore& c = s.per_class[i];
    per_class[class_names()[i]] = {
        {"accuracy", number_or_null(c.accuracy)}, {"iou", number_or_null(c.iou)}, {"support", c.support}};
  }
  nlohmann::json confusion = nlohmann::json::array();
  for (const auto& row : day.confusion.n) confusion.push_back(row);
  return {{"overall_accuracy", number_or_null(s.overall_accuracy)},
          {"mean_accuracy", number_or_null(s.mean_accuracy)},
          {"mean_iou", number_or_null(s.mean_iou)},
          {"classes_present", s.classes_present},
          {"per_class", per_class},
          {"cells",
           {{"evaluated", day.cells.evaluated},
            {"do_not_care", day.cells.do_not_care},
            {"missing", day.cells.missing},
            {"unscored", day.cells.unscored}}},
          {"confusion", confusion}};
}

nlohmann::json evaluation_json(const std::vector<std::pair<std::string, DayEval>>& days) {
  nlohmann::json per_day = nlohmann::json::object();
  for (const auto& [name, day] : days) per_day[name] = day_eval_json(day);
  nlohmann::json mean = nlohmann::json::object();
  for (const auto& [key, label] : kMetrics) {
    (void)label;
    double sum = 0;
    int n = 0;
    for (const auto& [name, day] : per_day.items()) {
      (void)name;
      const double v = number_or_nan(day[key]);
      if (std::isfinite(v)) sum += v, ++n;
    }
    mean[key] = n > 0 ? nlohmann::json(sum / n) : nlohmann::json(nullptr);
  }
  return {{"per_day", per_day}, {"mean", mean}};
}

std::string table_markdown(const std::vector<std::pair<std::string, nlohmann::json>>& methods) {
  // Columns: every day of any method, in first-seen order ("08" < "09" as
  // written by evaluation_json, which keeps them sorted), then the mean.
  std::vector<std::string> days;
  for (const auto& [name, j] : methods) {
    (void)name;
    if (!j.contains("per_day")) continue;
    for (const auto& [day, v] : j["per_day"].items()) {
      (void)v;
      if (std::find(days.begin(), days.end(), day) == days.end()) days.push_back(day);
    }
  }
  std::sort(days.begin(), days.end());
  auto value = [&](const nlohmann::json& j, const std::string& metric, int col) {
    if (col == static_cast<int>(days.size())) return j.contains("mean") ? number_or_nan(j["mean"].value(metric, nlohmann::json())) : kNaN;
    if (!j.contains("per_day") || !j["per_day"].contains(days[col])) return kNaN;
    return number_or_nan(j["per_day"][days[col]].value(metric, nlohmann::json()));
  };

  std::string out = "| Metric | Method |";
  for (const auto& d : days) out += " day " + d + " |";
  out += " Mean |\n|---|---|";
  for (size_t c = 0; c <= days.size(); ++c) out += "---:|";
  out += "\n";
  const int cols = static_cast<int>(days.size()) + 1;
  for (const auto& [metric, label] : kMetrics) {
    std::vector<double> best(cols, -std::numeric_limits<double>::infinity());
    for (const auto& [name, j] : methods)
      for (int c = 0; c < cols; ++c) {
        const double v = value(j, metric, c);
        if (std::isfinite(v)) best[c] = std::max(best[c], v);
      }
    bool first = true;
    for (const auto& [name, j] : methods) {
      out += "| " + std::string(first ? label : "") + " | " + name + " |";
      first = false;
      for (int c = 0; c < cols; ++c) {
        const double v = value(j, metric, c);
        // Bold compares the printed values, so a tie on screen is a tie.
        const bool bold = methods.size() > 1 && std::isfinite(v) && percent(v) == percent(best[c]);
        const char* mark = bold ? "**" : "";
        out.append(" ").append(mark).append(percent(v)).append(mark).append(" |");
      }
      out += "\n";
    }
  }
  return out;
}

}  // namespace roctomap::mapping
