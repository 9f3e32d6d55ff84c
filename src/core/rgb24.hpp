#pragma once
// Between an Image and cairo's image-surface layouts (CAIRO_FORMAT_RGB24 and
// premultiplied ARGB32: one native-endian uint32 per pixel, rows `stride`
// bytes apart). Used by core/image.cpp and core/canvas.cpp only.
#include <cstdint>

#include "core/image.hpp"

namespace roctomap::rgb24 {

inline uint32_t pack(Rgb c) { return uint32_t{0xFF} << 24 | uint32_t{c.r} << 16 | uint32_t{c.g} << 8 | c.b; }

// The image into a surface of the same size.
void copy_to(const Image& img, unsigned char* data, int stride);
// A surface of img's size into img; with_alpha: ARGB32, whose alpha is
// dropped (colours un-premultiplied), else RGB24 (the top byte is ignored).
void copy_from(const unsigned char* data, int stride, bool with_alpha, Image& img);

}  // namespace roctomap::rgb24
