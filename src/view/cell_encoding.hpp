#pragma once
// The binary arrays the map page draws from, embedded in the HTML as base64.
// One blob per day of a panel, little-endian, struct of arrays, 24 bytes a cell:
//   uint32  observations [n]   (ground truth: labelled points in the cell)
//   uint32  last_frame   [n]   (0xFFFFFFFF: none)
//   float32 last_time    [n]   seconds after the day's time_base (NaN: none)
//   uint16  key          [n][3] OctoMap key; centre = (key - 32768 + 0.5) * resolution
//   uint8   probs        [n][4] class probabilities, round(255 p)
//   uint8   label        [n]   0-3 the classes, 4 "do not care"
//   uint8   occupancy    [n]   round(255 p)
// Each array starts at a multiple of its element size, so the page views the
// bytes as typed arrays without copying. The robot's path is float32 [m][3].
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>


namespace roctomap::view {

// A cell as the page shows it (the callers fill it from a map's cells or a
// ground truth).
struct PageCell {
  std::array<uint16_t, 3> key{};  // OctoMap key at the page's resolution
  int32_t label = 0;              // a class, or kIgnoreLabel ("do not care")
  std::array<float, 4> probs{};   // class probabilities
  float occupancy = 0;            // probability
  double last_time = NAN;         // seconds; NaN: none
  int64_t last_frame = -1;        // -1: none
  int64_t observations = 0;
};

inline constexpr size_t kBytesPerCell = 24;
inline constexpr int kPageDoNotCare = 4;  // the page's label of "do not care"

// The time the last_time values are relative to: the earliest finite one (0 when none).
double cells_time_base(const std::vector<PageCell>& cells);
// std::invalid_argument for a label outside the classes and "do not care".
std::vector<uint8_t> encode_cells(const std::vector<PageCell>& cells, double time_base);
std::vector<uint8_t> encode_path(const std::vector<Eigen::Vector3f>& path);

// RFC 4648 base64 with padding.
std::string base64_encode(const std::vector<uint8_t>& bytes);

}  // namespace roctomap::view
