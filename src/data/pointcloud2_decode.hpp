#pragma once
// The points of a sensor_msgs/PointCloud2 message, decoded from its layout
// (fields, point_step, row_step, endianness) and its data bytes: plain code
// without ROS, so the ROS bag reader (data/rosbag) and the fuzzer share it.
//
// Fields read (any numeric datatype, one value each):
//   x, y, z     required
//   intensity   optional (as stored: 0..1 for KITTI, 0..255 for most drivers)
//   ring        optional, an integer type (the laser's row)
//   time, t, timestamp, time_offset
//               optional per-point time: float types in seconds, integer
//               types in nanoseconds (Ouster's uint32 t), returned in seconds
// Other fields are skipped. Points with a non-finite coordinate (organized
// clouds mark "no return" with NaN) or at exactly (0, 0, 0) (drivers that
// mark it with zeros) are dropped and counted.
#include <cstdint>
#include <cstddef>
#include <string>
#include <vector>

namespace roctomap::data {

// sensor_msgs/PointField's datatype codes.
enum class PointFieldType : uint8_t { kInt8 = 1, kUint8 = 2, kInt16 = 3, kUint16 = 4, kInt32 = 5, kUint32 = 6, kFloat32 = 7, kFloat64 = 8 };

struct CloudField {
  std::string name;
  uint32_t offset = 0;  // bytes from the start of a point
  uint8_t datatype = 7; // PointFieldType
  uint32_t count = 1;
};

struct CloudLayout {
  uint32_t height = 1, width = 0;  // points = height * width
  uint32_t point_step = 0;         // bytes per point
  uint32_t row_step = 0;           // bytes per row (>= width * point_step)
  bool is_bigendian = false;
  std::vector<CloudField> fields;
};

struct DecodedCloud {
  std::vector<float> xyz;          // [n, 3] kept points
  std::vector<float> intensity;    // [n] or empty: no intensity field
  std::vector<uint16_t> ring;      // [n] or empty: no ring field
  std::vector<double> point_time;  // [n] or empty: no time field; seconds as stored (relative or absolute)
  size_t dropped = 0;              // points with a NaN/inf coordinate or at the origin
  size_t size() const { return xyz.size() / 3; }
};

// DataError naming `source` (e.g. "BAG: topic /points, message 12") for a
// cloud without x, y, z, a field that appears twice, has a count other than 1
// (x, y, z, intensity, ring, time), an unknown datatype or lies past
// point_step, a row_step shorter than width * point_step, or data shorter than
// height * row_step. `out`'s buffers are reused.
// (A pointer and size, not std::span: the ROS 1 reader includes this header
// and compiles as C++17, see data/rosbag/CMakeLists.txt.)
void decode_pointcloud2(const CloudLayout& layout, const uint8_t* data, size_t size, const std::string& source,
                        DecodedCloud& out);

// Bytes of one value of a datatype; 0 for an unknown code.
int point_field_size(uint8_t datatype);

}  // namespace roctomap::data
