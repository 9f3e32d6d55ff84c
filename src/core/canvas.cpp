#include "core/canvas.hpp"

#include <cairo.h>

#include <stdexcept>

#include "core/rgb24.hpp"

// LeakSanitizer reports fontconfig allocations behind cairo's font caches as
// leaked at exit; none is reported once cairo_debug_reset_static_data() and
// FcFini() have run, so they are caches, not leaks. fontconfig's allocations
// are left out of the report; ours are still checked.
#if defined(__SANITIZE_ADDRESS__)
#define ROCTOMAP_LSAN_SUPPRESSIONS 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROCTOMAP_LSAN_SUPPRESSIONS 1
#endif
#endif
#ifdef ROCTOMAP_LSAN_SUPPRESSIONS
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so\n"; }
#endif

namespace roctomap {
namespace {

constexpr const char* kFontFamily = "DejaVu Sans";

void set_colour(cairo_t* cr, Rgb c) { cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0); }

// Length of the valid UTF-8 sequence at s[i] (1 to 4) and its code point; 0 if invalid.
int utf8_sequence(const std::string& s, size_t i, uint32_t* cp) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  int n = 0;
  uint32_t min = 0;
  if (b0 < 0x80) return *cp = b0, 1;
  if ((b0 & 0xE0) == 0xC0) n = 2, *cp = b0 & 0x1F, min = 0x80;
  else if ((b0 & 0xF0) == 0xE0) n = 3, *cp = b0 & 0x0F, min = 0x800;
  else if ((b0 & 0xF8) == 0xF0) n = 4, *cp = b0 & 0x07, min = 0x10000;
  else return 0;
  if (i + n > s.size()) return 0;
  for (int k = 1; k < n; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0) != 0x80) return 0;
    *cp = *cp << 6 | (b & 0x3F);
  }
  if (*cp < min || *cp > 0x10FFFF || (*cp >= 0xD800 && *cp <= 0xDFFF)) return 0;  // overlong, out of range, surrogate
  return n;
}

}  // namespace

std::string printable_utf8(const std::string& utf8) {
  std::string out;
  out.reserve(utf8.size());
  for (size_t i = 0; i < utf8.size();) {
    uint32_t cp = 0;
    const int n = utf8_sequence(utf8, i, &cp);
    if (n == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD
      ++i;
    } else if (cp < 0x20 || (cp >= 0x7F && cp < 0xA0)) {
      out += ' ';
      i += static_cast<size_t>(n);
    } else {
      out.append(utf8, i, static_cast<size_t>(n));
      i += static_cast<size_t>(n);
    }
  }
  return out;
}

Canvas::Canvas(Image& img) : img_(&img) {
  surface_ = cairo_image_surface_create(CAIRO_FORMAT_RGB24, img.width(), img.height());
  cr_ = cairo_create(surface_);
  if (cairo_status(cr_) != CAIRO_STATUS_SUCCESS) {
    const std::string why = cairo_status_to_string(cairo_status(cr_));
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
    throw std::runtime_error("Canvas: cannot draw on a " + std::to_string(img.width()) + "x" +
                             std::to_string(img.height()) + " image: " + why);
  }
  cairo_surface_flush(surface_);
  rgb24::copy_to(img, cairo_image_surface_get_data(surface_), cairo_image_surface_get_stride(surface_));
  cairo_surface_mark_dirty(surface_);
  cairo_set_antialias(cr_, CAIRO_ANTIALIAS_GRAY);
  cairo_font_options_t* fo = cairo_font_options_create();
  cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);  // no colour fringes (subpixel) in a PNG
  cairo_set_font_options(cr_, fo);
  cairo_font_options_destroy(fo);
}

Canvas::~Canvas() {
  if (pending_) copy_back();
  cairo_destroy(cr_);
  cairo_surface_destroy(surface_);
}

void Canvas::copy_back() {
  cairo_surface_flush(surface_);
  rgb24::copy_from(cairo_image_surface_get_data(surface_), cairo_image_surface_get_stride(surface_), false, *img_);
  pending_ = false;
}

void Canvas::fill_rect(double x, double y, double w, double h, Rgb c) {
  pending_ = true;
  if (w <= 0 || h <= 0) return;
  cairo_rectangle(cr_, x, y, w, h);
  set_colour(cr_, c);
  cairo_fill(cr_);
}

void Canvas::stroke_rect(double x, double y, double w, double h, Rgb c, double width) {
  pending_ = true;
  if (w <= 0 || h <= 0) return;
  if (2 * width >= w || 2 * width >= h) return fill_rect(x, y, w, h, c);
  cairo_rectangle(cr_, x + width / 2, y + width / 2, w - width, h - width);
  cairo_set_line_width(cr_, width);
  cairo_set_line_join(cr_, CAIRO_LINE_JOIN_MITER);
  set_colour(cr_, c);
  cairo_stroke(cr_);
}

void Canvas::line(double x0, double y0, double x1, double y1, Rgb c, double width) {
  pending_ = true;
  cairo_move_to(cr_, x0, y0);
  cairo_line_to(cr_, x1, y1);
  cairo_set_line_width(cr_, width);
  cairo_set_line_cap(cr_, CAIRO_LINE_CAP_BUTT);
  set_colour(cr_, c);
  cairo_stroke(cr_);
}

void Canvas::polyline(const std::vector<std::pair<double, double>>& pts, Rgb c, double width) {
  pending_ = true;
  if (pts.empty()) return;
  cairo_move_to(cr_, pts[0].first, pts[0].second);
  for (size_t i = 1; i < pts.size(); ++i) cairo_line_to(cr_, pts[i].first, pts[i].second);
  cairo_set_line_width(cr_, width);
  cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
  set_colour(cr_, c);
  cairo_stroke(cr_);
}

void Canvas::disc(double cx, double cy, double radius, Rgb c) {
  pending_ = true;
  cairo_new_sub_path(cr_);
  cairo_arc(cr_, cx, cy, radius, 0, 2 * 3.14159265358979323846);
  set_colour(cr_, c);
  cairo_fill(cr_);
}

void Canvas::clip(double x, double y, double w, double h) {
  cairo_reset_clip(cr_);
  cairo_rectangle(cr_, x, y, w, h);
  cairo_clip(cr_);
}

void Canvas::reset_clip() { cairo_reset_clip(cr_); }

void Canvas::set_font(double size, Weight weight) {
  cairo_select_font_face(cr_, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                         weight == Weight::kBold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr_, size);
}

void Canvas::text(double x, double y, const std::string& utf8, Rgb c, double size, Weight weight) {
  pending_ = true;
  if (utf8.empty()) return;
  set_font(size, weight);
  set_colour(cr_, c);
  cairo_move_to(cr_, x, y);
  cairo_show_text(cr_, printable_utf8(utf8).c_str());
  cairo_new_path(cr_);
}

void Canvas::text_up(double x, double y, const std::string& utf8, Rgb c, double size, Weight weight) {
  cairo_save(cr_);
  cairo_translate(cr_, x, y);
  cairo_rotate(cr_, -3.14159265358979323846 / 2);
  text(0, 0, utf8, c, size, weight);
  cairo_restore(cr_);
}

TextSize Canvas::measure(const std::string& utf8, double size, Weight weight) {
  set_font(size, weight);
  cairo_font_extents_t fe;
  cairo_font_extents(cr_, &fe);
  TextSize t{0, fe.ascent, fe.descent};
  if (utf8.empty()) return t;
  cairo_text_extents_t te;
  cairo_text_extents(cr_, printable_utf8(utf8).c_str(), &te);
  t.width = te.x_advance;
  return t;
}

TextSize measure_text(const std::string& utf8, double size, Weight weight) {
  Image scratch(1, 1);
  return Canvas(scratch).measure(utf8, size, weight);
}

void Canvas::finish() {
  copy_back();
  if (cairo_status(cr_) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string("Canvas: cairo: ") + cairo_status_to_string(cairo_status(cr_)));
}

}  // namespace roctomap
