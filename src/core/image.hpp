#pragma once
// An RGB8 raster (drawn on through cairo by a Canvas, core/canvas.hpp) and its
// PNG input/output through cairo.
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

  // Pixels outside the image are ignored.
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

// 8-bit RGB PNG written by cairo, atomically (a temp file next to path,
// renamed over it). Throws std::runtime_error naming path on any failure; no
// file is left.
void write_png(const Image& img, const std::string& path);
// Reads a PNG through cairo (gray, palette and 16-bit are converted; alpha is
// dropped). Throws std::runtime_error naming path for a missing, truncated,
// malformed or oversized (over 32767 pixels a side or 2^26 pixels) file.
Image read_png(const std::string& path);

}  // namespace roctomap
