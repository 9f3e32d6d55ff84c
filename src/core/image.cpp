#include "core/image.hpp"

#include <cairo.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>

#include "core/atomic_file.hpp"
#include "core/rgb24.hpp"

namespace roctomap {
namespace {

constexpr uint32_t kMaxSide = 32767;  // cairo's image surface limit
constexpr uint64_t kMaxPixels = uint64_t{1} << 26;
constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;

struct Writer {
  std::FILE* f;
};

cairo_status_t write_chunk(void* closure, const unsigned char* data, unsigned int length) {
  auto* w = static_cast<Writer*>(closure);
  return std::fwrite(data, 1, length, w->f) == length ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

struct Reader {
  const std::string* bytes;
  size_t pos = 0;
  bool ran_out = false;
};

cairo_status_t read_chunk(void* closure, unsigned char* data, unsigned int length) {
  auto* r = static_cast<Reader*>(closure);
  if (r->bytes->size() - r->pos < length) {
    r->ran_out = true;
    return CAIRO_STATUS_READ_ERROR;
  }
  std::memcpy(data, r->bytes->data() + r->pos, length);
  r->pos += length;
  return CAIRO_STATUS_SUCCESS;
}

uint32_t big_endian_u32(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(b[at + i]);
  return v;
}

// Premultiplied ARGB32 -> Rgb, alpha dropped; RGB24's top byte is undefined.
Rgb unpack(uint32_t w, bool with_alpha) {
  const uint32_t a = with_alpha ? w >> 24 : 255;
  auto un = [a](uint32_t c) {
    return static_cast<uint8_t>(a == 255 ? c : a == 0 ? 0 : std::min<uint32_t>(255, (c * 255 + a / 2) / a));
  };
  return {un(w >> 16 & 0xFF), un(w >> 8 & 0xFF), un(w & 0xFF)};
}

}  // namespace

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

void rgb24::copy_to(const Image& img, unsigned char* data, int stride) {
  const Rgb* src = img.pixels().data();
  for (int y = 0; y < img.height(); ++y) {
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(y) * stride);
    for (int x = 0; x < img.width(); ++x) row[x] = pack(*src++);
  }
}

void rgb24::copy_from(const unsigned char* data, int stride, bool with_alpha, Image& img) {
  for (int y = 0; y < img.height(); ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
    for (int x = 0; x < img.width(); ++x) img.set(x, y, unpack(row[x], with_alpha));
  }
}

// ---- PNG files ----------------------------------------------------------

void write_png(const Image& img, const std::string& path) {
  if (img.width() == 0 || img.height() == 0)
    throw std::runtime_error("cannot write '" + path + "': empty image " + std::to_string(img.width()) + "x" +
                             std::to_string(img.height()));
  Surface s(cairo_image_surface_create(CAIRO_FORMAT_RGB24, img.width(), img.height()));
  if (cairo_surface_status(s.get()) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("cannot write '" + path + "': " + std::to_string(img.width()) + "x" +
                             std::to_string(img.height()) + " image: " +
                             cairo_status_to_string(cairo_surface_status(s.get())));
  cairo_surface_flush(s.get());
  rgb24::copy_to(img, cairo_image_surface_get_data(s.get()), cairo_image_surface_get_stride(s.get()));
  cairo_surface_mark_dirty(s.get());
  core::AtomicWrite out(path);  // removes the temp file unless committed
  std::FILE* f = std::fopen(out.temp().c_str(), "wb");
  if (f == nullptr)
    throw std::runtime_error("cannot write '" + path + "': cannot create '" + out.temp() + "': " +
                             std::strerror(errno));
  Writer w{f};
  const cairo_status_t st = cairo_surface_write_to_png_stream(s.get(), write_chunk, &w);
  int io_errno = errno;
  bool io_ok = std::fflush(f) == 0 && std::ferror(f) == 0;
  if (!io_ok) io_errno = errno;
  if (std::fclose(f) != 0 && io_ok) io_ok = false, io_errno = errno;
  if (st == CAIRO_STATUS_WRITE_ERROR || !io_ok)
    throw std::runtime_error("cannot write '" + path + "': " + std::strerror(io_errno));
  if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error("cannot write '" + path + "': cairo: " +
                                                           cairo_status_to_string(st));
  out.commit();
}

Image read_png(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  const std::string bytes{std::istreambuf_iterator<char>(f), {}};
  if (f.bad()) throw std::runtime_error("cannot read '" + path + "': read error");
  if (bytes.size() < sizeof kSignature || std::memcmp(bytes.data(), kSignature, sizeof kSignature) != 0)
    throw std::runtime_error("cannot read '" + path + "': not a PNG file");
  // The first chunk must be IHDR; its size is checked before cairo allocates.
  if (bytes.size() < 24) throw std::runtime_error("cannot read '" + path + "': truncated PNG file (no header)");
  if (bytes.compare(12, 4, "IHDR") != 0)
    throw std::runtime_error("cannot read '" + path + "': damaged PNG file (the first chunk is not IHDR)");
  const uint32_t width = big_endian_u32(bytes, 16), height = big_endian_u32(bytes, 20);
  if (width == 0 || height == 0 || width > kMaxSide || height > kMaxSide || uint64_t{width} * height > kMaxPixels)
    throw std::runtime_error("cannot read '" + path + "': PNG image of " + std::to_string(width) + "x" +
                             std::to_string(height) + " pixels is empty or too large");

  Reader r{&bytes};
  Surface s(cairo_image_surface_create_from_png_stream(read_chunk, &r));
  const cairo_status_t st = cairo_surface_status(s.get());
  if (st != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("cannot read '" + path + "': " + (r.ran_out ? "truncated" : "damaged") +
                             " PNG file (cairo: " + cairo_status_to_string(st) + ")");
  const cairo_format_t format = cairo_image_surface_get_format(s.get());
  if (format != CAIRO_FORMAT_ARGB32 && format != CAIRO_FORMAT_RGB24)
    throw std::runtime_error("cannot read '" + path + "': unsupported pixel format (cairo format " +
                             std::to_string(static_cast<int>(format)) + ")");
  cairo_surface_flush(s.get());
  const int w = cairo_image_surface_get_width(s.get()), h = cairo_image_surface_get_height(s.get());
  Image img(w, h);
  rgb24::copy_from(cairo_image_surface_get_data(s.get()), cairo_image_surface_get_stride(s.get()),
                   format == CAIRO_FORMAT_ARGB32, img);
  return img;
}

}  // namespace roctomap
