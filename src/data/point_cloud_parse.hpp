#pragma once
// Our own strict readers of PCD (v0.7: DATA ascii, binary and
// binary_compressed) and PLY (format ascii, binary_little_endian and
// binary_big_endian) point clouds. PCL's readers (pcl::io::loadPCDFile,
// loadPLYFile) trust the header: fuzzing found out-of-bounds reads in the
// conversions after them and they allocate whatever count a header claims;
// these check every count against the bytes present before allocating, every
// field against the point, and every value as they read it (docs/DESIGN.md,
// "Point-cloud files"). tests/data/test_point_cloud_parse.cpp compares them
// with PCL's readers on files PCL writes.
//
// Fields read: x, y, z (required, any numeric type, one value each),
// intensity (optional, numeric) and label (optional, an integer type, its
// value as uint32: int32 -1 is 0xFFFFFFFF). Other fields and PLY elements
// other than "vertex" are skipped.
#include <cstdint>
#include <string>
#include <vector>

namespace roctomap::data {

struct ParsedCloud {
  size_t points = 0;
  std::vector<float> xyz;         // [points, 3], as stored (NaN included)
  std::vector<float> intensity;   // [points] or empty: no intensity field
  std::vector<uint32_t> label;    // [points] or empty: no label field
};

// DataError naming the file and what is wrong.
ParsedCloud parse_pcd(const std::string& path);
ParsedCloud parse_ply(const std::string& path);

// LZF decompression (the format of PCD's binary_compressed, liblzf's
// lzf_decompress): false when the input is corrupt or does not decompress to
// exactly out_size bytes.
bool lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size);

}  // namespace roctomap::data
