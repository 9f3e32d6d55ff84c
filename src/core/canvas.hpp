#pragma once
// Drawing on an Image through cairo: antialiased lines, discs and rectangles,
// and text in DejaVu Sans (any UTF-8; the font fontconfig matches for "DejaVu
// Sans", which is DejaVu Sans itself where fonts-dejavu-core is installed).
// Coordinates are pixels with (0, 0) the top-left corner of the top-left
// pixel, so a rectangle with integer corners covers exactly the pixels inside.
#include <string>
#include <utility>
#include <vector>

#include "core/image.hpp"

struct _cairo;
struct _cairo_surface;

namespace roctomap {

struct TextSize {
  double width = 0;    // advance of the whole string, pixels
  double ascent = 0;   // the font's, above the baseline (the same for every string of a size)
  double descent = 0;  // the font's, below the baseline
};

enum class Weight { kNormal, kBold };

class Canvas {
 public:
  // Draws on a copy of img in a cairo surface, written back into img by
  // finish() and at the end of the canvas (so img must outlive it, and is
  // not to be written while a canvas draws on it). Throws std::runtime_error
  // when cairo cannot make the surface.
  explicit Canvas(Image& img);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  void fill_rect(double x, double y, double w, double h, Rgb c);
  // A border of the given width inside the w x h box.
  void stroke_rect(double x, double y, double w, double h, Rgb c, double width = 1);
  void line(double x0, double y0, double x1, double y1, Rgb c, double width = 1);
  // Joined with round joins and caps.
  void polyline(const std::vector<std::pair<double, double>>& pts, Rgb c, double width);
  void disc(double cx, double cy, double radius, Rgb c);

  // Drawing is limited to the rectangle until reset_clip().
  void clip(double x, double y, double w, double h);
  void reset_clip();

  // UTF-8 text whose baseline starts at (x, y); size is the em in pixels.
  // Invalid UTF-8 bytes are drawn as U+FFFD and control characters as spaces.
  void text(double x, double y, const std::string& utf8, Rgb c, double size, Weight weight = Weight::kNormal);
  // The same, turned 90 degrees counter-clockwise (reads bottom to top):
  // the baseline starts at (x, y) and runs upwards.
  void text_up(double x, double y, const std::string& utf8, Rgb c, double size, Weight weight = Weight::kNormal);
  TextSize measure(const std::string& utf8, double size, Weight weight = Weight::kNormal);

  // Writes what was drawn into the image. Throws std::runtime_error if cairo failed.
  void finish();

 private:
  void set_font(double size, Weight weight);
  void copy_back();
  Image* img_;
  _cairo_surface* surface_ = nullptr;
  _cairo* cr_ = nullptr;
  bool pending_ = false;  // drawn since the last copy back
};

// Canvas::measure without an image to draw on (for sizing one).
TextSize measure_text(const std::string& utf8, double size, Weight weight = Weight::kNormal);

// utf8 with invalid bytes replaced by U+FFFD and control characters by spaces:
// what Canvas::text draws (cairo refuses invalid UTF-8).
std::string printable_utf8(const std::string& utf8);

}  // namespace roctomap
