// The experiment's report: report.md (Table I, the detector, the MNTD sweep,
// training, stage times, settings), report.json, mntd.png (Fig. 7) and the
// first test day of every method beside the ground truth.
#include "pipeline/experiment_report.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/classes.hpp"
#include "core/image.hpp"
#include "core/plot.hpp"
#include "mapping/map_eval.hpp"
#include "mapping/map_export.hpp"
#include "mapping/mntd.hpp"
#include "pipeline/experiment_stages.hpp"
#include "pipeline/ground_truth_job.hpp"
#include "core/atomic_file.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string pct(const json& v) {
  if (!v.is_number()) return "-";
  char b[16];
  std::snprintf(b, sizeof b, "%.1f", 100.0 * v.get<double>());
  return b;
}

// Frames per MNTD for the sweep's x axis (time units at the sensor's 10 Hz).
double mntd_frames(const std::string& text) {
  const mapping::Mntd m = mapping::Mntd::parse(text);
  if (m.unit == mapping::Mntd::Unit::kFrames) return m.value;
  if (m.unit == mapping::Mntd::Unit::kSeconds) return m.value * 10.0;
  return NAN;
}

}  // namespace

void write_experiment_report(const ExperimentConfig& c, const std::string& root,
                             const std::vector<std::string>& test_days, const json& report,
                             const std::vector<StageTime>& times, const json& fusion_out, const json& finetune_out) {
  std::string md = "# Recurrent-OctoMap experiment\n\n";
  md += "Training days " + c.train_days + ", test days " + c.test_days + " of `" + root + "`";
  md += c.data_root.empty() ? " (simulated parking lot, preset `" + c.preset + "`, seed " + std::to_string(c.seed) + ")"
                            : "";
  md += ".\n\n## Semantic mapping (Table I)\n\n";
  std::vector<std::pair<std::string, json>> rows;
  for (const ExperimentMethod& m : experiment_methods()) rows.emplace_back(m.title, report["methods"][m.key]);
  md += mapping::table_markdown(rows);
  md += "\nNap-LSTM with MNTD " + c.mntd +
        " at test time. The paper's means on the ETH parking lot (overall accuracy / mean accuracy / mean IoU, %): "
        "Recurrent-OctoMap 92.2 / 81.7 / 73.0, Recurrent-OctoMap- 83.5 / 71.2 / 58.4, Bayesian update 76.3 / 70.0 / "
        "49.2.\n\n";
  md += "Cells scored per day (nap): ";
  for (const std::string& d : test_days) {
    const json& cells = report["methods"]["nap"]["per_day"][d]["cells"];
    md += d + ": " + std::to_string(cells.value("evaluated", 0)) + " scored, " +
          std::to_string(cells.value("do_not_care", 0)) + " do not care, " + std::to_string(cells.value("missing", 0)) +
          " not in the map; ";
  }
  md += "\n\n## Single-scan detector (clusters of the test days)\n\n";
  const json& det = report["detector"];
  md += "Overall accuracy " + pct(det["overall_accuracy"]) + " %, mean accuracy " + pct(det["mean_accuracy"]) +
        " % over " + std::to_string(det.value("clusters", 0)) + " clusters.\n\n| class | precision | recall | clusters |\n|---|---|---|---|\n";
  for (const std::string& name : class_names()) {
    const json& pc = det["per_class"][name];
    md += "| " + name + " | " + pct(pc["precision"]) + " | " + pct(pc["recall"]) + " | " +
          std::to_string(pc.value("support", 0)) + " |\n";
  }
  md += "\n## MNTD sweep (Fig. 7)\n\n| MNTD | overall accuracy | mean accuracy | mean IoU |\n|---|---|---|---|\n";
  for (const json& e : report["mntd_sweep"])
    md += "| " + e["mntd"].get<std::string>() + " | " + pct(e["overall_accuracy"]) + " | " + pct(e["mean_accuracy"]) +
          " | " + pct(e["mean_iou"]) + " |\n";
  md += "\n![MNTD sweep](mntd.png)\n\n## Training\n\n";
  md += "Detector fine-tuned on " + std::to_string(finetune_out.value("samples", 0)) +
        " clusters of days " + c.train_days + ": validation accuracy " + pct(finetune_out["val_accuracy"]) + " %.\n";
  md += "Nap-LSTM trained on " + std::to_string(fusion_out.value("sequences", 0)) + " cell sequences (" +
        std::to_string(fusion_out.value("observations", 0)) + " observations), best epoch " +
        std::to_string(fusion_out.value("best_epoch", 0)) + " of " + std::to_string(fusion_out.value("epochs", 0)) +
        ", validation accuracy " + pct(fusion_out["val_accuracy"]) + " %, mean accuracy " +
        pct(fusion_out["val_mean_accuracy"]) + " %.\n\n";
  md += "## Stages\n\n| stage | seconds | |\n|---|---|---|\n";
  double total = 0;
  for (const StageTime& t : times) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", t.seconds);
    md += "| " + t.stage + " | " + b + " | " + (t.reused ? "reused" : "") + " |\n";
    total += t.reused ? 0 : t.seconds;
  }
  char b[64];
  std::snprintf(b, sizeof b, "\nThis run: %.1f s.\n", total);
  md += b;
  md += "\n## Settings\n\n```json\n" + report["settings"].dump(2) + "\n```\n";
  core::write_text_atomic((fs::path(c.out_dir) / "report.md").string(), md);
}

void write_experiment_figures(const ExperimentConfig& c, const std::vector<std::string>& test_days, const json& report,
                              const std::string& maps_dir, const std::string& gt_dir, double resolution) {
  const std::vector<Rgb> palette = default_palette();
  std::vector<Series> series{{"overall accuracy", {}, {}, palette[0]},
                             {"mean accuracy", {}, {}, palette[1]},
                             {"mean IoU", {}, {}, palette[2]}};
  for (const json& e : report["mntd_sweep"]) {
    const double x = mntd_frames(e["mntd"]);
    const char* keys[] = {"overall_accuracy", "mean_accuracy", "mean_iou"};
    for (int k = 0; k < 3; ++k) {
      series[k].x.push_back(x);
      series[k].y.push_back(e[keys[k]].is_number() ? e[keys[k]].get<double>() : NAN);
    }
  }
  PlotOptions po;
  po.title = "Nap-LSTM against MNTD (frames at 10 Hz; 1 day = 864,000)";
  po.x_label = "MNTD (frames, log scale)";
  po.y_label = "fraction";
  po.log_x = true;
  po.y_min = 0.0;
  po.y_max = 1.0;
  save_line_plot((fs::path(c.out_dir) / "mntd.png").string(), series, po);
  const std::string day = test_days.front();
  const mapping::GroundTruthMap gt = day_ground_truth(GroundTruthSource{gt_dir, "", "", {}, {}}, day, resolution).map;
  for (const ExperimentMethod& m : experiment_methods()) {
    double res = 0;
    const std::vector<mapping::CellView> pred =
        mapping::read_cells_ply((fs::path(maps_dir) / m.key / "days" / day / "cells.ply").string(), &res);
    write_png(mapping::render_prediction_vs_truth(pred, gt, mapping::MapBevView{}, m.title + ", day " + day),
              (fs::path(c.out_dir) / ("bev_day" + day + "_" + m.key + ".png")).string());
  }
}

void write_experiment_json(const ExperimentConfig& c, json report, const std::vector<StageTime>& times) {
  for (const StageTime& t : times) report["stages"].push_back({{"stage", t.stage}, {"seconds", t.seconds}, {"reused", t.reused}});
  core::write_text_atomic((fs::path(c.out_dir) / "report.json").string(), report.dump(2) + "\n");
}

}  // namespace roctomap::pipeline
