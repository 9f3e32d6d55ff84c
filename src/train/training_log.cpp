#include "train/training_log.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "core/plot.hpp"
#include "train/metrics_csv.hpp"

namespace roctomap {
namespace fs = std::filesystem;

std::string checkpoint_path(const std::string& out_dir) { return (fs::path(out_dir) / "checkpoint.h5").string(); }

void log_resume(const char* what, const std::string& checkpoint, int64_t epoch) {
  spdlog::info("resuming {} training from {} after epoch {}", what, checkpoint, epoch);
}

void write_curves(const std::string& dir, const std::vector<CurvePlot>& plots, const std::vector<std::string>& columns,
                  const std::vector<std::vector<double>>& rows) {
  const auto column = [&](const std::string& name) {
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) throw std::invalid_argument("write_curves: no column '" + name + "'");
    return static_cast<size_t>(it - columns.begin());
  };
  const size_t epoch = column("epoch");
  const std::vector<Rgb> palette = default_palette();
  for (const CurvePlot& p : plots) {
    std::vector<Series> series;
    for (const CurveSeries& s : p.series) {
      Series line{s.label, {}, {}, palette[s.colour]};
      const size_t k = column(s.column);
      for (const auto& r : rows) {
        line.x.push_back(r[epoch]);
        line.y.push_back(r[k]);
      }
      series.push_back(std::move(line));
    }
    PlotOptions o;
    o.title = p.title;
    o.x_label = "epoch";
    o.y_label = p.y_label;
    if (p.unit_range) {
      o.y_min = 0.0;
      o.y_max = 1.0;
    }
    save_line_plot((fs::path(dir) / p.file).string(), series, o);
  }
}

}  // namespace roctomap
