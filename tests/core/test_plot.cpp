// Raster, font, PNG files and line plots: round trips through libpng, the
// glyph cell against a hand-drawn 'A', damaged files named in the error, and
// plots checked pixel by pixel for background, curves, title and legend.
#include <gtest/gtest.h>
#include <unistd.h>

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

TEST_F(PlotTest, DrawTextAMatchesGlyphCellExactly) {
  const char* art[7] = {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"};
  const Rgb white{255, 255, 255}, ink{0, 0, 0};
  Image img(20, 20, white);
  draw_text(img, 3, 4, "A", ink);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      const bool inside = x >= 3 && x < 8 && y >= 4 && y < 11;
      const bool want = inside && art[y - 4][x - 3] == '#';
      EXPECT_EQ(img.get(x, y) == ink, want) << "x = " << x << " y = " << y;
    }
  // Scale 2 doubles every pixel of the same cell.
  Image big(20, 20, white);
  draw_text(big, 0, 0, "A", ink, 2);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      const bool want = x < 10 && y < 14 && art[y / 2][x / 2] == '#';
      EXPECT_EQ(big.get(x, y) == ink, want) << "scale 2, x = " << x << " y = " << y;
    }
  // A descender hangs text_descent() rows below the cell, no further.
  Image g(20, 20, white);
  draw_text(g, 3, 4, "g", ink);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x)
      if (g.get(x, y) == ink) {
        EXPECT_TRUE(x >= 3 && x < 8 && y >= 4 && y < 4 + text_height() + text_descent()) << "x = " << x << " y = " << y;
      }
  EXPECT_EQ(count_color(g, ink, 3, 4 + text_height(), 8, 4 + text_height() + text_descent()), 4u) << "g's tail";
  EXPECT_EQ(text_width("A"), 5);
  EXPECT_EQ(text_width("AB", 2), 22);
  EXPECT_EQ(text_width(""), 0);
}

TEST_F(PlotTest, EveryListedCharacterHasItsOwnGlyph) {
  const std::string chars =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789.,-+:/%()_=[]<>#'";
  const Rgb white{255, 255, 255}, ink{0, 0, 0};
  auto render = [&](char c) {
    Image img(5, 9, white);  // the cell and two descender rows
    draw_text(img, 0, 0, std::string(1, c), ink);
    return img.pixels();
  };
  const auto unknown = render('\x01');
  std::vector<std::vector<Rgb>> seen;
  for (char c : chars) {
    const auto px = render(c);
    EXPECT_NE(px, unknown) << "'" << c << "' falls back to the unknown glyph";
    for (size_t i = 0; i < seen.size(); ++i)
      EXPECT_NE(px, seen[i]) << "'" << c << "' looks like '" << chars[i] << "'";
    seen.push_back(px);
  }
  EXPECT_EQ(render(' '), Image(5, 9, white).pixels());
}

TEST_F(PlotTest, LinesAndRectsStayInsideTheImage) {
  Image img(10, 10, Rgb{255, 255, 255});
  const Rgb red{255, 0, 0};
  draw_line(img, -50, -50, 60, 60, red, 3);  // clipped, no crash
  EXPECT_EQ(img.get(5, 5), red);
  EXPECT_EQ(img.get(0, 9), (Rgb{255, 255, 255}));
  draw_line(img, 0, 9, 9, 9, red);
  EXPECT_EQ(count_color(img, red, 0, 9, 10, 10), 10u);
  Image r(10, 10, Rgb{255, 255, 255});
  draw_rect(r, 2, 2, 5, 4, red);
  EXPECT_EQ(count_color(r, red), 2u * 5 + 2u * 2);
  fill_rect(r, 8, 8, 10, 10, red);
  EXPECT_EQ(count_color(r, red, 8, 8, 10, 10), 4u);
  EXPECT_THROW(r.get(10, 0), std::out_of_range);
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

  for (const std::string& p : {truncated, header_only, text, empty, path("missing.png")}) {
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
