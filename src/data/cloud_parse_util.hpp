#pragma once
// What the PCD and PLY readers share (pcd_parse.cpp, ply_parse.cpp): the
// value types and their conversion to double, ASCII tokens and lines, and the
// sink that takes the fields a point cloud needs. Internal to src/data.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "data/point_cloud_parse.hpp"
#include "data/types.hpp"

namespace roctomap::data::cloud_parse {

constexpr uint64_t kMaxPoints = uint64_t{1} << 32;
constexpr uint64_t kMaxCount = 4096;  // values of one PCD field per point
constexpr size_t kMaxFields = 256;

enum class Kind { kSigned, kUnsigned, kFloat };

struct Scalar {
  Kind kind = Kind::kFloat;
  int size = 4;  // bytes
};

// The whole file; DataError when it cannot be opened or read.
std::string read_file(const std::string& path);

// One value at p (size bytes, swapped for big-endian files) as double.
double value_at(const uint8_t* p, Scalar t, bool swap);

// A label value as uint32 (int32 -1 is 0xFFFFFFFF); false outside
// [-2^31, 2^32) or not an integer.
bool label_of(double v, uint32_t* out);

// An ASCII token as double: floats (nan and inf included) or integers.
bool parse_token(std::string_view tok, Kind kind, double* out);

// Reads lines from a byte buffer.
struct Lines {
  const std::string& bytes;
  size_t pos = 0;
  bool next(std::string_view* line);
};

// The tokens of a line, separated by spaces and tabs.
std::vector<std::string_view> split(std::string_view s);
bool parse_u64(std::string_view s, uint64_t* out);
// At most 40 characters of s, for messages.
std::string clip(std::string_view s);

// Where the fields we read sit among a point's values; -1 absent.
struct Wanted {
  int x = -1, y = -1, z = -1, intensity = -1, label = -1;
  void take(const std::string& path, std::string_view name, int index, uint64_t count) {
    int* slot = name == "x" ? &x : name == "y" ? &y : name == "z" ? &z : name == "intensity" ? &intensity
                : name == "label" ? &label : nullptr;
    if (!slot) return;
    if (*slot >= 0) throw DataError(path, "field '" + std::string(name) + "' appears twice");
    if (count != 1) throw DataError(path, "field '" + std::string(name) + "' has " + std::to_string(count) + " values per point, not 1");
    *slot = index;
  }
  void require_xyz(const std::string& path) const {
    if (x < 0 || y < 0 || z < 0) throw DataError(path, "point cloud has no x, y, z fields");
  }
};

// Appends one point's values: v[field index] for the wanted fields.
struct Sink {
  const std::string& path;
  ParsedCloud& cloud;
  const Wanted& w;
  void reserve(uint64_t n) {
    cloud.xyz.reserve(3 * n);
    if (w.intensity >= 0) cloud.intensity.reserve(n);
    if (w.label >= 0) cloud.label.reserve(n);
  }
  template <class Get>
  void add(Get&& get) {
    const size_t i = cloud.points++;
    cloud.xyz.insert(cloud.xyz.end(), {static_cast<float>(get(w.x)), static_cast<float>(get(w.y)),
                                       static_cast<float>(get(w.z))});
    if (w.intensity >= 0) cloud.intensity.push_back(static_cast<float>(get(w.intensity)));
    if (w.label >= 0) {
      uint32_t l;
      if (!label_of(get(w.label), &l))
        throw DataError(path, "the label of point " + std::to_string(i) + " is not a 32-bit integer");
      cloud.label.push_back(l);
    }
  }
};

}  // namespace roctomap::data::cloud_parse
