// Exports of a predicted map: the cells PLY round trip and its refusals, the
// ColorOcTree read back through OctoMap's own reader, and the bird's-eye views
// (pixels compared against the same view without cells).
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>

#include <filesystem>
#include <iomanip>
#include <fstream>
#include <map>
#include <memory>
#include <tuple>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "mapping/map_export.hpp"
#include "core/classes.hpp"

using namespace roctomap;
using namespace roctomap::mapping;
namespace fs = std::filesystem;

namespace {

constexpr double kRes = 0.4;

CellView cell_at(double x, double y, double z, int label, int seed) {
  const octomap::OcTree tree(kRes);
  CellView c;
  c.key = tree.coordToKey(x, y, z);
  c.centre = Eigen::Vector3d(tree.keyToCoord(c.key[0]), tree.keyToCoord(c.key[1]), tree.keyToCoord(c.key[2]));
  c.label = label;
  for (int k = 0; k < kNumClasses; ++k) c.probs[k] = k == label ? 0.7f : 0.1f;
  c.occupancy = 0.5f + 0.01f * static_cast<float>(seed);
  c.last_time = 7 * 86400.0 + 32400.123456 + seed;
  c.last_frame = 100000 + seed;
  c.observations = 3 * seed + 1;
  return c;
}

std::vector<CellView> some_cells() {
  return {cell_at(0.1, 0.1, 0.1, kBackground, 0), cell_at(-12.3, 40.7, 1.5, kCar, 1),
          cell_at(3.9, -8.2, -0.3, kPedestrian, 2), cell_at(101.0, -55.5, 3.3, kCyclist, 3)};
}

void expect_same_cells(const std::vector<CellView>& got, const std::vector<CellView>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].key, want[i].key) << "cell " << i;
    for (int d = 0; d < 3; ++d) EXPECT_EQ(got[i].centre[d], want[i].centre[d]) << "cell " << i << " axis " << d << std::setprecision(17) << " got " << got[i].centre[d] << " want " << want[i].centre[d];
    EXPECT_EQ(got[i].label, want[i].label) << "cell " << i;
    EXPECT_EQ(got[i].probs, want[i].probs) << "cell " << i;
    EXPECT_EQ(got[i].occupancy, want[i].occupancy) << "cell " << i;
    EXPECT_EQ(got[i].last_time, want[i].last_time) << "cell " << i;
    EXPECT_EQ(got[i].last_frame, want[i].last_frame) << "cell " << i;
    EXPECT_EQ(got[i].observations, want[i].observations) << "cell " << i;
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// Pixels where `a` and `b` differ, per colour of `a`.
std::map<std::tuple<int, int, int>, int> changed_pixels(const Image& a, const Image& b) {
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  std::map<std::tuple<int, int, int>, int> n;
  for (size_t i = 0; i < a.pixels().size() && i < b.pixels().size(); ++i)
    if (!(a.pixels()[i] == b.pixels()[i])) ++n[{a.pixels()[i].r, a.pixels()[i].g, a.pixels()[i].b}];
  return n;
}

std::tuple<int, int, int> rgb(Rgb c) { return {c.r, c.g, c.b}; }

}  // namespace

class MapExportTest : public roctomap::testing::TempDirTest {};

TEST_F(MapExportTest, CellsPlyRoundTrip) {
  const std::vector<CellView> cells = some_cells();
  write_cells_ply(path("cells.ply"), cells, kRes);
  double res = 0;
  expect_same_cells(read_cells_ply(path("cells.ply"), &res), cells);
  EXPECT_EQ(res, kRes);
  // The header is plain PLY: other tools see the fields by name.
  std::ifstream f(path("cells.ply"));
  std::string head((std::istreambuf_iterator<char>(f)), {});
  EXPECT_NE(head.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(head.find("element vertex 4\n"), std::string::npos);
  EXPECT_NE(head.find("property float p_pedestrian\n"), std::string::npos);
  EXPECT_TRUE(fs::exists(path("cells.ply.json")));
}

TEST_F(MapExportTest, EmptyCellsRoundTrip) {
  write_cells_ply(path("empty.ply"), {}, 0.2);
  double res = 0;
  EXPECT_TRUE(read_cells_ply(path("empty.ply"), &res).empty());
  EXPECT_EQ(res, 0.2);
}

TEST_F(MapExportTest, CellsPlyRefusesBadFiles) {
  using roctomap::testing::expect_data_error;
  write_cells_ply(path("cells.ply"), some_cells(), kRes);
  const auto size = fs::file_size(path("cells.ply"));

  fs::copy_file(path("cells.ply"), path("short.ply"));
  fs::copy_file(path("cells.ply.json"), path("short.ply.json"));
  fs::resize_file(path("short.ply"), size - 10);
  expect_data_error([&] { read_cells_ply(path("short.ply"), nullptr); }, path("short.ply"), "truncated");

  fs::copy_file(path("cells.ply"), path("long.ply"));
  fs::copy_file(path("cells.ply.json"), path("long.ply.json"));
  std::ofstream(path("long.ply"), std::ios::app) << "xx";
  expect_data_error([&] { read_cells_ply(path("long.ply"), nullptr); }, path("long.ply"), "trailing bytes");

  fs::copy_file(path("cells.ply"), path("noside.ply"));
  expect_data_error([&] { read_cells_ply(path("noside.ply"), nullptr); }, path("noside.ply.json"), "missing");

  fs::copy_file(path("cells.ply.json"), path("text.ply.json"));
  write_text(path("text.ply"), "hello\n");
  expect_data_error([&] { read_cells_ply(path("text.ply"), nullptr); }, path("text.ply"), "not a PLY file");

  fs::copy_file(path("cells.ply.json"), path("ascii.ply.json"));
  write_text(path("ascii.ply"), "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n");
  expect_data_error([&] { read_cells_ply(path("ascii.ply"), nullptr); }, path("ascii.ply"), "unsupported PLY format");

  // A labelled point cloud (e.g. a ground-truth file) is not a cells file.
  fs::copy_file(path("cells.ply.json"), path("points.ply.json"));
  write_text(path("points.ply"),
             "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
             "property float z\nproperty uint label\nend_header\n");
  expect_data_error([&] { read_cells_ply(path("points.ply"), nullptr); }, path("points.ply"), "no property 'p_background'");

  fs::copy_file(path("cells.ply.json"), path("mesh.ply.json"));
  write_text(path("mesh.ply"),
             "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nelement face 0\n"
             "property list uchar int vertex_indices\nend_header\n");
  expect_data_error([&] { read_cells_ply(path("mesh.ply"), nullptr); }, path("mesh.ply"), "unexpected element");

  // The same centres read at another resolution are off the grid.
  write_text(path("cells.ply.json"), R"({"resolution": 0.3})");
  expect_data_error([&] { read_cells_ply(path("cells.ply"), nullptr); }, path("cells.ply"), "not a cell centre");

  // Resolutions OctoMap cannot use (its keys overflow), and one that is not a number.
  for (const char* side : {R"({"resolution": 1e-300})", R"({"resolution": 1e300})", R"({"resolution": "0.4"})", "[]"}) {
    write_text(path("cells.ply.json"), side);
    expect_data_error([&] { read_cells_ply(path("cells.ply"), nullptr); }, path("cells.ply.json"), "resolution");
  }

  write_cells_ply(path("twice.ply"), {some_cells()[1], some_cells()[1]}, kRes);
  expect_data_error([&] { read_cells_ply(path("twice.ply"), nullptr); }, path("twice.ply"), "appears twice");
}

TEST_F(MapExportTest, ColorOctreeReadsBackWithClassColours) {
  std::vector<CellView> cells = some_cells();
  cells[0].occupancy = 0.3f;  // written occupied anyway (the upper clamp)
  write_color_octree(path("map.ot"), cells, kRes);
  std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(path("map.ot")));
  ASSERT_TRUE(tree);
  auto* color = dynamic_cast<octomap::ColorOcTree*>(tree.get());
  ASSERT_TRUE(color) << "tree type " << tree->getTreeType();
  EXPECT_DOUBLE_EQ(color->getResolution(), kRes);
  EXPECT_EQ(color->getNumLeafNodes(), cells.size());
  for (const CellView& c : cells) {
    const octomap::ColorOcTreeNode* node = color->search(c.key);
    ASSERT_TRUE(node) << "label " << c.label;
    EXPECT_TRUE(color->isNodeOccupied(node));
    const octomap::ColorOcTreeNode::Color col = node->getColor();
    const Rgb want = class_colour(c.label);
    EXPECT_EQ(col.r, want.r);
    EXPECT_EQ(col.g, want.g);
    EXPECT_EQ(col.b, want.b);
    const float p = static_cast<float>(node->getOccupancy());
    EXPECT_NEAR(p, c.occupancy > 0.5f ? c.occupancy : 0.971f, 1e-5f);
  }
}

TEST(MapBev, CellsDrawnAsSquaresObjectsOnTop) {
  MapBevView view;
  view.extent = Eigen::AlignedBox2d(Eigen::Vector2d(-10, -10), Eigen::Vector2d(10, 10));
  view.pixels_per_metre = 8;  // a 0.4 m cell is 3 x 3 pixels
  const std::vector<CellView> cells{cell_at(0.1, 0.1, 0.1, kCar, 0), cell_at(0.1, 0.1, 2.1, kBackground, 1),
                                    cell_at(5.1, 0.1, 0.1, kPedestrian, 2)};
  const Image with = render_cells_bev(cells, kRes, view, "day 08");
  const Image without = render_cells_bev({}, kRes, view, "day 08");
  const auto changed = changed_pixels(with, without);
  // The car lies under a background cell of the same column but is drawn on top.
  EXPECT_EQ(changed.size(), 2u);
  EXPECT_EQ(changed.count(rgb(class_colour(kCar))) ? changed.at(rgb(class_colour(kCar))) : 0, 9);
  EXPECT_EQ(changed.count(rgb(class_colour(kPedestrian))) ? changed.at(rgb(class_colour(kPedestrian))) : 0, 9);
  EXPECT_GE(with.width(), 160);
}

TEST_F(MapExportTest, PredictionBesideTruthWithErrors) {
  MapBevView view;
  view.extent = Eigen::AlignedBox2d(Eigen::Vector2d(-10, -10), Eigen::Vector2d(10, 10));
  GroundTruthMap gt(kRes);
  auto gt_of = [](const CellView& c, int label) { return GroundTruthCell{{c.key[0], c.key[1], c.key[2]}, label, 1}; };
  const CellView right = cell_at(0.1, 0.1, 0.1, kCar, 0), wrong = cell_at(5.1, 0.1, 0.1, kBackground, 1);
  gt.add(gt_of(right, kCar));
  gt.add(gt_of(wrong, kCyclist));
  const Image with = render_prediction_vs_truth({right, wrong}, gt, view, "day 08");
  const Image without = render_prediction_vs_truth({}, GroundTruthMap(kRes), view, "day 08");
  const auto changed = changed_pixels(with, without);
  // Prediction panel: car + background; truth panel: car + cyclist; errors panel: right + wrong.
  EXPECT_EQ(changed.at(rgb(class_colour(kCar))), 18);
  EXPECT_EQ(changed.at(rgb(class_colour(kBackground))), 9);
  EXPECT_EQ(changed.at(rgb(class_colour(kCyclist))), 9);
  EXPECT_EQ(changed.at({40, 170, 40}), 9);
  EXPECT_EQ(changed.at({220, 30, 30}), 9);
  EXPECT_EQ(changed.size(), 5u);
  EXPECT_GE(with.width(), 3 * 160);
  write_png(with, path("bev.png"));
  EXPECT_EQ(read_png(path("bev.png")).pixels(), with.pixels());
}
