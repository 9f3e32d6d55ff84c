// PointCloud2 decoding against clouds encoded by hand in the layouts real
// drivers publish (Velodyne, Ouster, float64, big-endian, organized with NaN).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>

#include "common/data_testing.hpp"
#include "data/pointcloud2_decode.hpp"

namespace roctomap::data {
namespace {

// Reference encoder: writes value v of `type` at p, in the cloud's byte order.
void put(uint8_t* p, uint8_t type, double v, bool big) {
  uint8_t b[8];
  const int n = point_field_size(type);
  switch (static_cast<PointFieldType>(type)) {
    case PointFieldType::kInt8: { int8_t x = static_cast<int8_t>(v); std::memcpy(b, &x, 1); break; }
    case PointFieldType::kUint8: { uint8_t x = static_cast<uint8_t>(v); std::memcpy(b, &x, 1); break; }
    case PointFieldType::kInt16: { int16_t x = static_cast<int16_t>(v); std::memcpy(b, &x, 2); break; }
    case PointFieldType::kUint16: { uint16_t x = static_cast<uint16_t>(v); std::memcpy(b, &x, 2); break; }
    case PointFieldType::kInt32: { int32_t x = static_cast<int32_t>(v); std::memcpy(b, &x, 4); break; }
    case PointFieldType::kUint32: { uint32_t x = static_cast<uint32_t>(v); std::memcpy(b, &x, 4); break; }
    case PointFieldType::kFloat32: { float x = static_cast<float>(v); std::memcpy(b, &x, 4); break; }
    case PointFieldType::kFloat64: std::memcpy(b, &v, 8); break;
  }
  if (big != (std::endian::native == std::endian::big))
    for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  std::memcpy(p, b, static_cast<size_t>(n));
}

// values[point][field] into a buffer of the layout (rows padded to row_step).
std::vector<uint8_t> encode(const CloudLayout& l, const std::vector<std::vector<double>>& values) {
  std::vector<uint8_t> data(static_cast<size_t>(l.height) * l.row_step, 0xAB);
  for (size_t i = 0; i < values.size(); ++i) {
    uint8_t* p = data.data() + (i / l.width) * l.row_step + (i % l.width) * l.point_step;
    for (size_t f = 0; f < l.fields.size(); ++f) put(p + l.fields[f].offset, l.fields[f].datatype, values[i][f], l.is_bigendian);
  }
  return data;
}

CloudLayout velodyne_layout(uint32_t n) {
  // velodyne_pointcloud: x y z intensity (float32), ring (uint16), time (float32), point_step 22
  return {1, n, 22, 22 * n, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"intensity", 12, 7, 1}, {"ring", 16, 4, 1}, {"time", 18, 7, 1}}};
}

TEST(PointCloud2Decode, VelodyneLayout) {
  const std::vector<std::vector<double>> v = {{1.5, -2.25, 0.5, 12, 3, -0.05}, {10, 20, -1.75, 255, 31, 0.0}};
  const CloudLayout l = velodyne_layout(2);
  const std::vector<uint8_t> data = encode(l, v);
  DecodedCloud c;
  decode_pointcloud2(l, data.data(), data.size(), "bag", c);
  ASSERT_EQ(c.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(c.xyz[3 * i + k], static_cast<float>(v[i][k])) << i << "," << k;
    EXPECT_EQ(c.intensity[i], static_cast<float>(v[i][3]));
    EXPECT_EQ(c.ring[i], static_cast<uint16_t>(v[i][4]));
    EXPECT_NEAR(c.point_time[i], v[i][5], 1e-7);
  }
  EXPECT_EQ(c.dropped, 0u);
}

TEST(PointCloud2Decode, OusterLayoutOrganizedWithPaddingAndNanlessZeros) {
  // ouster-ros: x y z (float32, then 4 pad bytes), intensity float32 at 16, t uint32 (ns) at 20,
  // reflectivity uint16 at 24, ring uint16 at 26, ambient uint16 at 28, range uint32 at 32; point_step 48;
  // organized 2 x 2 with a padded row; a zero point marks "no return".
  CloudLayout l{2, 2, 48, 100, false,
                {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"intensity", 16, 7, 1}, {"t", 20, 6, 1},
                 {"reflectivity", 24, 4, 1}, {"ring", 26, 4, 1}, {"ambient", 28, 4, 1}, {"range", 32, 6, 1}}};
  const std::vector<std::vector<double>> v = {{1, 2, 3, 100, 1000, 7, 0, 9, 3000},
                                              {0, 0, 0, 0, 2000, 0, 0, 0, 0},
                                              {-4, 5, -6, 50, 50000000, 8, 1, 9, 8000},
                                              {7, 8, 9, 25, 99999999, 9, 1, 9, 12000}};
  const std::vector<uint8_t> data = encode(l, v);
  DecodedCloud c;
  decode_pointcloud2(l, data.data(), data.size(), "bag", c);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.dropped, 1u);
  EXPECT_EQ(c.xyz[3], -4.0f);
  EXPECT_EQ(c.intensity[2], 25.0f);
  EXPECT_EQ(c.ring[1], 1);
  EXPECT_NEAR(c.point_time[1], 0.05, 1e-12);  // 50,000,000 ns
  EXPECT_NEAR(c.point_time[2], 0.099999999, 1e-12);
}

TEST(PointCloud2Decode, Float64BigEndianAndNaNDropped) {
  CloudLayout l{1, 3, 24, 72, true, {{"z", 16, 8, 1}, {"x", 0, 8, 1}, {"y", 8, 8, 1}}};  // fields in any order
  const double nan = std::nan("");
  const std::vector<std::vector<double>> v = {{3.0, 1.0, 2.0}, {nan, 1.0, 1.0}, {-0.125, 1e3, -7.5}};
  const std::vector<uint8_t> data = encode(l, v);
  DecodedCloud c;
  decode_pointcloud2(l, data.data(), data.size(), "bag", c);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.dropped, 1u);
  EXPECT_EQ(c.xyz[0], 1.0f);
  EXPECT_EQ(c.xyz[1], 2.0f);
  EXPECT_EQ(c.xyz[2], 3.0f);
  EXPECT_EQ(c.xyz[3], 1000.0f);
  EXPECT_EQ(c.xyz[4], -7.5f);
  EXPECT_EQ(c.xyz[5], -0.125f);
  EXPECT_TRUE(c.intensity.empty() && c.ring.empty() && c.point_time.empty());
}

TEST(PointCloud2Decode, IntegerCoordinatesAndEveryType) {
  for (uint8_t t = 1; t <= 8; ++t) {
    const int sz = point_field_size(t);
    CloudLayout l{1, 1, static_cast<uint32_t>(3 * sz), static_cast<uint32_t>(3 * sz), false,
                  {{"x", 0, t, 1}, {"y", static_cast<uint32_t>(sz), t, 1}, {"z", static_cast<uint32_t>(2 * sz), t, 1}}};
    const std::vector<uint8_t> data = encode(l, {{1, 2, 100}});
    DecodedCloud c;
    decode_pointcloud2(l, data.data(), data.size(), "bag", c);
    ASSERT_EQ(c.size(), 1u) << "type " << int(t);
    EXPECT_EQ(c.xyz[2], 100.0f) << "type " << int(t);
  }
}

TEST(PointCloud2Decode, BadLayoutsNameTheSourceAndProblem) {
  using testing::expect_data_error;
  DecodedCloud c;
  std::vector<uint8_t> data(64, 0);
  auto run = [&](CloudLayout l) { decode_pointcloud2(l, data.data(), data.size(), "rec.bag: topic /points, message 3", c); };
  expect_data_error([&] { run({1, 1, 12, 12, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"intensity", 8, 7, 1}}}); },
                    "rec.bag: topic /points, message 3", "no x, y, z fields (fields: x, y, intensity)");
  expect_data_error([&] { run({1, 1, 12, 12, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 10, 7, 1}}}); }, "message 3",
                    "field 'z' (offset 10, 1 x 4 bytes) lies past point_step 12");
  expect_data_error([&] { run({1, 1, 12, 12, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 9, 1}}}); }, "message 3",
                    "unknown datatype 9");
  expect_data_error([&] { run({1, 1, 16, 16, false, {{"x", 0, 7, 1}, {"x", 4, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}}); },
                    "message 3", "field 'x' appears twice");
  expect_data_error([&] { run({1, 1, 16, 16, false, {{"x", 0, 7, 2}, {"y", 8, 7, 1}, {"z", 12, 7, 1}}}); }, "message 3",
                    "2 values per point");
  expect_data_error([&] { run({1, 2, 12, 12, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}}); }, "message 3",
                    "row_step 12 is less than width * point_step = 24");
  expect_data_error([&] { run({2, 3, 12, 36, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}}); }, "message 3",
                    "data has 64 bytes, the layout (2 rows of 36) needs 72");
  expect_data_error([&] { run({1, 1, 16, 16, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"ring", 12, 7, 1}}}); },
                    "message 3", "'ring' is not an integer type");
  expect_data_error([&] { run({1, 1, 20, 20, false, {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"t", 12, 6, 1}, {"time", 16, 7, 1}}}); },
                    "message 3", "two per-point time fields ('t', 'time')");
}

TEST(PointCloud2Decode, EmptyCloudIsEmptyAndBuffersAreReused) {
  CloudLayout l = velodyne_layout(0);
  DecodedCloud c;
  c.xyz.assign(30, 1.0f);
  decode_pointcloud2(l, nullptr, 0, "bag", c);
  EXPECT_EQ(c.size(), 0u);
  EXPECT_TRUE(c.intensity.empty());
}

}  // namespace
}  // namespace roctomap::data
