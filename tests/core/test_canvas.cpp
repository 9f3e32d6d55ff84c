// Drawing through cairo: rectangles cover exactly their pixels, lines are
// antialiased, every printable ASCII character and some UTF-8 have their own
// glyph inside the measured box, invalid UTF-8 is shown as U+FFFD without
// breaking later drawing, and turned text lies where it should.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/canvas.hpp"

using namespace roctomap;

namespace {

const Rgb kWhite{255, 255, 255}, kInk{0, 0, 0}, kRed{255, 0, 0};

size_t count_color(const Image& img, Rgb c) {
  size_t n = 0;
  for (const Rgb& p : img.pixels()) n += p == c;
  return n;
}

size_t count_not(const Image& img, Rgb c) { return img.pixels().size() - count_color(img, c); }

// The bounding box of the pixels that are not white: x0, y0, x1, y1 (inclusive); x0 = -1 when none.
std::vector<int> ink_box(const Image& img) {
  std::vector<int> b{-1, -1, -1, -1};
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      if (img.get(x, y) != kWhite) {
        if (b[0] < 0) b = {x, y, x, y};
        b[0] = std::min(b[0], x), b[1] = std::min(b[1], y), b[2] = std::max(b[2], x), b[3] = std::max(b[3], y);
      }
  return b;
}

Image text_image(const std::string& s, double size = 16) {
  Image img(120, 40, kWhite);
  Canvas cv(img);
  cv.text(10, 28, s, kInk, size);
  cv.finish();
  return img;
}

}  // namespace

TEST(Canvas, RectanglesWithIntegerCornersCoverExactlyTheirPixels) {
  Image img(12, 10, kWhite);
  {
    Canvas cv(img);
    cv.fill_rect(2, 3, 4, 5, kRed);
    cv.finish();
  }
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 12; ++x)
      EXPECT_EQ(img.get(x, y) == kRed, x >= 2 && x < 6 && y >= 3 && y < 8) << "x = " << x << " y = " << y;
  EXPECT_EQ(count_not(img, kWhite), 20u);

  Image r(12, 10, kWhite);
  Canvas cv(r);
  cv.stroke_rect(2, 2, 5, 4, kRed);  // a 1-pixel border inside the 5 x 4 box
  cv.finish();
  EXPECT_EQ(count_color(r, kRed), 2u * 5 + 2u * 2);
  EXPECT_EQ(count_not(r, kWhite), 14u);
  EXPECT_EQ(r.get(3, 3), kWhite);
  // Drawing past the border is clipped, no crash.
  cv.fill_rect(-100, -100, 1000, 3 + 100, kRed);
  cv.finish();
  EXPECT_EQ(r.get(11, 2), kRed);
  EXPECT_EQ(r.get(11, 3), kWhite);
}

TEST(Canvas, LinesAreAntialiased) {
  Image img(30, 30, kWhite);
  Canvas cv(img);
  // Along the centres of row 10: exactly that row, in full colour.
  cv.line(0, 10.5, 30, 10.5, kRed);
  cv.finish();
  EXPECT_EQ(count_color(img, kRed), 30u);
  EXPECT_EQ(count_not(img, kWhite), 30u);
  // A diagonal has partly covered pixels: blends of red and white.
  cv.line(0, 15, 30, 29, kRed, 2);
  cv.finish();
  size_t blended = 0;
  for (const Rgb& p : img.pixels()) blended += p.r == 255 && p.g > 0 && p.g < 255 && p.g == p.b;
  EXPECT_GT(blended, 20u);
  // A disc of radius 4 covers about pi * 16 pixels.
  Image d(20, 20, kWhite);
  Canvas dc(d);
  dc.disc(10, 10, 4, kRed);
  dc.finish();
  EXPECT_NEAR(static_cast<double>(count_not(d, kWhite)), 3.14159 * 16, 16);
  EXPECT_EQ(d.get(10, 10), kRed);
  EXPECT_EQ(d.get(3, 3), kWhite);
}

TEST(Canvas, EveryPrintableAsciiCharacterHasItsOwnGlyph) {
  std::vector<std::vector<Rgb>> seen;
  std::string chars;
  for (char c = '!'; c <= '~'; ++c) chars += c;
  Image scratch(1, 1);
  Canvas m(scratch);
  for (char c : chars) {
    const std::string s(1, c);
    const Image img = text_image(s);
    const TextSize t = m.measure(s, 16);
    EXPECT_GT(count_not(img, kWhite), 3u) << "'" << c << "' draws nothing";
    // Ink stays within the advance and the font's ascent and descent (a pixel of slack for antialiasing).
    const auto b = ink_box(img);
    EXPECT_GE(b[0], 10 - 2) << c;
    EXPECT_LE(b[2], 10 + t.width + 2) << c;
    EXPECT_GE(b[1], 28 - t.ascent - 1) << c;
    EXPECT_LE(b[3], 28 + t.descent + 1) << c;
    for (size_t i = 0; i < seen.size(); ++i) EXPECT_FALSE(img.pixels() == seen[i]) << "'" << c << "' looks like '" << chars[i] << "'";
    seen.push_back(img.pixels());
  }
  EXPECT_EQ(count_not(text_image(" "), kWhite), 0u);
  EXPECT_GT(m.measure("MNTD; day 03", 16).width, m.measure("MNTD", 16).width);
  EXPECT_DOUBLE_EQ(m.measure("", 16).width, 0.0);
  EXPECT_DOUBLE_EQ(measure_text("MNTD", 16).width, m.measure("MNTD", 16).width);
  EXPECT_GT(measure_text("MNTD", 32).width, 1.9 * measure_text("MNTD", 16).width);
}

TEST(Canvas, Utf8TextAndInvalidBytes) {
  // Characters outside ASCII render, each as itself (not as the replacement glyph or '?').
  const std::vector<std::string> chars = {"\u00b5", "\u2013", "\u00b0", "\u00e9", "\u00e4", "?", "\ufffd"};
  for (size_t i = 0; i < chars.size(); ++i) {
    const Image img = text_image(chars[i]);
    EXPECT_GT(count_not(img, kWhite), 3u) << chars[i];
    for (size_t j = 0; j < i; ++j) EXPECT_FALSE(img.pixels() == text_image(chars[j]).pixels()) << chars[i] << " vs " << chars[j];
  }
  // Invalid bytes are drawn as U+FFFD, control characters as spaces, and the canvas keeps drawing.
  EXPECT_TRUE(text_image("a\xff" "b").pixels() == text_image("a\ufffd" "b").pixels());
  EXPECT_TRUE(text_image("a\tb").pixels() == text_image("a b").pixels());
  EXPECT_FALSE(text_image("a\tb").pixels() == text_image("a\ufffd" "b").pixels());
  Image img(60, 40, kWhite);
  Canvas cv(img);
  cv.text(2, 20, "\xc0\xaf\xed\xa0\x80", kInk, 12);
  cv.fill_rect(50, 30, 5, 5, kRed);
  EXPECT_NO_THROW(cv.finish());
  EXPECT_EQ(count_color(img, kRed), 25u);

  struct Row {
    std::string in, out;
  };
  const Row rows[] = {
      {"plain ASCII ;:?", "plain ASCII ;:?"},
      {"5 \u00b5s \u2013 90\u00b0", "5 \u00b5s \u2013 90\u00b0"},
      {"a\x01" "b\x7f" "c", "a b c"},
      {"\xc2\x85", " "},                              // C1 control (NEL)
      {"\xff", "\ufffd"},                             // not a lead byte
      {"\xc0\xaf", "\ufffd\ufffd"},                   // overlong '/'
      {"\xe2\x80", "\ufffd\ufffd"},                   // truncated sequence
      {"\xed\xa0\x80", "\ufffd\ufffd\ufffd"},         // surrogate
      {"\xf4\x90\x80\x80", "\ufffd\ufffd\ufffd\ufffd"},  // above U+10FFFF
      {"\xf0\x9f\x99\x82", "\xf0\x9f\x99\x82"},       // U+1F642 is valid (drawn as the font has it)
  };
  for (const Row& r : rows) EXPECT_EQ(printable_utf8(r.in), r.out) << r.in;
}

TEST(Canvas, TextUpReadsBottomToTop) {
  Image img(40, 120, kWhite);
  Canvas cv(img);
  const std::string label = "accuracy";
  const TextSize t = cv.measure(label, 14);
  cv.text_up(20, 110, label, kInk, 14);
  cv.finish();
  const auto b = ink_box(img);
  ASSERT_GE(b[0], 0);
  // The baseline runs up from (20, 110): ascent to the left of x = 20, descent to the right.
  EXPECT_GE(b[0], 20 - t.ascent - 1);
  EXPECT_LE(b[2], 20 + t.descent + 1);
  EXPECT_GE(b[1], 110 - t.width - 2);
  EXPECT_LE(b[3], 110 + 1);
  EXPECT_GT(b[3] - b[1], 0.8 * t.width);  // taller than wide: turned
  EXPECT_LT(b[2] - b[0], t.ascent + t.descent + 2);
}
