#pragma once
// Line plots of training curves and sweeps, drawn with cairo (core/canvas.hpp)
// into an Image / PNG.
#include <optional>
#include <string>
#include <vector>

#include "core/image.hpp"

namespace roctomap {

struct Series {
  std::string name;       // legend entry; an empty name is left out of the legend
  std::vector<double> x;  // (n)
  std::vector<double> y;  // (n); NaN / inf points (and x <= 0 on a log axis) are skipped
  Rgb color;
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 800, height = 500;
  bool log_x = false;
  std::optional<double> y_min, y_max;  // fixed y-range ends; otherwise from the data
};

// White background, grid, axes with about five nice ticks each, title, axis
// labels, a legend in the emptiest corner, and each series as a line with
// point markers (markers are left out when points are too dense to show).
// Throws std::invalid_argument when a series' x and y differ in length, or the
// image is too small to hold the axes.
Image line_plot(const std::vector<Series>& series, const PlotOptions& options);

// line_plot, then write_png(path).
void save_line_plot(const std::string& path, const std::vector<Series>& series, const PlotOptions& options);

// Ten distinct colours (matplotlib's "tab10"), for series i use palette[i % 10].
std::vector<Rgb> default_palette();

}  // namespace roctomap
