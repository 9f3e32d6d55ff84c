#include "data/velodyne_bin.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

#include "data/binary_file.hpp"

namespace roctomap::data {

Scan read_velodyne_bin(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) throw DataError(path, "cannot open scan file");
  const std::streamoff bytes = f.tellg();
  if (bytes < 0) throw DataError(path, "cannot read scan file");
  if (bytes % 16 != 0)
    throw DataError(path, "size " + std::to_string(bytes) +
                              " bytes is not a multiple of 16 (x, y, z, reflectance as float32): truncated or not a Velodyne scan");
  const size_t n = static_cast<size_t>(bytes / 16);
  std::vector<float> raw(4 * n);
  f.seekg(0);
  if (n > 0 && !f.read(reinterpret_cast<char*>(raw.data()), bytes)) throw DataError(path, "read failed");
  Scan s;
  s.xyz.resize(3 * n);
  s.intensity.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float* r = &raw[4 * i];
    if (!std::isfinite(r[0]) || !std::isfinite(r[1]) || !std::isfinite(r[2]))
      throw DataError(path, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
    s.xyz[3 * i] = r[0];
    s.xyz[3 * i + 1] = r[1];
    s.xyz[3 * i + 2] = r[2];
    s.intensity[i] = r[3];
  }
  return s;
}

void write_velodyne_bin(const std::string& path, std::span<const float> xyz, std::span<const float> intensity) {
  const size_t n = xyz.size() / 3;
  std::vector<float> raw(4 * n);
  for (size_t i = 0; i < n; ++i) {
    std::memcpy(&raw[4 * i], &xyz[3 * i], 3 * sizeof(float));
    raw[4 * i + 3] = intensity.size() == n ? intensity[i] : 0.0f;
  }
  write_binary_atomic(path, raw.data(), raw.size() * sizeof(float), "scan file");
}

void write_velodyne_bin(const std::string& path, const Scan& scan) {
  write_velodyne_bin(path, scan.xyz, scan.intensity);
}

}  // namespace roctomap::data
