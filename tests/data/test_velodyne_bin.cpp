// Velodyne .bin scans: a write/read round trip, and every damaged file named
// in its error (truncated record, NaN and infinite coordinates, missing file).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "data/velodyne_bin.hpp"
#include "common/temp_dir_test.hpp"

namespace fs = std::filesystem;
using namespace roctomap::data;

namespace {

class VelodyneBinTest : public roctomap::testing::TempDirTest {
 protected:

  // Raw float32 records written as they are, damaged or not.
  void write_floats(const std::string& p, const std::vector<float>& v, size_t extra_bytes = 0) {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
    for (size_t i = 0; i < extra_bytes; ++i) f.put('\0');
  }

  // The message of the DataError that reading `p` throws ("" if none).
  static std::string read_error(const std::string& p) {
    try {
      read_velodyne_bin(p);
    } catch (const DataError& e) {
      return e.what();
    }
    return "";
  }

};

TEST_F(VelodyneBinTest, RoundTripKeepsEveryPointAndReflectance) {
  Scan s;
  s.xyz = {1.5f, -2.25f, 0.125f, 80.0f, 0.0f, -1.75f, -0.001f, 1e-6f, 3.0e4f};
  s.intensity = {0.0f, 0.5f, 1.0f};
  write_velodyne_bin(path("a.bin"), s);
  EXPECT_EQ(fs::file_size(path("a.bin")), 3u * 16u);
  const Scan r = read_velodyne_bin(path("a.bin"));
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.xyz, s.xyz);  // bit exact
  EXPECT_EQ(r.intensity, s.intensity);
}

TEST_F(VelodyneBinTest, ScanWithoutIntensityIsWrittenWithZeroReflectance) {
  Scan s;
  s.xyz = {1, 2, 3, 4, 5, 6};
  write_velodyne_bin(path("b.bin"), s);
  const Scan r = read_velodyne_bin(path("b.bin"));
  EXPECT_EQ(r.xyz, s.xyz);
  EXPECT_EQ(r.intensity, (std::vector<float>{0.0f, 0.0f}));
}

TEST_F(VelodyneBinTest, EmptyFileIsAnEmptyScan) {
  write_floats(path("empty.bin"), {});
  const Scan r = read_velodyne_bin(path("empty.bin"));
  EXPECT_EQ(r.size(), 0u);
  EXPECT_TRUE(r.xyz.empty());
}

TEST_F(VelodyneBinTest, SizeNotAMultipleOf16IsNamed) {
  for (size_t extra : {1u, 4u, 8u, 12u, 15u}) {
    const std::string p = path("cut" + std::to_string(extra) + ".bin");
    write_floats(p, {1, 2, 3, 0, 4, 5, 6, 0}, extra);
    const std::string msg = read_error(p);
    EXPECT_NE(msg.find(p), std::string::npos) << msg;
    EXPECT_NE(msg.find("multiple of 16"), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::to_string(32 + extra)), std::string::npos) << "the size in bytes: " << msg;
  }
}

TEST_F(VelodyneBinTest, NanAndInfiniteCoordinatesNameThePoint) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    int point, coord;
    float value;
  };
  for (const Case c : {Case{0, 0, nan}, Case{2, 1, inf}, Case{1, 2, -inf}, Case{3, 2, nan}}) {
    std::vector<float> v(4 * 4, 1.0f);
    v[4 * c.point + c.coord] = c.value;
    const std::string p = path("bad.bin");
    write_floats(p, v);
    const std::string msg = read_error(p);
    EXPECT_NE(msg.find(p), std::string::npos) << msg;
    EXPECT_NE(msg.find("point " + std::to_string(c.point)), std::string::npos) << msg;
  }
}

TEST_F(VelodyneBinTest, NanReflectanceIsNotACoordinateError) {
  write_floats(path("refl.bin"), {1, 2, 3, std::numeric_limits<float>::quiet_NaN()});
  EXPECT_EQ(read_velodyne_bin(path("refl.bin")).size(), 1u);
}

TEST_F(VelodyneBinTest, MissingFileIsNamed) {
  const std::string p = path("missing.bin");
  const std::string msg = read_error(p);
  EXPECT_NE(msg.find(p), std::string::npos) << msg;
}

}  // namespace
