#pragma once
// KITTI's Velodyne scan files: float32 records (x, y, z, reflectance), little
// endian, no header. Used by KITTI object, KITTI raw and SemanticKITTI.
#include <span>
#include <string>

#include "data/types.hpp"

namespace roctomap::data {

// Reads a scan. Throws DataError naming the file for a missing or unreadable
// file, a size that is not a multiple of 16 bytes, or a NaN or infinite
// coordinate (with the point index). An empty file is an empty scan.
Scan read_velodyne_bin(const std::string& path);

// Writes a scan (reflectance 0 where the scan has none), atomically.
void write_velodyne_bin(const std::string& path, const Scan& scan);
// The same from the points xyz [n, 3] and their reflectances [n] (empty: 0).
void write_velodyne_bin(const std::string& path, std::span<const float> xyz, std::span<const float> intensity = {});

}  // namespace roctomap::data
