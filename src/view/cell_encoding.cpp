#include "view/cell_encoding.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "core/classes.hpp"

namespace roctomap::view {
namespace {

static_assert(std::endian::native == std::endian::little, "the page reads little-endian arrays");

uint8_t quantise(double p) { return static_cast<uint8_t>(std::lround(std::clamp(p, 0.0, 1.0) * 255.0)); }

template <typename T>
void put(std::vector<uint8_t>& out, size_t offset, size_t i, T value) {
  std::memcpy(out.data() + offset + i * sizeof(T), &value, sizeof(T));
}

}  // namespace

double cells_time_base(const std::vector<PageCell>& cells) {
  double base = std::numeric_limits<double>::infinity();
  for (const PageCell& c : cells)
    if (std::isfinite(c.last_time)) base = std::min(base, c.last_time);
  return std::isfinite(base) ? base : 0.0;
}

std::vector<uint8_t> encode_cells(const std::vector<PageCell>& cells, double time_base) {
  const size_t n = cells.size();
  std::vector<uint8_t> out(kBytesPerCell * n);
  const size_t observations = 0, last_frame = 4 * n, last_time = 8 * n, keys = 12 * n, probs = 18 * n, labels = 22 * n,
               occupancy = 23 * n;
  for (size_t i = 0; i < n; ++i) {
    const PageCell& c = cells[i];
    if (c.label != kIgnoreLabel && (c.label < 0 || c.label >= kNumClasses))
      throw std::invalid_argument("map page: cell " + std::to_string(i) + " has label " + std::to_string(c.label) +
                                  ", not a class or 'do not care'");
    put(out, observations, i, static_cast<uint32_t>(std::clamp<int64_t>(c.observations, 0, UINT32_MAX)));
    put(out, last_frame, i,
        c.last_frame < 0 || c.last_frame > int64_t{UINT32_MAX} - 1 ? UINT32_MAX : static_cast<uint32_t>(c.last_frame));
    put(out, last_time, i,
        std::isfinite(c.last_time) ? static_cast<float>(c.last_time - time_base) : std::numeric_limits<float>::quiet_NaN());
    for (int a = 0; a < 3; ++a) put(out, keys, 3 * i + a, static_cast<uint16_t>(c.key[a]));
    for (int k = 0; k < kNumClasses; ++k) out[probs + 4 * i + k] = quantise(c.probs[k]);
    out[labels + i] = static_cast<uint8_t>(c.label == kIgnoreLabel ? kPageDoNotCare : c.label);
    out[occupancy + i] = quantise(c.occupancy);
  }
  return out;
}

std::vector<uint8_t> encode_path(const std::vector<Eigen::Vector3f>& path) {
  std::vector<uint8_t> out(12 * path.size());
  for (size_t i = 0; i < path.size(); ++i)
    for (int a = 0; a < 3; ++a) put(out, 0, 3 * i + a, path[i][a]);
  return out;
}

std::string base64_encode(const std::vector<uint8_t>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const uint32_t v = uint32_t{bytes[i]} << 16 | uint32_t{bytes[i + 1]} << 8 | bytes[i + 2];
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (const size_t rest = bytes.size() - i; rest > 0) {
    const uint32_t v = uint32_t{bytes[i]} << 16 | (rest == 2 ? uint32_t{bytes[i + 1]} << 8 : 0);
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace roctomap::view
