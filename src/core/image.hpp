#pragma once
// An RGB8 raster with a few drawing primitives, a built-in 5x7 bitmap font and
// PNG input/output: enough to draw training curves without a plotting stack.
#include <cstdint>
#include <string>
#include <vector>

namespace roctomap {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

class Image {
 public:
  Image() = default;
  // Throws std::invalid_argument for a negative size.
  Image(int width, int height, Rgb fill = {255, 255, 255});

  int width() const { return width_; }
  int height() const { return height_; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  // Pixels outside the image are ignored, so drawing clips at the border.
  void set(int x, int y, Rgb c) {
    if (contains(x, y)) pixels_[static_cast<size_t>(y) * width_ + x] = c;
  }
  // Throws std::out_of_range outside the image.
  Rgb get(int x, int y) const;

  const std::vector<Rgb>& pixels() const { return pixels_; }  // (height, width), row-major

 private:
  int width_ = 0, height_ = 0;
  std::vector<Rgb> pixels_;
};

// Bresenham line; thickness > 1 stamps a thickness x thickness square per step.
void draw_line(Image& img, int x0, int y0, int x1, int y1, Rgb c, int thickness = 1);
// The w x h rectangle whose top-left pixel is (x, y).
void fill_rect(Image& img, int x, int y, int w, int h, Rgb c);
void draw_rect(Image& img, int x, int y, int w, int h, Rgb c, int thickness = 1);

// Text in the built-in 5x7 font, top-left corner at (x, y). Each glyph cell is
// 5*scale x 7*scale pixels and advances 6*scale; the descenders of g j p q y
// hang 2*scale rows below the cell. Covers A-Z, a-z, 0-9, space and
// . , - + : / % ( ) _ = [ ] < > # ' ? ! *; other characters are drawn as '?'.
void draw_text(Image& img, int x, int y, const std::string& text, Rgb c, int scale = 1);
// Width in pixels of draw_text's output (no trailing gap); 0 for "".
int text_width(const std::string& text, int scale = 1);
inline int text_height(int scale = 1) { return 7 * scale; }   // the cell
inline int text_descent(int scale = 1) { return 2 * scale; }  // below the cell

// 8-bit RGB PNG, written atomically (a temp file next to path, renamed over
// it). Throws std::runtime_error naming path on any failure; no file is left.
void write_png(const Image& img, const std::string& path);
// Reads an 8-bit RGB or RGBA PNG (gray, palette and 16-bit are converted,
// alpha is dropped). Throws std::runtime_error naming path for a missing,
// truncated or malformed file.
Image read_png(const std::string& path);

}  // namespace roctomap
