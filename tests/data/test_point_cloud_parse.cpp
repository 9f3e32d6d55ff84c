// Our PCD / PLY readers against PCL's (the reference): files PCL writes in
// every encoding (PCD ascii, binary, binary_compressed; PLY ascii, binary),
// with x y z, labels, intensity and NaN points, read by both and compared
// value for value; then hand-made files PCL does not write (big-endian PLY,
// other elements and list properties, double and integer coordinates), and
// damaged files, each refused with a message naming the file.
#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/data_testing.hpp"
#include "data/lzf.hpp"
#include "data/point_cloud_parse.hpp"

namespace fs = std::filesystem;
using namespace roctomap::data;
using roctomap::testing::expect_data_error;

namespace {

class PointCloudParse : public ::testing::Test {
 protected:
  void SetUp() override {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // the reference's warnings
    dir = fs::temp_directory_path() / ("roctomap_test_point_cloud_parse_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-80.f, 80.f);
    cloud.resize(300);
    for (size_t i = 0; i < cloud.size(); ++i) {
      auto& p = cloud[i];
      p.x = u(rng);
      p.y = u(rng);
      p.z = 0.05f * u(rng);
      p.intensity = 0.01f * std::abs(u(rng));
      if (i % 37 == 5) p.x = std::numeric_limits<float>::quiet_NaN();
    }
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  void write(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
  }

  fs::path dir;
  pcl::PointCloud<pcl::PointXYZI> cloud;
};

void expect_same_float(float a, float b, size_t i, const char* what) {
  if (std::isnan(a) || std::isnan(b)) EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << what << " of point " << i;
  else EXPECT_EQ(a, b) << what << " of point " << i;
}

// Our parse of `file` equals PCL's load of it, field by field.
void expect_as_pcl(const std::string& file, bool intensity, bool label) {
  pcl::PCLPointCloud2 blob;
  const bool ply = file.size() > 4 && file.substr(file.size() - 4) == ".ply";
  ASSERT_GE(ply ? pcl::io::loadPLYFile(file, blob) : pcl::io::loadPCDFile(file, blob), 0) << file;
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2(blob, xyz);
  const ParsedCloud ours = ply ? parse_ply(file) : parse_pcd(file);
  ASSERT_EQ(ours.points, xyz.size()) << file;
  ASSERT_EQ(ours.xyz.size(), 3 * xyz.size());
  for (size_t i = 0; i < xyz.size(); ++i) {
    expect_same_float(ours.xyz[3 * i], xyz[i].x, i, "x");
    expect_same_float(ours.xyz[3 * i + 1], xyz[i].y, i, "y");
    expect_same_float(ours.xyz[3 * i + 2], xyz[i].z, i, "z");
  }
  EXPECT_EQ(ours.intensity.empty(), !intensity) << file;
  if (intensity) {
    pcl::PointCloud<pcl::PointXYZI> c;
    pcl::fromPCLPointCloud2(blob, c);
    for (size_t i = 0; i < c.size(); ++i) expect_same_float(ours.intensity[i], c[i].intensity, i, "intensity");
  }
  EXPECT_EQ(ours.label.empty(), !label) << file;
  if (label) {
    pcl::PointCloud<pcl::PointXYZL> c;
    pcl::fromPCLPointCloud2(blob, c);
    for (size_t i = 0; i < c.size(); ++i) EXPECT_EQ(ours.label[i], c[i].label) << "label of point " << i;
  }
}

}  // namespace

TEST_F(PointCloudParse, PcdAsPclReadsItInEveryEncoding) {
  pcl::PointCloud<pcl::PointXYZL> labelled;
  pcl::PointCloud<pcl::PointXYZ> plain;
  for (size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointXYZL p;
    p.x = cloud[i].x, p.y = cloud[i].y, p.z = cloud[i].z;
    p.label = i % 7 == 0 ? 0xFFFFFFFFu : static_cast<uint32_t>(i % 4) | (static_cast<uint32_t>(i) << 16);
    labelled.push_back(p);
    plain.push_back(pcl::PointXYZ(cloud[i].x, cloud[i].y, cloud[i].z));
  }
  pcl::PCDWriter w;
  const std::string a = path("a.pcd"), b = path("b.pcd"), c = path("c.pcd");
  ASSERT_EQ(w.writeASCII(a, cloud, 9), 0);
  ASSERT_EQ(w.writeBinary(b, cloud), 0);
  ASSERT_EQ(w.writeBinaryCompressed(c, cloud), 0);
  for (const auto& f : {a, b, c}) expect_as_pcl(f, true, false);
  ASSERT_EQ(w.writeASCII(a, labelled, 9), 0);
  ASSERT_EQ(w.writeBinary(b, labelled), 0);
  ASSERT_EQ(w.writeBinaryCompressed(c, labelled), 0);
  for (const auto& f : {a, b, c}) expect_as_pcl(f, false, true);
  ASSERT_EQ(w.writeBinaryCompressed(c, plain), 0);
  expect_as_pcl(c, false, false);
  // An organised cloud (WIDTH x HEIGHT).
  pcl::PointCloud<pcl::PointXYZ> grid(20, 15);
  for (size_t i = 0; i < grid.size(); ++i) grid[i] = plain[i];
  ASSERT_EQ(w.writeBinary(b, grid), 0);
  expect_as_pcl(b, false, false);
}

TEST_F(PointCloudParse, PlyAsPclReadsIt) {
  pcl::PLYWriter w;
  const std::string a = path("a.ply"), b = path("b.ply");
  ASSERT_EQ(w.write(a, cloud, false), 0);  // ascii
  ASSERT_EQ(w.write(b, cloud, true), 0);   // binary (little-endian)
  for (const auto& f : {a, b}) expect_as_pcl(f, true, false);
}

TEST_F(PointCloudParse, HandMadePlyVariants) {
  // Big-endian doubles, a face element before the vertices, a list property
  // among them, an int label, CRLF line ends.
  std::string h =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\nelement face 2\r\n"
      "property list uchar int vertex_indices\r\nelement vertex 3\r\nproperty double x\r\nproperty double y\r\n"
      "property double z\r\nproperty list uchar float normals\r\nproperty int label\r\nend_header\r\n";
  auto be = [&h](const void* v, size_t n) {
    const auto* b = static_cast<const char*>(v);
    for (size_t k = n; k-- > 0;) h.push_back(b[k]);
  };
  for (int f = 0; f < 2; ++f) {
    h.push_back(3);
    for (int32_t k = 0; k < 3; ++k) be(&k, 4);
  }
  for (int i = 0; i < 3; ++i) {
    for (double v : {1.5 * i, -2.25 * i, 0.125}) be(&v, 8);
    h.push_back(static_cast<char>(i));  // i normals
    for (int k = 0; k < i; ++k) {
      const float n = 1.0f;
      be(&n, 4);
    }
    const int32_t label = i - 1;
    be(&label, 4);
  }
  write("be.ply", h);
  const ParsedCloud c = parse_ply(path("be.ply"));
  ASSERT_EQ(c.points, 3u);
  EXPECT_EQ(c.xyz, (std::vector<float>{0, 0, 0.125f, 1.5f, -2.25f, 0.125f, 3.0f, -4.5f, 0.125f}));
  EXPECT_EQ(c.label, (std::vector<uint32_t>{0xFFFFFFFFu, 0, 1}));
  EXPECT_TRUE(c.intensity.empty());

  // ascii with integer coordinates and a comment.
  write("int.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty short x\nproperty short y\nproperty short z\n"
                   "property uchar intensity\nend_header\n1 2 3 200\n-4 5 -6 7\n");
  const ParsedCloud d = parse_ply(path("int.ply"));
  EXPECT_EQ(d.xyz, (std::vector<float>{1, 2, 3, -4, 5, -6}));
  EXPECT_EQ(d.intensity, (std::vector<float>{200, 7}));
}

TEST_F(PointCloudParse, DamagedFilesAreRefusedNamingTheFile) {
  pcl::PCDWriter w;
  ASSERT_EQ(w.writeBinary(path("good.pcd"), cloud), 0);
  ASSERT_EQ(w.writeBinaryCompressed(path("good_c.pcd"), cloud), 0);
  std::ifstream in(path("good.pcd"), std::ios::binary);
  const std::string good{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::ifstream inc(path("good_c.pcd"), std::ios::binary);
  const std::string good_c{std::istreambuf_iterator<char>(inc), std::istreambuf_iterator<char>()};
  const size_t data = good.find("DATA binary\n") + 12, data_c = good_c.find("DATA binary_compressed\n") + 23;

  auto refused = [&](const std::string& name, const std::string& bytes, const std::string& why) {
    write(name, bytes);
    const bool ply = name.substr(name.size() - 4) == ".ply";
    expect_data_error([&] { ply ? parse_ply(path(name)) : parse_pcd(path(name)); }, path(name), why);
  };
  refused("short.pcd", good.substr(0, good.size() - 3), "shorter than 300 points");
  refused("nodata.pcd", good.substr(0, data - 12), "no DATA line");
  std::string huge = good;
  huge.replace(huge.find("WIDTH 300"), 9, "WIDTH 4000000000");
  huge.replace(huge.find("POINTS 300"), 10, "POINTS 4000000000");
  refused("huge.pcd", huge, "shorter than 4000000000 points");
  std::string fields = good;
  fields.replace(fields.find("SIZE 4 4 4 4"), 12, "SIZE 4 4 4");
  refused("fields.pcd", fields, "one entry per field");
  std::string noxyz = good;
  noxyz.replace(noxyz.find("FIELDS x y z"), 12, "FIELDS a y z");
  refused("noxyz.pcd", noxyz, "no x, y, z fields");
  std::string lzf = good_c;
  for (size_t k = data_c + 8; k < lzf.size(); k += 5) lzf[k] = static_cast<char>(0xff);
  refused("lzf.pcd", lzf, "do not decompress");
  refused("lzfshort.pcd", good_c.substr(0, data_c + 20), "shorter than its size header");
  refused("ascii.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n4 five 6\n",
          "the value 'five' for field 'y'");
  refused("ascii_few.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nDATA ascii\n1 2 3\n", "hold 1 of 3 points");
  refused("type.pcd", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA binary\n", "type 'F' of size 2");
  refused("twice.pcd", "FIELDS x y x\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary\n", "'x' appears twice");
  refused("label.pcd", "FIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nDATA ascii\n1 2 3 0.5\n",
          "not a 32-bit integer");

  const std::string ply_head = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n"
                               "property float x\nproperty float y\nproperty float z\nend_header\n";
  refused("huge.ply", ply_head + std::string(12, '\0'), "shorter than 1000000000 vertices");
  refused("nofmt.ply", "ply\nelement vertex 0\nproperty float x\nend_header\n", "no format line");
  refused("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header");
  refused("list.ply",
          "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int idx\nelement vertex 1\n"
          "property float x\nproperty float y\nproperty float z\nend_header\n\x05\x01",
          "end early (list idx)");
  refused("empty_el.ply", "ply\nformat ascii 1.0\nelement junk 999999999\nelement vertex 0\nproperty float x\nend_header\n",
          "has no properties");
  refused("novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nproperty float x\nend_header\n", "no vertex element");
}

TEST_F(PointCloudParse, PlyVertexTableByName) {
  // Binary little-endian: float x, uint n, double t; two vertices, then 3 bytes.
  std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty uint n\n"
                    "property double t\nend_header\n";
  auto put = [&](const auto& v) { bin.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(1.5f), put(uint32_t{4000000000u}), put(0.1), put(-2.0f), put(uint32_t{7}), put(1e300);
  write("table.ply", bin + "abc");
  const PlyVertexTable t = parse_ply_vertex_table(path("table.ply"));
  EXPECT_EQ(t.format, "binary_little_endian");
  EXPECT_EQ(t.elements, std::vector<std::string>{"vertex"});
  ASSERT_EQ(t.properties, (std::vector<std::string>{"x", "n", "t"}));
  EXPECT_FALSE(t.has_list);
  ASSERT_EQ(t.count, 2u);
  EXPECT_EQ(t.find("t"), 2);
  EXPECT_EQ(t.find("y"), -1);
  EXPECT_EQ(t.at(0, 0), 1.5);
  EXPECT_EQ(t.at(0, 1), 4000000000.0);
  EXPECT_EQ(t.at(0, 2), 0.1);
  EXPECT_EQ(t.at(1, 0), -2.0);
  EXPECT_EQ(t.at(1, 1), 7.0);
  EXPECT_EQ(t.at(1, 2), 1e300);
  EXPECT_EQ(t.trailing_bytes, 3u);
  write("short_table.ply", bin.substr(0, bin.size() - 1));
  expect_data_error([&] { parse_ply_vertex_table(path("short_table.ply")); }, path("short_table.ply"), "truncated");

  // ascii with a face element (lists) before the vertices; no x, y, z needed.
  write("ascii_table.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int idx\nelement vertex 1\n"
                           "property int label\nproperty list uchar float w\nend_header\n3 0 1 2\n-5 2 0.5 0.25\n");
  const PlyVertexTable a = parse_ply_vertex_table(path("ascii_table.ply"));
  EXPECT_EQ(a.elements, (std::vector<std::string>{"face", "vertex"}));
  EXPECT_TRUE(a.has_list);
  ASSERT_EQ(a.count, 1u);
  EXPECT_EQ(a.at(0, 0), -5.0);
  EXPECT_EQ(a.at(0, 1), 0.0);  // a list's column
  write("text.ply", "hello\n");
  expect_data_error([&] { parse_ply_vertex_table(path("text.ply")); }, path("text.ply"), "not a PLY file");
}

TEST(Lzf, DecompressesLiteralsAndOverlappingBackReferences) {
  // "abcabcabcabc": literals "abc", then a back reference of 9 at distance 3.
  const uint8_t in[] = {2, 'a', 'b', 'c', static_cast<uint8_t>((7 << 5) | 0), 0, 2};
  uint8_t out[12];
  ASSERT_TRUE(lzf_decompress(in, sizeof in, out, sizeof out));
  EXPECT_EQ(std::string(reinterpret_cast<char*>(out), 12), "abcabcabcabc");
  uint8_t small[11];
  EXPECT_FALSE(lzf_decompress(in, sizeof in, small, sizeof small));  // more than the output holds
  const uint8_t far[] = {0, 'a', static_cast<uint8_t>(1 << 5), 5};  // distance 6 before the start
  uint8_t o2[4];
  EXPECT_FALSE(lzf_decompress(far, sizeof far, o2, sizeof o2));
}
