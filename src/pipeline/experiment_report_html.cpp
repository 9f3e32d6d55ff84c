// OUT/report.html: Table I, the MNTD sweep, the figures (embedded as data
// URIs) and the 3D maps of the first test day, Nap-LSTM, LSTM without napping
// and Bayes beside the ground truth, with one camera for all four
// (src/view). One file that opens from disk with no server and no network.
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/atomic_file.hpp"
#include "data/class_map.hpp"
#include "data/semantickitti.hpp"
#include "mapping/map_eval.hpp"
#include "mapping/map_export.hpp"
#include "pipeline/experiment_report.hpp"
#include "pipeline/experiment_stages.hpp"
#include "pipeline/ground_truth_job.hpp"
#include "pipeline/map_page_cells.hpp"
#include "view/cell_encoding.hpp"
#include "view/map_page.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    if (ch == '<') out += "&lt;";
    else if (ch == '>') out += "&gt;";
    else if (ch == '&') out += "&amp;";
    else if (ch == '"') out += "&quot;";
    else out += ch;
  }
  return out;
}

// A cell of a Markdown table: **bold** becomes <b>.
std::string cell_html(std::string s) {
  while (!s.empty() && s.front() == ' ') s.erase(0, 1);
  while (!s.empty() && s.back() == ' ') s.pop_back();
  if (s.size() > 4 && s.starts_with("**") && s.ends_with("**")) return "<b>" + escape(s.substr(2, s.size() - 4)) + "</b>";
  return escape(s);
}

// The Markdown tables the report writes (mapping::table_markdown), as HTML.
std::string table_html(const std::string& markdown) {
  std::string out = "<table>\n";
  size_t row = 0, start = 0;
  while (start < markdown.size()) {
    size_t end = markdown.find('\n', start);
    if (end == std::string::npos) end = markdown.size();
    const std::string line = markdown.substr(start, end - start);
    start = end + 1;
    if (line.size() < 2 || line.front() != '|') continue;
    if (row++ == 1) continue;  // |---|---|
    out += "<tr>";
    size_t a = 1;
    for (size_t b = line.find('|', a); b != std::string::npos; a = b + 1, b = line.find('|', a))
      out += (row == 1 ? "<th>" : "<td>") + cell_html(line.substr(a, b - a)) + (row == 1 ? "</th>" : "</td>");
    out += "</tr>\n";
  }
  return out + "</table>\n";
}

std::string pct(const json& v) {
  if (!v.is_number()) return "-";
  char b[16];
  std::snprintf(b, sizeof b, "%.1f", 100.0 * v.get<double>());
  return b;
}

// A PNG of the report as an <img> with a data URI, or a note when it is missing.
std::string image_html(const fs::path& png, const std::string& alt) {
  std::ifstream in(png, std::ios::binary);
  if (!in) return "<p><i>" + escape(png.filename().string()) + " is missing</i></p>\n";
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return "<img alt=\"" + escape(alt) + "\" src=\"data:image/png;base64," + view::base64_encode(bytes) + "\">\n";
}

}  // namespace

void write_experiment_html(const ExperimentConfig& c, const std::string& root, const std::vector<std::string>& test_days,
                           const json& report, const std::string& maps_dir, const std::string& gt_dir,
                           double resolution) {
  const fs::path out(c.out_dir);
  const std::string day = test_days.front();
  std::string h = "<h1>Recurrent-OctoMap experiment</h1>\n<p>Training days " + escape(c.train_days) + ", test days " +
                  escape(c.test_days) + "; Nap-LSTM with MNTD " + escape(c.mntd) +
                  " at test time. The full report is <code>report.md</code> beside this file.</p>\n";
  h += "<h2>Semantic mapping (Table I)</h2>\n";
  std::vector<std::pair<std::string, json>> rows;
  for (const ExperimentMethod& m : experiment_methods()) rows.emplace_back(m.title, report["methods"][m.key]);
  h += table_html(mapping::table_markdown(rows));
  h += "<p>The paper's means on the ETH parking lot (overall accuracy / mean accuracy / mean IoU, %): "
       "Recurrent-OctoMap 92.2 / 81.7 / 73.0, Recurrent-OctoMap- 83.5 / 71.2 / 58.4, Bayesian update 76.3 / 70.0 / "
       "49.2.</p>\n";
  h += "<h2>MNTD sweep (Fig. 7)</h2>\n<table>\n<tr><th>MNTD</th><th>overall accuracy</th><th>mean accuracy</th>"
       "<th>mean IoU</th></tr>\n";
  for (const json& e : report["mntd_sweep"])
    h += "<tr><td>" + escape(e["mntd"].get<std::string>()) + "</td><td>" + pct(e["overall_accuracy"]) + "</td><td>" +
         pct(e["mean_accuracy"]) + "</td><td>" + pct(e["mean_iou"]) + "</td></tr>\n";
  h += "</table>\n" + image_html(out / "mntd.png", "MNTD sweep");
  h += "<h2>Day " + escape(day) + " from above: prediction, ground truth, errors</h2>\n";
  for (const ExperimentMethod& m : experiment_methods())
    h += image_html(out / ("bev_day" + day + "_" + m.key + ".png"), m.title);
  h += "<h2>Day " + escape(day) + " in 3D</h2>\n<p>One camera for the four maps: drag to turn, right-drag to pan, "
       "scroll to zoom; click a cell for its label, probabilities, observation count and last time seen.</p>\n";

  // The 3D maps: the three methods' day maps and the day's ground truth, with the robot's path.
  std::vector<Eigen::Vector3f> path;
  if (!root.empty()) {
    const data::SemanticKittiSequence seq =
        data::SemanticKittiSequence::open(root, day, data::default_semantickitti_class_map());
    for (size_t i = 0; i < seq.size(); ++i) path.push_back(seq.pose(i).translation().cast<float>());
  }
  view::MapPage page;
  page.title = "Recurrent-OctoMap experiment: day " + day;
  page.resolution = resolution;
  page.header_html = h;
  page.classes = page_classes();
  for (const ExperimentMethod& m : experiment_methods()) {
    double res = 0;
    const std::vector<view::PageCell> cells =
        page_cells(mapping::read_cells_ply((fs::path(maps_dir) / m.key / "days" / day / "cells.ply").string(), &res));
    page.panels.push_back({m.title, view::PanelKind::kPrediction, {{day, cells, path}}});
  }
  const mapping::GroundTruthMap gt = day_ground_truth(GroundTruthSource{gt_dir, "", "", {}, {}}, day, resolution).map;
  page.panels.push_back({"ground truth", view::PanelKind::kGroundTruth, {{day, page_cells(gt), path}}});
  view::write_map_page((out / "report.html").string(), page);
}

}  // namespace roctomap::pipeline
