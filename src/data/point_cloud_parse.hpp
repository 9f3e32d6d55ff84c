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
//
// PCD in pcd_parse.cpp, PLY in ply_parse.cpp (with parse_ply_vertex_table for
// PLY files that are not point clouds), their shared pieces in
// cloud_parse_util.*, PCD's LZF in lzf.*.
#include <cstdint>
#include <string>
#include <string_view>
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

// The vertex element of a PLY file as a table of its named properties, for
// PLY files that hold other things than a point cloud (the map's cells). The
// same checks as parse_ply but for the fields: no property is required.
struct PlyVertexTable {
  std::string format;                   // "ascii", "binary_little_endian" or "binary_big_endian"
  std::vector<std::string> elements;    // every element's name, in file order
  std::vector<std::string> properties;  // the vertex element's, in file order
  bool has_list = false;                // a list among them (its column holds 0)
  uint64_t count = 0;                   // vertices
  std::vector<double> values;           // [count, properties]: every value as double (exact up to 2^53)
  uint64_t trailing_bytes = 0;          // binary: bytes after the vertex element (later elements included)

  int find(std::string_view name) const;  // the property's column, -1 when absent
  double at(uint64_t i, int k) const { return values[i * properties.size() + k]; }
};
// DataError naming the file, as parse_ply ("corrupt PLY file: ...").
PlyVertexTable parse_ply_vertex_table(const std::string& path);

}  // namespace roctomap::data
