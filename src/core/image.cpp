#include "core/image.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "core/atomic_file.hpp"

namespace roctomap {
namespace {

// ---- Font ---------------------------------------------------------------
// 5x7 glyphs after the HD44780 character ROM: rows of five pixels separated
// by spaces, '#' = ink. Capitals and digits fill the 7-row cell, lowercase
// letters are five rows high, and g j p q y hang two rows below the cell.
struct GlyphArt {
  char c;
  const char* rows;  // 7 (or 9, with descenders) rows of 5, space-separated
};

constexpr GlyphArt kFont[] = {
    {' ', "..... ..... ..... ..... ..... ..... ....."},
    {'A', ".###. #...# #...# ##### #...# #...# #...#"},
    {'B', "####. #...# #...# ####. #...# #...# ####."},
    {'C', ".###. #...# #.... #.... #.... #...# .###."},
    {'D', "###.. #..#. #...# #...# #...# #..#. ###.."},
    {'E', "##### #.... #.... ####. #.... #.... #####"},
    {'F', "##### #.... #.... ####. #.... #.... #...."},
    {'G', ".###. #...# #.... #.### #...# #...# .####"},
    {'H', "#...# #...# #...# ##### #...# #...# #...#"},
    {'I', ".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###."},
    {'J', "..### ...#. ...#. ...#. ...#. #..#. .##.."},
    {'K', "#...# #..#. #.#.. ##... #.#.. #..#. #...#"},
    {'L', "#.... #.... #.... #.... #.... #.... #####"},
    {'M', "#...# ##.## #.#.# #.#.# #...# #...# #...#"},
    {'N', "#...# #...# ##..# #.#.# #..## #...# #...#"},
    {'O', ".###. #...# #...# #...# #...# #...# .###."},
    {'P', "####. #...# #...# ####. #.... #.... #...."},
    {'Q', ".###. #...# #...# #...# #.#.# #..#. .##.#"},
    {'R', "####. #...# #...# ####. #.#.. #..#. #...#"},
    {'S', ".#### #.... #.... .###. ....# ....# ####."},
    {'T', "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#.."},
    {'U', "#...# #...# #...# #...# #...# #...# .###."},
    {'V', "#...# #...# #...# #...# #...# .#.#. ..#.."},
    {'W', "#...# #...# #...# #.#.# #.#.# #.#.# .#.#."},
    {'X', "#...# #...# .#.#. ..#.. .#.#. #...# #...#"},
    {'Y', "#...# #...# #...# .#.#. ..#.. ..#.. ..#.."},
    {'Z', "##### ....# ...#. ..#.. .#... #.... #####"},
    {'a', "..... ..... .###. ....# .#### #...# .####"},
    {'b', "#.... #.... #.##. ##..# #...# #...# ####."},
    {'c', "..... ..... .###. #.... #.... #...# .###."},
    {'d', "....# ....# .##.# #..## #...# #...# .####"},
    {'e', "..... ..... .###. #...# ##### #.... .###."},
    {'f', "..##. .#..# .#... ###.. .#... .#... .#..."},
    {'g', "..... ..... .#### #...# #...# #...# .#### ....# .###."},
    {'h', "#.... #.... #.##. ##..# #...# #...# #...#"},
    {'i', "..#.. ..... .##.. ..#.. ..#.. ..#.. .###."},
    {'j', "...#. ..... ..##. ...#. ...#. ...#. ...#. #..#. .##.."},
    {'k', "#.... #.... #..#. #.#.. ##... #.#.. #..#."},
    {'l', ".##.. ..#.. ..#.. ..#.. ..#.. ..#.. .###."},
    {'m', "..... ..... ##.#. #.#.# #.#.# #...# #...#"},
    {'n', "..... ..... #.##. ##..# #...# #...# #...#"},
    {'o', "..... ..... .###. #...# #...# #...# .###."},
    {'p', "..... ..... ####. #...# #...# #...# ####. #.... #...."},
    {'q', "..... ..... .#### #...# #...# #...# .#### ....# ....#"},
    {'r', "..... ..... #.##. ##..# #.... #.... #...."},
    {'s', "..... ..... .###. #.... .###. ....# ####."},
    {'t', ".#... .#... ###.. .#... .#... .#..# ..##."},
    {'u', "..... ..... #...# #...# #...# #..## .##.#"},
    {'v', "..... ..... #...# #...# #...# .#.#. ..#.."},
    {'w', "..... ..... #...# #...# #.#.# #.#.# .#.#."},
    {'x', "..... ..... #...# .#.#. ..#.. .#.#. #...#"},
    {'y', "..... ..... #...# #...# #...# #...# .#### ....# .###."},
    {'z', "..... ..... ##### ...#. ..#.. .#... #####"},
    {'0', ".###. #...# #..## #.#.# ##..# #...# .###."},
    {'1', "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###."},
    {'2', ".###. #...# ....# ...#. ..#.. .#... #####"},
    {'3', "##### ...#. ..#.. ...#. ....# #...# .###."},
    {'4', "...#. ..##. .#.#. #..#. ##### ...#. ...#."},
    {'5', "##### #.... ####. ....# ....# #...# .###."},
    {'6', "..##. .#... #.... ####. #...# #...# .###."},
    {'7', "##### ....# ...#. ..#.. .#... .#... .#..."},
    {'8', ".###. #...# #...# .###. #...# #...# .###."},
    {'9', ".###. #...# #...# .#### ....# ...#. .##.."},
    {'.', "..... ..... ..... ..... ..... .##.. .##.."},
    {',', "..... ..... ..... ..... .##.. ..#.. .#..."},
    {'-', "..... ..... ..... ##### ..... ..... ....."},
    {'+', "..... ..#.. ..#.. ##### ..#.. ..#.. ....."},
    {':', "..... .##.. .##.. ..... .##.. .##.. ....."},
    {'/', "..... ....# ...#. ..#.. .#... #.... ....."},
    {'%', "##... ##..# ...#. ..#.. .#... #..## ...##"},
    {'(', "...#. ..#.. .#... .#... .#... ..#.. ...#."},
    {')', ".#... ..#.. ...#. ...#. ...#. ..#.. .#..."},
    {'_', "..... ..... ..... ..... ..... ..... #####"},
    {'=', "..... ..... ##### ..... ##### ..... ....."},
    {'[', ".###. .#... .#... .#... .#... .#... .###."},
    {']', ".###. ...#. ...#. ...#. ...#. ...#. .###."},
    {'<', "...#. ..#.. .#... #.... .#... ..#.. ...#."},
    {'>', ".#... ..#.. ...#. ....# ...#. ..#.. .#..."},
    {'#', ".#.#. .#.#. ##### .#.#. ##### .#.#. .#.#."},
    {'\'', "..#.. ..#.. .#... ..... ..... ..... ....."},
    {'?', ".###. #...# ....# ...#. ..#.. ..... ..#.."},
    {'!', "..#.. ..#.. ..#.. ..#.. ..#.. ..... ..#.."},
    {'*', "..... ..#.. #.#.# .###. #.#.# ..#.. ....."},
};

constexpr int kGlyphW = 5, kGlyphH = 7, kDescent = 2, kAdvance = 6;

// One bit mask per row (bit 4 = leftmost column), cell rows then descender rows.
using Glyph = std::array<uint8_t, kGlyphH + kDescent>;

const Glyph& glyph_for(char c) {
  static const std::array<Glyph, 128> table = [] {
    std::array<Glyph, 128> t{};
    std::array<bool, 128> known{};
    for (const GlyphArt& g : kFont) {
      Glyph rows{};
      const int n_rows = static_cast<int>((std::strlen(g.rows) + 1) / (kGlyphW + 1));
      for (int r = 0; r < n_rows && r < kGlyphH + kDescent; ++r)
        for (int col = 0; col < kGlyphW; ++col)
          if (g.rows[r * (kGlyphW + 1) + col] == '#') rows[r] |= static_cast<uint8_t>(1u << (kGlyphW - 1 - col));
      t[static_cast<unsigned char>(g.c)] = rows;
      known[static_cast<unsigned char>(g.c)] = true;
    }
    for (size_t i = 0; i < t.size(); ++i)
      if (!known[i]) t[i] = t['?'];
    return t;
  }();
  const auto code = static_cast<unsigned char>(c);
  return table[code < 128 ? code : '?'];
}

// ---- PNG ----------------------------------------------------------------
// The libpng calls live in plain functions that hold no object with a
// destructor, so the longjmp out of an error lands safely in setjmp; the
// error text goes to a caller's buffer and the caller throws.
constexpr size_t kErrLen = 256;
constexpr png_uint_32 kMaxSide = 1u << 15;
constexpr uint64_t kMaxPixels = uint64_t{1} << 26;

[[noreturn]] void png_on_error(png_structp png, png_const_charp msg) {
  auto* err = static_cast<char*>(png_get_error_ptr(png));
  std::snprintf(err, kErrLen, "libpng: %s", msg);
  png_longjmp(png, 1);
}

void png_on_warning(png_structp, png_const_charp) {}

// rows: height pointers to width * 3 bytes. Returns false with err filled in.
bool png_write_rgb(std::FILE* f, png_uint_32 width, png_uint_32 height, png_bytepp rows, char* err) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, err, png_on_error, png_on_warning);
  if (png == nullptr) return std::snprintf(err, kErrLen, "out of memory"), false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    return std::snprintf(err, kErrLen, "out of memory"), false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// The 8-byte signature has been read and checked. On success out holds
// height * width * 3 bytes of RGB. Returns false with err filled in.
bool png_read_rgb(std::FILE* f, png_uint_32* width, png_uint_32* height, std::vector<png_byte>* out,
                  std::vector<png_bytep>* rows, char* err) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, err, png_on_error, png_on_warning);
  if (png == nullptr) return std::snprintf(err, kErrLen, "out of memory"), false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return std::snprintf(err, kErrLen, "out of memory"), false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, f);
  png_set_sig_bytes(png, 8);
  png_set_user_limits(png, kMaxSide, kMaxSide);
  png_read_info(png, info);
  int depth = 0, color = 0;
  png_get_IHDR(png, info, width, height, &depth, &color, nullptr, nullptr, nullptr);
  // Normalize every colour type to 8-bit RGB.
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (depth == 16) png_set_strip_16(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  png_set_strip_alpha(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != static_cast<size_t>(*width) * 3) {
    std::snprintf(err, kErrLen, "unsupported pixel format (colour type %d, depth %d)", color, depth);
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  if (static_cast<uint64_t>(*width) * *height > kMaxPixels) {
    std::snprintf(err, kErrLen, "image of %ux%u pixels is too large", *width, *height);
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  out->resize(static_cast<size_t>(*width) * *height * 3);
  rows->resize(*height);
  for (png_uint_32 y = 0; y < *height; ++y) (*rows)[y] = out->data() + static_cast<size_t>(y) * *width * 3;
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

// ---- Raster -------------------------------------------------------------

Image::Image(int width, int height, Rgb fill) : width_(width), height_(height) {
  if (width < 0 || height < 0)
    throw std::invalid_argument("Image: negative size " + std::to_string(width) + "x" + std::to_string(height));
  pixels_.assign(static_cast<size_t>(width) * height, fill);
}

Rgb Image::get(int x, int y) const {
  if (!contains(x, y))
    throw std::out_of_range("Image::get(" + std::to_string(x) + ", " + std::to_string(y) + ") outside " +
                            std::to_string(width_) + "x" + std::to_string(height_));
  return pixels_[static_cast<size_t>(y) * width_ + x];
}

void fill_rect(Image& img, int x, int y, int w, int h, Rgb c) {
  const int x0 = std::max(x, 0), y0 = std::max(y, 0);
  const int x1 = std::min(x + w, img.width()), y1 = std::min(y + h, img.height());
  for (int yy = y0; yy < y1; ++yy)
    for (int xx = x0; xx < x1; ++xx) img.set(xx, yy, c);
}

void draw_rect(Image& img, int x, int y, int w, int h, Rgb c, int thickness) {
  const int t = std::max(1, std::min({thickness, (w + 1) / 2, (h + 1) / 2}));
  if (w <= 0 || h <= 0) return;
  fill_rect(img, x, y, w, t, c);
  fill_rect(img, x, y + h - t, w, t, c);
  fill_rect(img, x, y, t, h, c);
  fill_rect(img, x + w - t, y, t, h, c);
}

void draw_line(Image& img, int x0, int y0, int x1, int y1, Rgb c, int thickness) {
  const int t = std::max(1, thickness);
  const int lo = -(t - 1) / 2;  // the stamp covers [lo, lo + t) around each point
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int e = dx + dy;
  for (;;) {
    if (t == 1)
      img.set(x0, y0, c);
    else
      fill_rect(img, x0 + lo, y0 + lo, t, t, c);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * e;
    if (e2 >= dy) e += dy, x0 += sx;
    if (e2 <= dx) e += dx, y0 += sy;
  }
}

void draw_text(Image& img, int x, int y, const std::string& text, Rgb c, int scale) {
  const int s = std::max(1, scale);
  for (size_t i = 0; i < text.size(); ++i) {
    const Glyph& g = glyph_for(text[i]);
    const int gx = x + static_cast<int>(i) * kAdvance * s;
    for (int r = 0; r < kGlyphH + kDescent; ++r)
      for (int col = 0; col < kGlyphW; ++col)
        if (g[r] & (1u << (kGlyphW - 1 - col))) fill_rect(img, gx + col * s, y + r * s, s, s, c);
  }
}

int text_width(const std::string& text, int scale) {
  if (text.empty()) return 0;
  return (static_cast<int>(text.size()) * kAdvance - (kAdvance - kGlyphW)) * std::max(1, scale);
}

// ---- PNG files ----------------------------------------------------------

void write_png(const Image& img, const std::string& path) {
  static_assert(sizeof(Rgb) == 3, "Image rows are handed to libpng as packed RGB bytes");
  if (img.width() == 0 || img.height() == 0)
    throw std::runtime_error("cannot write '" + path + "': empty image " + std::to_string(img.width()) + "x" +
                             std::to_string(img.height()));
  core::AtomicWrite out(path);  // removes the temp file unless committed
  std::FILE* f = std::fopen(out.temp().c_str(), "wb");
  if (f == nullptr)
    throw std::runtime_error("cannot write '" + path + "': cannot create '" + out.temp() + "': " +
                             std::strerror(errno));
  // libpng takes non-const row pointers but only reads them when writing.
  const auto* bytes = reinterpret_cast<const png_byte*>(img.pixels().data());
  std::vector<png_bytep> rows(img.height());
  for (int y = 0; y < img.height(); ++y)
    rows[y] = const_cast<png_bytep>(bytes + static_cast<size_t>(y) * img.width() * 3);
  char err[kErrLen] = "";
  const bool ok = png_write_rgb(f, img.width(), img.height(), rows.data(), err);
  bool io_ok = std::fflush(f) == 0 && std::ferror(f) == 0;
  int io_errno = errno;
  if (std::fclose(f) != 0 && io_ok) io_ok = false, io_errno = errno;
  if (!ok) throw std::runtime_error("cannot write '" + path + "': " + err);
  if (!io_ok) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(io_errno));
  out.commit();
}

Image read_png(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  png_byte sig[8] = {};
  const size_t got = std::fread(sig, 1, sizeof sig, f);
  if (got != sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) {
    std::fclose(f);
    throw std::runtime_error("cannot read '" + path + "': not a PNG file");
  }
  png_uint_32 width = 0, height = 0;
  std::vector<png_byte> data;
  std::vector<png_bytep> rows;
  char err[kErrLen] = "";
  const bool ok = png_read_rgb(f, &width, &height, &data, &rows, err);
  const bool truncated = std::feof(f) != 0;
  std::fclose(f);
  if (!ok)
    throw std::runtime_error("cannot read '" + path + "': " + (truncated ? "truncated" : "damaged") + " PNG file (" +
                             err + ")");
  Image img(static_cast<int>(width), static_cast<int>(height));
  for (png_uint_32 y = 0; y < height; ++y)
    for (png_uint_32 x = 0; x < width; ++x) {
      const png_byte* p = rows[y] + 3 * x;
      img.set(static_cast<int>(x), static_cast<int>(y), Rgb{p[0], p[1], p[2]});
    }
  return img;
}

}  // namespace roctomap
