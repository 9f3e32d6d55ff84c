#include "data/pointcloud2_decode.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "data/types.hpp"

namespace roctomap::data {
namespace {

struct Slot {
  int field = -1;  // index into layout.fields
  uint32_t offset = 0;
  uint8_t type = 0;
  bool found() const { return field >= 0; }
};

// One value at p as double (unaligned, swapped when the cloud's byte order
// is not ours).
double read_value(const uint8_t* p, uint8_t type, bool swap) {
  uint8_t b[8];
  const int n = point_field_size(type);
  std::memcpy(b, p, static_cast<size_t>(n));
  if (swap)
    for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  switch (static_cast<PointFieldType>(type)) {
    case PointFieldType::kInt8: { int8_t v; std::memcpy(&v, b, 1); return v; }
    case PointFieldType::kUint8: return b[0];
    case PointFieldType::kInt16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case PointFieldType::kUint16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case PointFieldType::kInt32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case PointFieldType::kUint32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case PointFieldType::kFloat32: { float v; std::memcpy(&v, b, 4); return v; }
    case PointFieldType::kFloat64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0;
}

bool is_integer(uint8_t type) { return type >= 1 && type <= 6; }

}  // namespace

int point_field_size(uint8_t datatype) {
  switch (datatype) {
    case 1: case 2: return 1;
    case 3: case 4: return 2;
    case 5: case 6: case 7: return 4;
    case 8: return 8;
    default: return 0;
  }
}

void decode_pointcloud2(const CloudLayout& layout, const uint8_t* data, size_t size, const std::string& source,
                        DecodedCloud& out) {
  out.xyz.clear();
  out.intensity.clear();
  out.ring.clear();
  out.point_time.clear();
  out.dropped = 0;

  // Which fields we read, each checked against the point.
  Slot x, y, z, intensity, ring, time;
  for (size_t k = 0; k < layout.fields.size(); ++k) {
    const CloudField& f = layout.fields[k];
    const std::string& n = f.name;
    Slot* s = n == "x" ? &x : n == "y" ? &y : n == "z" ? &z : n == "intensity" ? &intensity : n == "ring" ? &ring
              : (n == "time" || n == "t" || n == "timestamp" || n == "time_offset") ? &time : nullptr;
    const int size = point_field_size(f.datatype);
    if (size == 0) {
      if (s) throw DataError(source, "field '" + n + "' has unknown datatype " + std::to_string(f.datatype));
      continue;  // a field we skip may be of a type we do not know
    }
    if (uint64_t{f.offset} + uint64_t{f.count} * static_cast<uint64_t>(size) > layout.point_step)
      throw DataError(source, "field '" + n + "' (offset " + std::to_string(f.offset) + ", " + std::to_string(f.count) + " x " +
                                  std::to_string(size) + " bytes) lies past point_step " + std::to_string(layout.point_step));
    if (!s) continue;
    if (s->found())
      throw DataError(source, time.found() && s == &time ? "two per-point time fields ('" + layout.fields[time.field].name + "', '" + n + "')"
                                                         : "field '" + n + "' appears twice");
    if (f.count != 1) throw DataError(source, "field '" + n + "' has " + std::to_string(f.count) + " values per point, not 1");
    if (s == &ring && !is_integer(f.datatype)) throw DataError(source, "field 'ring' is not an integer type");
    *s = {static_cast<int>(k), f.offset, f.datatype};
  }
  if (!x.found() || !y.found() || !z.found()) {
    std::string names;
    for (const CloudField& f : layout.fields) names += (names.empty() ? "" : ", ") + f.name;
    throw DataError(source, "point cloud has no x, y, z fields (fields: " + (names.empty() ? "none" : names) + ")");
  }

  // The rows against the bytes present.
  const uint64_t row_bytes = uint64_t{layout.width} * layout.point_step;
  if (layout.row_step < row_bytes)
    throw DataError(source, "row_step " + std::to_string(layout.row_step) + " is less than width * point_step = " +
                                std::to_string(row_bytes));
  const uint64_t need = uint64_t{layout.height} * layout.row_step;
  const uint64_t points = uint64_t{layout.height} * layout.width;
  if (points > 0 && size < need)
    throw DataError(source, "data has " + std::to_string(size) + " bytes, the layout (" + std::to_string(layout.height) +
                                " rows of " + std::to_string(layout.row_step) + ") needs " + std::to_string(need));

  const bool swap = layout.is_bigendian != (std::endian::native == std::endian::big);
  out.xyz.reserve(3 * points);
  if (intensity.found()) out.intensity.reserve(points);
  if (ring.found()) out.ring.reserve(points);
  if (time.found()) out.point_time.reserve(points);
  const double time_scale = time.found() && is_integer(time.type) ? 1e-9 : 1.0;
  for (uint64_t r = 0; r < layout.height; ++r)
    for (uint64_t c = 0; c < layout.width; ++c) {
      const uint8_t* p = data + r * layout.row_step + c * layout.point_step;
      const float px = static_cast<float>(read_value(p + x.offset, x.type, swap));
      const float py = static_cast<float>(read_value(p + y.offset, y.type, swap));
      const float pz = static_cast<float>(read_value(p + z.offset, z.type, swap));
      if (!std::isfinite(px) || !std::isfinite(py) || !std::isfinite(pz) || (px == 0 && py == 0 && pz == 0)) {
        ++out.dropped;
        continue;
      }
      out.xyz.insert(out.xyz.end(), {px, py, pz});
      if (intensity.found()) out.intensity.push_back(static_cast<float>(read_value(p + intensity.offset, intensity.type, swap)));
      if (ring.found()) {
        const double v = read_value(p + ring.offset, ring.type, swap);
        out.ring.push_back(v < 0 || v > 65535 ? uint16_t{65535} : static_cast<uint16_t>(v));
      }
      if (time.found()) out.point_time.push_back(read_value(p + time.offset, time.type, swap) * time_scale);
    }
}

}  // namespace roctomap::data
