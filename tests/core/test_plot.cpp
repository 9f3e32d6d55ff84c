// Raster, PNG files and line plots: round trips through cairo's PNG writer and
// reader, damaged and oversized files named in the error, and plots checked
// pixel by pixel for background, curves (where the data puts them, and nowhere
// else), title text (any printable ASCII and UTF-8) and legend.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "core/image.hpp"
#include "core/plot.hpp"
#include "common/temp_dir_test.hpp"

namespace fs = std::filesystem;
using namespace roctomap;

namespace {

// A fresh folder per test, removed afterwards.
class PlotTest : public roctomap::testing::TempDirTest {
 protected:
  void TearDown() override {
    if (std::getenv("ROCTOMAP_KEEP_PLOTS") == nullptr) TempDirTest::TearDown();
  }
};

size_t count_color(const Image& img, Rgb c, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = img.width();
  if (y1 < 0) y1 = img.height();
  size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += img.get(x, y) == c;
  return n;
}

bool is_dark(Rgb c) { return c.r < 100 && c.g < 100 && c.b < 100; }

// Coloured (not grey): a curve's pixels, antialiased edges included; the
// grid, frame and text are all grey.
bool is_tinted(Rgb c) { return std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) > 24; }

// Within antialiasing of ref: a pixel mostly covered by a line of that colour.
bool near(Rgb c, Rgb ref) {
  return std::abs(c.r - ref.r) <= 80 && std::abs(c.g - ref.g) <= 80 && std::abs(c.b - ref.b) <= 80;
}

// The plot frame, found as the rows and columns that are mostly dark.
struct FoundFrame {
  int x0 = -1, y0 = -1, x1 = -1, y1 = -1;
};
FoundFrame find_frame(const Image& img) {
  FoundFrame f;
  for (int y = 0; y < img.height(); ++y) {
    int dark = 0;
    for (int x = 0; x < img.width(); ++x) dark += is_dark(img.get(x, y));
    if (dark > img.width() / 2) (f.y0 < 0 ? f.y0 : f.y1) = y;
  }
  for (int x = 0; x < img.width(); ++x) {
    int dark = 0;
    for (int y = 0; y < img.height(); ++y) dark += is_dark(img.get(x, y));
    if (dark > img.height() / 2) (f.x0 < 0 ? f.x0 : f.x1) = x;
  }
  return f;
}

// Dark pixels in the band above the frame, where the title is.
size_t title_ink(const Image& img) {
  const FoundFrame f = find_frame(img);
  size_t n = 0;
  for (int y = 0; y < f.y0 - 1; ++y)
    for (int x = 0; x < img.width(); ++x) n += is_dark(img.get(x, y));
  return n;
}

std::vector<Rgb> title_band(const Image& img) {
  const FoundFrame f = find_frame(img);
  std::vector<Rgb> px;
  for (int y = 0; y < f.y0 - 1; ++y)
    for (int x = 0; x < img.width(); ++x) px.push_back(img.get(x, y));
  return px;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace

TEST_F(PlotTest, PngRoundTripIsExact) {
  Image img(7, 5, Rgb{1, 2, 3});
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) img.set(x, y, Rgb{uint8_t(x * 30), uint8_t(y * 50), uint8_t(x * y)});
  const std::string p = path("round.png");
  write_png(img, p);
  const Image back = read_png(p);
  ASSERT_EQ(back.width(), 7);
  ASSERT_EQ(back.height(), 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) EXPECT_EQ(back.get(x, y), img.get(x, y)) << "x = " << x << " y = " << y;
  // Atomic write: nothing but the target is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator{}), 1);
}

TEST_F(PlotTest, ReadPngRejectsDamagedFilesNamingThem) {
  const std::string good = path("good.png");
  write_png(Image(64, 48, Rgb{10, 200, 30}), good);
  const std::string bytes = slurp(good);

  const std::string truncated = path("truncated.png");
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const std::string header_only = path("header_only.png");
  std::ofstream(header_only, std::ios::binary) << bytes.substr(0, 20);
  const std::string text = path("notes.png");
  std::ofstream(text) << "this is not an image\n";
  const std::string empty = path("empty.png");
  std::ofstream{empty};
  // A header that claims 100000 x 100000 pixels: refused before anything is allocated.
  std::string big = bytes;
  for (int i = 0; i < 8; ++i) big[16 + i] = "\x00\x01\x86\xa0\x00\x01\x86\xa0"[i];
  const std::string huge = path("huge.png");
  std::ofstream(huge, std::ios::binary) << big;
  // Image data with flipped bits (its CRC no longer matches).
  std::string flipped = bytes;
  for (size_t i = 40; i < 48 && i < flipped.size(); ++i) flipped[i] = static_cast<char>(flipped[i] ^ 0x5a);
  const std::string damaged = path("damaged.png");
  std::ofstream(damaged, std::ios::binary) << flipped;

  for (const std::string& p : {truncated, header_only, text, empty, huge, damaged, path("missing.png")}) {
    try {
      read_png(p);
      ADD_FAILURE() << "read_png(" << p << ") did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "message: " << e.what();
    }
  }
}

TEST_F(PlotTest, WritePngIntoMissingFolderThrowsAndLeavesNothing) {
  const std::string p = path("no/such/folder/plot.png");
  try {
    write_png(Image(4, 4), p);
    FAIL() << "write_png did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "message: " << e.what();
  }
  EXPECT_FALSE(fs::exists(p));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator{}), 0);
  // A folder that is not writable (skipped as root, who may write anywhere).
  if (::geteuid() != 0) {
    const fs::path ro = dir_ / "ro";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    const std::string q = (ro / "plot.png").string();
    EXPECT_THROW(write_png(Image(4, 4), q), std::runtime_error);
    EXPECT_TRUE(fs::is_empty(ro));
    fs::permissions(ro, fs::perms::owner_all);
  }
}

TEST_F(PlotTest, TwoSeriesPlotRoundTrips) {
  const auto pal = default_palette();
  Series train{"train loss", {}, {}, pal[0]}, val{"val loss", {}, {}, pal[1]};
  for (int e = 0; e < 40; ++e) {
    train.x.push_back(e), train.y.push_back(2.0 * std::exp(-e / 10.0) + 0.1);
    val.x.push_back(e), val.y.push_back(2.2 * std::exp(-e / 12.0) + 0.25);
  }
  val.y[7] = std::numeric_limits<double>::quiet_NaN();  // skipped, not drawn
  PlotOptions opt;
  opt.title = "Detector training";
  opt.x_label = "epoch";
  opt.y_label = "loss";
  const std::string p = path("loss.png");
  save_line_plot(p, {train, val}, opt);

  const Image img = read_png(p);
  ASSERT_EQ(img.width(), 800);
  ASSERT_EQ(img.height(), 500);
  EXPECT_EQ(img.get(0, 0), (Rgb{255, 255, 255}));
  EXPECT_EQ(img.get(799, 499), (Rgb{255, 255, 255}));
  EXPECT_GT(count_color(img, pal[0]), 200u) << "train curve";
  EXPECT_GT(count_color(img, pal[1]), 200u) << "val curve";
  size_t title_dark = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 200; x < 600; ++x) title_dark += is_dark(img.get(x, y));
  EXPECT_GT(title_dark, 100u) << "title region";
}

TEST_F(PlotTest, CurvesLieWhereTheDataPutsThemAndNowhereElse) {
  // y = 2.5 (blue) and y = x (orange) on x in [0, 10], y fixed to [0, 10];
  // 200 points each, so no markers. x gets a 3 % margin: the axis is [-0.3, 10.3].
  Series flat{"", {}, {}, {31, 119, 180}}, rising{"", {}, {}, {255, 127, 14}};
  for (int i = 0; i < 200; ++i) {
    const double x = 10.0 * i / 199;
    flat.x.push_back(x), flat.y.push_back(2.5);
    rising.x.push_back(x), rising.y.push_back(x);
  }
  PlotOptions opt;
  opt.y_min = 0.0;
  opt.y_max = 10.0;
  const Image img = line_plot({flat, rising}, opt);
  const FoundFrame f = find_frame(img);
  ASSERT_GT(f.x0, 0);
  ASSERT_GT(f.x1, f.x0 + 400);
  ASSERT_GT(f.y0, 0);
  ASSERT_GT(f.y1, f.y0 + 300);
  // Data -> pixel centres: the axis ends sit on the centres of the frame's edge pixels.
  auto col = [&](double x) { return f.x0 + 0.5 + (x + 0.3) / 10.6 * (f.x1 - f.x0); };
  auto row = [&](double y) { return f.y1 + 0.5 - y / 10.0 * (f.y1 - f.y0); };
  auto data_x = [&](double px) { return (px - f.x0 - 0.5) / (f.x1 - f.x0) * 10.6 - 0.3; };
  std::vector<int> flat_cols(img.width()), rising_cols(img.width());
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Rgb c = img.get(x, y);
      if (!is_tinted(c)) continue;
      const double cx = x + 0.5, cy = y + 0.5;
      ASSERT_TRUE(x > f.x0 && x < f.x1 && y > f.y0 && y < f.y1) << "tinted pixel outside the plot area at " << x << ", " << y;
      ASSERT_GE(cx, col(0) - 2.5) << "left of the first point: " << x << ", " << y;
      ASSERT_LE(cx, col(10) + 2.5) << "right of the last point: " << x << ", " << y;
      if (c.b > c.r) {  // blue: the flat line
        EXPECT_LE(std::abs(cy - row(2.5)), 2.0) << "flat curve pixel at " << x << ", " << y;
        if (near(c, flat.color)) ++flat_cols[x];
      } else {  // orange: y = x
        const double dx = std::clamp(data_x(cx), 0.0, 10.0);
        EXPECT_LE(std::abs(cy - row(dx)), 3.0) << "rising curve pixel at " << x << ", " << y;
        if (near(c, rising.color)) ++rising_cols[x];
      }
    }
  // Both curves are solid: every column between the end points has a pixel
  // mostly covered by the line (it is 2 pixels wide), except where the other
  // curve is drawn over it.
  const int from = static_cast<int>(std::ceil(col(0))) + 1, to = static_cast<int>(std::floor(col(10))) - 1;
  const int crossing = static_cast<int>(col(2.5));
  for (int x = from; x <= to; ++x) {
    if (std::abs(x - crossing) <= 2) continue;
    EXPECT_GE(flat_cols[x], 1) << "flat curve missing in column " << x;
    EXPECT_GE(rising_cols[x], 1) << "rising curve missing in column " << x;
  }
}

TEST_F(PlotTest, TitleTextRendersAsciiAndUtf8) {
  Series s{"", {0, 1}, {0, 1}, default_palette()[0]};
  auto plot = [&](const std::string& title) {
    PlotOptions opt;
    opt.title = title;
    return line_plot({s}, opt);
  };
  // The title of mntd.png: its ';' is a semicolon, not a ':' or a '?'.
  const std::string mntd = "Recall vs. MNTD; test days 03-04";
  const Image img = plot(mntd);
  EXPECT_GT(title_ink(img), 200u);
  EXPECT_FALSE(title_band(img) == title_band(plot("Recall vs. MNTD: test days 03-04")));
  EXPECT_FALSE(title_band(img) == title_band(plot("Recall vs. MNTD? test days 03-04")));
  // Every printable ASCII character, and UTF-8: each title differs from the others.
  std::string ascii;
  for (char c = '!'; c <= '~'; ++c) ascii += c;
  EXPECT_GT(title_ink(plot(ascii)), 500u);
  const std::vector<std::string> utf8 = {"5 \u00b5s", "5 us", "1\u20132", "1-2", "90\u00b0"};
  std::vector<std::vector<Rgb>> bands;
  for (size_t i = 0; i < utf8.size(); ++i) {
    const Image u = plot(utf8[i]);
    EXPECT_GT(title_ink(u), 20u) << utf8[i];
    bands.push_back(title_band(u));
    for (size_t j = 0; j < i; ++j) EXPECT_FALSE(bands[i] == bands[j]) << utf8[i] << " vs " << utf8[j];
  }
  // Invalid UTF-8 in a title is drawn (as U+FFFD) and the rest of the plot still is.
  const Image bad = plot("loss \xff\xfe");
  EXPECT_GT(title_ink(bad), title_ink(plot("loss")));
  EXPECT_GT(count_color(bad, s.color), 100u);
}

TEST_F(PlotTest, LogXSweepPlots) {
  Series s{"recall", {1, 10, 100, 1000}, {0.2, 0.5, 0.8, 0.9}, default_palette()[2]};
  PlotOptions opt;
  opt.title = "Sweep";
  opt.x_label = "pool size";
  opt.log_x = true;
  opt.width = 640;
  opt.height = 400;
  const std::string p = path("sweep.png");
  save_line_plot(p, {s}, opt);
  const Image img = read_png(p);
  ASSERT_EQ(img.width(), 640);
  ASSERT_EQ(img.height(), 400);
  EXPECT_GT(count_color(img, s.color), 100u);
  // y = log10(x) is a straight line on a log x axis: each column's curve
  // pixels sit on the chord from the first column to the last.
  Series line{"", {1, 10, 100, 1000}, {0, 1, 2, 3}, default_palette()[1]};
  const Image straight = line_plot({line}, opt);
  std::vector<std::pair<int, double>> centre;  // (column, mean row of curve pixels)
  for (int x = 0; x < straight.width(); ++x) {
    int n = 0;
    double sum = 0;
    for (int y = 0; y < straight.height(); ++y)
      if (straight.get(x, y) == line.color) ++n, sum += y;
    if (n > 0) centre.emplace_back(x, sum / n);
  }
  ASSERT_GT(centre.size(), 300u);
  const auto [xa, ya] = centre.front();
  const auto [xb, yb] = centre.back();
  for (const auto& [x, y] : centre)
    EXPECT_NEAR(y, ya + (yb - ya) * (x - xa) / (xb - xa), 3.0) << "column " << x;
  // x <= 0 is skipped on a log axis rather than failing.
  Series bad{"bad", {0, -1, 10}, {1, 2, 3}, default_palette()[3]};
  EXPECT_NO_THROW(line_plot({bad}, opt));
}

TEST_F(PlotTest, DegenerateInputsStillPlot) {
  const Rgb c = default_palette()[0];
  PlotOptions opt;
  const Rgb white{255, 255, 255};
  // Empty series list: axes only.
  const Image empty = line_plot({}, opt);
  EXPECT_EQ(empty.width(), 800);
  size_t dark = 0;
  for (Rgb px : empty.pixels()) dark += is_dark(px);
  EXPECT_GT(dark, 1000u) << "frame and ticks";
  // A single point and a constant series.
  EXPECT_GT(count_color(line_plot({{"one", {3}, {7}, c}}, opt), c), 10u);
  EXPECT_GT(count_color(line_plot({{"flat", {0, 1, 2}, {5, 5, 5}, c}}, opt), c), 100u);
  // All NaN, and fixed y-ranges that cut the curve.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_THROW(line_plot({{"nan", {nan, 1}, {1, nan}, c}}, opt));
  opt.y_min = 0.0;
  opt.y_max = 1.0;
  const Image cut = line_plot({{"big", {0, 1, 2}, {-5, 0.5, 5}, c}}, opt);
  EXPECT_EQ(cut.get(0, 0), white);
  EXPECT_GT(count_color(cut, c), 50u);
  opt.y_min = 2.0;
  EXPECT_THROW(line_plot({}, opt), std::invalid_argument);
  EXPECT_THROW(line_plot({{"bad", {1, 2}, {1}, c}}, PlotOptions{}), std::invalid_argument);
  EXPECT_GE(default_palette().size(), 6u);
}
