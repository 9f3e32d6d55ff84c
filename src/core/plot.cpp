#include "core/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "core/canvas.hpp"

namespace roctomap {
namespace {

constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kInk{20, 20, 20};          // text, axes frame, ticks
constexpr Rgb kGrid{228, 228, 228};
constexpr Rgb kLegendEdge{160, 160, 160};

constexpr int kPad = 10;        // outer margin, pixels
constexpr int kTickLen = 4;
constexpr double kLineWidth = 2;
constexpr double kMarkerRadius = 3;
constexpr int kMarkerEvery = 8;  // markers only while points are >= this many pixels apart on average
constexpr double kTextSize = 11, kLabelSize = 12, kTitleSize = 16;  // em, pixels

struct Range {
  double lo, hi;
};

// A tick at value (in axis units: log10(x) on a log axis) with its text.
struct Tick {
  double value;
  std::string label;
};

// The plot area in pixels (inclusive corners) and the axis ranges it shows.
struct Frame {
  int x0, y0, x1, y1;
  Range xr, yr;
};

using Polyline = std::vector<std::pair<double, double>>;  // (x, y) in pixels

// Axis units -> pixel coordinates: the range's ends at the centres of the frame's edge pixels.
double px_x(const Frame& f, double ax) { return f.x0 + 0.5 + (ax - f.xr.lo) / (f.xr.hi - f.xr.lo) * (f.x1 - f.x0); }
double px_y(const Frame& f, double ay) { return f.y1 + 0.5 - (ay - f.yr.lo) / (f.yr.hi - f.yr.lo) * (f.y1 - f.y0); }
// The centre of the pixel column / row nearest to a coordinate: where a crisp 1-pixel line goes.
double crisp(double v) { return std::floor(v) + 0.5; }

// ---- Numbers and ticks ---------------------------------------------------

// "1e4", "2.5e-4": %e without the '+' and the exponent's leading zeros.
std::string compact_exponent(const char* s) {
  const std::string t(s);
  const auto e = t.find('e');
  if (e == std::string::npos) return t;
  return t.substr(0, e) + "e" + std::to_string(std::atoi(t.c_str() + e + 1));
}

// The fewest digits that show v to within a thousandth of the tick step:
// 0.5, 10, 250, 1e4, 1.25e4, 0.001, 1e-4.
std::string format_number(double v, double step) {
  if (v == 0 || std::abs(v) < std::abs(step) * 1e-9) return "0";
  const double a = std::abs(v);
  const double tol = step != 0 ? std::abs(step) * 1e-3 : a * 1e-6;
  const bool sci = a >= 1e4 || a < 1e-3;
  char buf[64];
  for (int digits = 0; digits <= 12; ++digits) {
    std::snprintf(buf, sizeof buf, sci ? "%.*e" : "%.*f", digits, v);
    if (std::abs(std::strtod(buf, nullptr) - v) <= tol) break;
  }
  return sci ? compact_exponent(buf) : std::string(buf);
}

// 1, 2 or 5 times a power of ten, nearest to raw.
double nice_step(double raw) {
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

// About five ticks at multiples of a nice step inside r.
std::vector<Tick> linear_ticks(Range r) {
  const double step = nice_step((r.hi - r.lo) / 4);
  std::vector<Tick> ticks;
  const auto k0 = static_cast<long long>(std::ceil(r.lo / step - 1e-9));
  const auto k1 = static_cast<long long>(std::floor(r.hi / step + 1e-9));
  for (long long k = k0; k <= k1; ++k) {
    const double v = static_cast<double>(k) * step;  // not accumulated: no drift
    ticks.push_back({v, format_number(v, step)});
  }
  return ticks;
}

// r in decades (log10 units). Wide ranges: powers of ten (every m-th one when
// there are many); about one decade: 1, 2, 5 per decade; narrower: linear
// ticks of the plain values.
std::vector<Tick> log_ticks(Range r) {
  const double decades = r.hi - r.lo;
  std::vector<Tick> ticks;
  if (decades < 0.7) {
    for (const Tick& t : linear_ticks({std::pow(10.0, r.lo), std::pow(10.0, r.hi)}))
      if (t.value > 0) ticks.push_back({std::log10(t.value), t.label});
    return ticks;
  }
  const int e0 = static_cast<int>(std::floor(r.lo)), e1 = static_cast<int>(std::ceil(r.hi));
  const int every = std::max(1, static_cast<int>(std::ceil((e1 - e0 + 1) / 8.0)));
  const std::vector<double> mantissas = decades < 2 ? std::vector<double>{1, 2, 5} : std::vector<double>{1};
  for (int e = e0; e <= e1; ++e) {
    if (e % every != 0) continue;
    for (double m : mantissas) {
      const double v = m * std::pow(10.0, e);
      const double lv = std::log10(v);
      if (lv >= r.lo - 1e-9 && lv <= r.hi + 1e-9) ticks.push_back({lv, format_number(v, v)});
    }
  }
  return ticks;
}

// ---- Ranges ----------------------------------------------------------------

bool valid_point(double x, double y, bool log_x) { return std::isfinite(x) && std::isfinite(y) && (!log_x || x > 0); }

// Half-width used to open up a zero-width range around v.
double degenerate_pad(double v, bool log_axis) {
  if (log_axis) return 0.5;  // half a decade
  return v == 0 ? 1.0 : std::abs(v) * 0.1;
}

// lo, hi: data bounds (lo > hi when there is no data). fixed_lo / fixed_hi stay put;
// the free ends get a margin of frac of the span.
Range axis_range(double lo, double hi, std::optional<double> fixed_lo, std::optional<double> fixed_hi, bool log_axis,
                 double frac) {
  const bool have_data = lo <= hi;
  if (!have_data) lo = 0, hi = 1;
  if (fixed_lo) lo = *fixed_lo;
  if (fixed_hi) hi = *fixed_hi;
  if (fixed_lo && fixed_hi && !(lo < hi))
    throw std::invalid_argument("line_plot: y_min (" + format_number(lo, 0) + ") must be below y_max (" +
                                format_number(hi, 0) + ")");
  if (!(hi > lo)) {  // a single value, or a fixed end past all the data
    if (fixed_lo) return {lo, lo + degenerate_pad(lo, log_axis)};
    if (fixed_hi) return {hi - degenerate_pad(hi, log_axis), hi};
    const double d = degenerate_pad(lo, log_axis);
    return {lo - d, hi + d};
  }
  if (!have_data) return {lo, hi};
  const double m = (hi - lo) * frac;
  return {fixed_lo ? lo : lo - m, fixed_hi ? hi : hi + m};
}

std::optional<double> finite_or_none(std::optional<double> v) {
  return v && std::isfinite(*v) ? v : std::nullopt;
}

// ---- Drawing helpers -------------------------------------------------------

// Liang-Barsky: clips the segment to the plot area; false when nothing is left.
bool clip_segment(const Frame& f, double& xa, double& ya, double& xb, double& yb) {
  const double dx = xb - xa, dy = yb - ya;
  double t0 = 0, t1 = 1;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {xa - f.x0, f.x1 + 1 - xa, ya - f.y0, f.y1 + 1 - ya};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  const double x0 = xa + t0 * dx, y0 = ya + t0 * dy;
  xb = xa + t1 * dx, yb = ya + t1 * dy;
  xa = x0, ya = y0;
  return true;
}

// A series in pixel coordinates: its valid points, in order.
Polyline to_pixels(const Frame& f, const Series& s, bool log_x) {
  Polyline pts;
  for (size_t i = 0; i < s.x.size(); ++i)
    if (valid_point(s.x[i], s.y[i], log_x))
      pts.emplace_back(px_x(f, log_x ? std::log10(s.x[i]) : s.x[i]), px_y(f, s.y[i]));
  return pts;
}

bool inside(const Frame& f, double x, double y) { return x >= f.x0 && x <= f.x1 + 1 && y >= f.y0 && y <= f.y1 + 1; }

// Consecutive valid points are joined, so NaN gaps are bridged. Segments are
// clipped to the plot area first (cairo's fixed-point coordinates overflow far
// outside the image); the clipped pieces that touch are drawn as one line.
void draw_series(Canvas& cv, const Frame& f, const Polyline& pts, Rgb c) {
  cv.clip(f.x0 + 1, f.y0 + 1, f.x1 - f.x0 - 1, f.y1 - f.y0 - 1);
  Polyline run;
  for (size_t i = 1; i < pts.size(); ++i) {
    double xa = pts[i - 1].first, ya = pts[i - 1].second, xb = pts[i].first, yb = pts[i].second;
    if (!clip_segment(f, xa, ya, xb, yb)) continue;
    if (!run.empty() && (run.back().first != xa || run.back().second != ya)) {
      cv.polyline(run, c, kLineWidth);
      run.clear();
    }
    if (run.empty()) run.emplace_back(xa, ya);
    run.emplace_back(xb, yb);
  }
  cv.polyline(run, c, kLineWidth);
  if (pts.size() == 1 || (!pts.empty() && static_cast<int>(pts.size()) * kMarkerEvery <= f.x1 - f.x0 + 1))
    for (const auto& [x, y] : pts)
      if (inside(f, x, y)) cv.disc(x, y, kMarkerRadius, c);
  cv.reset_clip();
}

// Points along the drawn curves, every few pixels: what a legend would hide.
Polyline curve_samples(const Frame& f, const std::vector<Polyline>& curves) {
  Polyline out;
  for (const auto& pts : curves) {
    for (size_t i = 0; i < pts.size(); ++i) {
      out.push_back(pts[i]);
      if (i == 0) continue;
      double xa = pts[i - 1].first, ya = pts[i - 1].second, xb = pts[i].first, yb = pts[i].second;
      if (!clip_segment(f, xa, ya, xb, yb)) continue;
      const int n = static_cast<int>(std::hypot(xb - xa, yb - ya) / 3);
      for (int k = 1; k < n; ++k) out.emplace_back(xa + (xb - xa) * k / n, ya + (yb - ya) * k / n);
    }
  }
  return out;
}

// The legend box in the corner of the plot area that covers the fewest
// curve samples (ties: top-right, top-left, bottom-right, bottom-left).
void draw_legend(Canvas& cv, const Frame& f, const std::vector<Series>& series, const std::vector<Polyline>& curves) {
  constexpr int kInner = 6, kSwatch = 18, kInset = 8;
  const TextSize font = cv.measure("", kTextSize);
  const int row = static_cast<int>(std::ceil(font.ascent + font.descent)) + 1;
  int names = 0, name_w = 0;
  for (const Series& s : series)
    if (!s.name.empty())
      ++names, name_w = std::max(name_w, static_cast<int>(std::ceil(cv.measure(s.name, kTextSize).width)));
  if (names == 0) return;
  const int w = kInner + kSwatch + 6 + name_w + kInner;
  const int h = 2 * kInner + names * row - 1;
  const int left = f.x0 + kInset, right = f.x1 - kInset - w + 1;
  const int top = f.y0 + kInset, bottom = f.y1 - kInset - h + 1;
  const std::pair<int, int> corners[] = {{right, top}, {left, top}, {right, bottom}, {left, bottom}};

  const auto samples = curve_samples(f, curves);
  int bx = right, by = top;
  size_t best = std::numeric_limits<size_t>::max();
  for (const auto& [cx, cy] : corners) {
    size_t hidden = 0;
    for (const auto& [x, y] : samples)
      if (x >= cx - 3 && x <= cx + w + 3 && y >= cy - 3 && y <= cy + h + 3) ++hidden;
    if (hidden < best) best = hidden, bx = cx, by = cy;
  }

  cv.fill_rect(bx, by, w, h, kWhite);
  cv.stroke_rect(bx, by, w, h, kLegendEdge);
  int r = 0;
  for (const Series& s : series) {
    if (s.name.empty()) continue;
    const double ty = by + kInner + r * row, mid = ty + (font.ascent + font.descent) / 2;
    cv.line(bx + kInner, mid, bx + kInner + kSwatch, mid, s.color, kLineWidth);
    cv.disc(bx + kInner + kSwatch / 2.0, mid, kMarkerRadius, s.color);
    cv.text(bx + kInner + kSwatch + 6, ty + font.ascent, s.name, kInk, kTextSize);
    ++r;
  }
}

// Everything but the data bounds: layout from the text sizes, then grid,
// curves, axes, labels and legend.
void draw_plot(Image& img, const std::vector<Series>& series, const PlotOptions& options, Frame f) {
  Canvas cv(img);
  const bool log_x = options.log_x;
  const std::vector<Tick> xt = log_x ? log_ticks(f.xr) : linear_ticks(f.xr);
  const std::vector<Tick> yt = linear_ticks(f.yr);

  // Layout: margins sized to the text around the plot area.
  const TextSize tick = cv.measure("", kTextSize), label = cv.measure("", kLabelSize);
  const TextSize title = cv.measure("", kTitleSize, Weight::kBold);
  const double tick_h = tick.ascent + tick.descent, label_h = label.ascent + label.descent;
  const double cap = 0.73 * kTextSize;  // DejaVu Sans' cap and digit height
  double ytick_w = 0;
  for (const Tick& t : yt) ytick_w = std::max(ytick_w, cv.measure(t.label, kTextSize).width);
  const double last_xtick_w = xt.empty() ? 0 : cv.measure(xt.back().label, kTextSize).width;
  const double top = options.title.empty() ? kPad + 4 : kPad + title.ascent + title.descent + kPad / 2.0;
  const double left = kPad + (options.y_label.empty() ? 0 : label_h + 6) + ytick_w + 4 + kTickLen;
  const double bottom = kTickLen + 3 + tick_h + (options.x_label.empty() ? 0 : 4 + label_h) + kPad;
  const double right = std::max(kPad + 6.0, last_xtick_w / 2 + 4);
  f.x0 = static_cast<int>(std::ceil(left)), f.y0 = static_cast<int>(std::ceil(top));
  f.x1 = options.width - 1 - static_cast<int>(std::ceil(right));
  f.y1 = options.height - 1 - static_cast<int>(std::ceil(bottom));
  if (f.x1 - f.x0 < 20 || f.y1 - f.y0 < 20)
    throw std::invalid_argument("line_plot: " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                                " is too small for the axes");

  // Grid
  for (const Tick& t : xt) {
    const double x = crisp(px_x(f, t.value));
    if (x > f.x0 + 1 && x < f.x1) cv.line(x, f.y0 + 1, x, f.y1, kGrid);
  }
  for (const Tick& t : yt) {
    const double y = crisp(px_y(f, t.value));
    if (y > f.y0 + 1 && y < f.y1) cv.line(f.x0 + 1, y, f.x1, y, kGrid);
  }

  // Curves
  std::vector<Polyline> curves;
  for (const Series& s : series) {
    curves.push_back(to_pixels(f, s, log_x));
    draw_series(cv, f, curves.back(), s.color);
  }

  // Axes: frame, ticks, tick labels (a label that would touch the previous one is left out)
  cv.stroke_rect(f.x0, f.y0, f.x1 - f.x0 + 1, f.y1 - f.y0 + 1, kInk);
  double last_right = -std::numeric_limits<double>::infinity();
  for (const Tick& t : xt) {
    const double x = crisp(px_x(f, t.value));
    cv.line(x, f.y1 + 1, x, f.y1 + 1 + kTickLen, kInk);
    const double w = cv.measure(t.label, kTextSize).width, lx = x - w / 2;
    if (lx < last_right + 6) continue;
    cv.text(lx, f.y1 + 1 + kTickLen + 3 + tick.ascent, t.label, kInk, kTextSize);
    last_right = lx + w;
  }
  double last_top = std::numeric_limits<double>::infinity();
  for (const Tick& t : yt) {
    const double y = crisp(px_y(f, t.value));
    cv.line(f.x0 - kTickLen, y, f.x0, y, kInk);
    const double baseline = y + cap / 2;
    if (baseline + 3 > last_top) continue;
    cv.text(f.x0 - kTickLen - 4 - cv.measure(t.label, kTextSize).width, baseline, t.label, kInk, kTextSize);
    last_top = baseline - cap;
  }

  // Title and axis labels
  if (!options.title.empty()) {
    const double w = cv.measure(options.title, kTitleSize, Weight::kBold).width;
    cv.text(std::max<double>(kPad, (options.width - w) / 2), kPad + title.ascent, options.title, kInk, kTitleSize,
            Weight::kBold);
  }
  if (!options.x_label.empty()) {
    const double w = cv.measure(options.x_label, kLabelSize).width;
    cv.text(std::max<double>(kPad, (f.x0 + f.x1 + 1 - w) / 2), options.height - kPad - label.descent,
            options.x_label, kInk, kLabelSize);
  }
  if (!options.y_label.empty()) {
    const double w = cv.measure(options.y_label, kLabelSize).width;
    cv.text_up(kPad + label.ascent, std::min<double>(f.y1, (f.y0 + f.y1 + 1 + w) / 2), options.y_label, kInk,
               kLabelSize);
  }

  draw_legend(cv, f, series, curves);
  cv.finish();
}

}  // namespace

Image line_plot(const std::vector<Series>& series, const PlotOptions& options) {
  const bool log_x = options.log_x;
  for (const Series& s : series)
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("line_plot: series '" + s.name + "' has " + std::to_string(s.x.size()) +
                                  " x values and " + std::to_string(s.y.size()) + " y values");

  // Data bounds in axis units, then the axis ranges.
  constexpr double inf = std::numeric_limits<double>::infinity();
  double xlo = inf, xhi = -inf, ylo = inf, yhi = -inf;
  for (const Series& s : series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!valid_point(s.x[i], s.y[i], log_x)) continue;
      const double ax = log_x ? std::log10(s.x[i]) : s.x[i];
      xlo = std::min(xlo, ax), xhi = std::max(xhi, ax);
      ylo = std::min(ylo, s.y[i]), yhi = std::max(yhi, s.y[i]);
    }
  Frame f{};
  f.xr = axis_range(xlo, xhi, std::nullopt, std::nullopt, log_x, 0.03);
  f.yr = axis_range(ylo, yhi, finite_or_none(options.y_min), finite_or_none(options.y_max), false, 0.05);
  if (options.width < 1 || options.height < 1)
    throw std::invalid_argument("line_plot: " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                                " is too small for the axes");
  Image img(options.width, options.height, kWhite);
  draw_plot(img, series, options, f);
  return img;
}

void save_line_plot(const std::string& path, const std::vector<Series>& series, const PlotOptions& options) {
  write_png(line_plot(series, options), path);
}

std::vector<Rgb> default_palette() {
  return {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},   {148, 103, 189},
          {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
}

}  // namespace roctomap
