// The per-day ground-truth map: majority labels per cell, the "do not care"
// rules, poses applied, and a lossless round trip through its file.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <filesystem>

#include "common/data_testing.hpp"
#include "data/point_cloud_io.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"
#include "mapping/ground_truth.hpp"
#include "core/classes.hpp"

namespace fs = std::filesystem;
using namespace roctomap;

namespace {

struct LabelledPoint {
  float x, y, z;
  uint32_t semantic;
};

// A sequence "01" of the given scans (sensor frame) and poses.
fs::path write_day(const std::string& name, const std::vector<std::vector<LabelledPoint>>& scans,
                   const std::vector<data::Pose>& poses) {
  const fs::path root = fs::temp_directory_path() / ("roctomap_gt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path seq = root / "sequences" / "01";
  fs::create_directories(seq / "velodyne");
  fs::create_directories(seq / "labels");
  std::vector<double> times;
  for (size_t i = 0; i < scans.size(); ++i) {
    data::Scan s;
    std::vector<uint32_t> sem;
    for (const auto& p : scans[i]) {
      s.xyz.insert(s.xyz.end(), {p.x, p.y, p.z});
      sem.push_back(p.semantic);
    }
    char stem[32];
    std::snprintf(stem, sizeof stem, "%06zu", i);
    data::write_velodyne_bin((seq / "velodyne" / (std::string(stem) + ".bin")).string(), s);
    data::write_label_file((seq / "labels" / (std::string(stem) + ".label")).string(), sem, {});
    times.push_back(0.1 * i);
  }
  data::write_poses((seq / "poses.txt").string(), poses);
  data::write_times((seq / "times.txt").string(), times);
  return root;
}

int32_t label_of(const mapping::GroundTruthMap& map, double x, double y, double z) {
  octomap::OcTree tree(map.resolution());
  const octomap::OcTreeKey k = tree.coordToKey(x, y, z);
  const uint16_t key[3] = {k[0], k[1], k[2]};
  return map.label_at(key);
}

}  // namespace

TEST(GroundTruth, MajorityAndDoNotCareRules) {
  // Cell centres at 0.4 m: 1.0, 3.0, 5.0 ... (keys floor(x / 0.4)).
  const std::vector<std::vector<LabelledPoint>> scans = {
      {{1.0f, 1.0f, 1.0f, 10}, {1.05f, 1.0f, 1.0f, 10}, {1.0f, 1.05f, 1.0f, 40},  // A: car 2, road 1
       {3.0f, 1.0f, 1.0f, 30},                                                     // B: person ...
       {5.0f, 1.0f, 1.0f, 10}, {5.05f, 1.0f, 1.0f, 50},                            // C: car 1, building 1
       {7.0f, 1.0f, 1.0f, 0},                                                      // D: unlabelled only
       {9.0f, 1.0f, 1.0f, 254}},                                                   // E: moving person ...
      {{1.0f, 1.0f, 1.05f, 10},                                                    // A: car 3 in all
       {3.0f, 1.05f, 1.0f, 252},                                                   // B: ... and a moving car
       {9.0f, 1.05f, 1.0f, 254}, {9.0f, 1.0f, 1.05f, 48}},                         // E: person 2, sidewalk 1
  };
  const fs::path root = write_day("rules", scans, {data::Pose::Identity(), data::Pose::Identity()});
  const auto seq = data::SemanticKittiSequence::open(root.string(), "01", data::default_semantickitti_class_map());
  const mapping::GroundTruthMap map = mapping::build_ground_truth(seq, {});
  EXPECT_EQ(map.cells().size(), 5u);
  EXPECT_EQ(label_of(map, 1, 1, 1), kCar) << "3 of 4 points are car";
  EXPECT_EQ(label_of(map, 3, 1, 1), kIgnoreLabel) << "a person and a moving car overlap";
  EXPECT_EQ(label_of(map, 5, 1, 1), kIgnoreLabel) << "1 car vs 1 building: no clear majority";
  EXPECT_EQ(label_of(map, 7, 1, 1), kIgnoreLabel) << "only unlabelled points";
  EXPECT_EQ(label_of(map, 9, 1, 1), kPedestrian) << "2 of 3 points are a (moving) person";
  EXPECT_EQ(label_of(map, 11, 1, 1), mapping::GroundTruthMap::kNoCell);

  // Round trip through the file, PLY and PCD.
  for (const char* ext : {".ply", ".pcd"}) {
    const std::string path = (root / (std::string("gt") + ext)).string();
    mapping::save_ground_truth(path, map);
    const mapping::GroundTruthMap back = mapping::load_ground_truth(path, 0.4);
    ASSERT_EQ(back.cells().size(), map.cells().size()) << ext;
    for (const auto& c : map.cells()) EXPECT_EQ(back.label_at(c.key), c.label) << ext;
    roctomap::testing::expect_data_error([&] { mapping::load_ground_truth(path, 0.2); }, path, "resolution");
    fs::remove(path + ".json");
    roctomap::testing::expect_data_error([&] { mapping::load_ground_truth(path); }, path + ".json", "missing");
  }
  fs::remove_all(root);
}

TEST(GroundTruth, ScansArePlacedWithTheirPoses) {
  // The same car point seen from two poses 10 m apart lands in one world cell.
  data::Pose moved = data::Pose::Identity();
  moved.translation() = Eigen::Vector3d(10, 0, 0);
  const fs::path root = write_day("poses", {{{21.0f, 1.0f, 1.0f, 10}}, {{11.0f, 1.0f, 1.0f, 10}}},
                                  {data::Pose::Identity(), moved});
  const auto seq = data::SemanticKittiSequence::open(root.string(), "01", data::default_semantickitti_class_map());
  const mapping::GroundTruthMap map = mapping::build_ground_truth(seq, {});
  ASSERT_EQ(map.cells().size(), 1u);
  EXPECT_EQ(map.cells()[0].points, 2u);
  EXPECT_EQ(label_of(map, 21, 1, 1), kCar);
  fs::remove_all(root);
}

TEST(GroundTruth, AnnotatedMapServesAsTheDaysLabels) {
  // Ground truth from scans, written out, then fed back as the day's
  // annotated map: the same cells, and scans labelled from it get the labels
  // of their cells.
  const std::vector<std::vector<LabelledPoint>> scans = {
      {{1.0f, 1.0f, 1.0f, 10}, {1.05f, 1.0f, 1.0f, 10}, {3.0f, 1.0f, 1.0f, 50}, {5.0f, 1.0f, 1.0f, 30}}};
  const fs::path root = write_day("annotation", scans, {data::Pose::Identity()});
  const auto seq = data::SemanticKittiSequence::open(root.string(), "01", data::default_semantickitti_class_map());
  const mapping::GroundTruthMap from_scans = mapping::build_ground_truth(seq, {});
  const std::string path = (root / "sequences" / "01" / "annotation.ply").string();
  EXPECT_EQ(mapping::find_annotation((root / "sequences" / "01").string()), "");
  mapping::save_ground_truth(path, from_scans);
  EXPECT_EQ(mapping::find_annotation((root / "sequences" / "01").string()), path);

  const mapping::GroundTruthMap from_annotation =
      mapping::ground_truth_from_annotation(data::read_point_cloud(path), {});
  ASSERT_EQ(from_annotation.cells().size(), from_scans.cells().size());
  for (const auto& c : from_scans.cells()) EXPECT_EQ(from_annotation.label_at(c.key), c.label);

  data::Scan scan = seq.scan(0);
  scan.label.clear();
  mapping::label_from_ground_truth(scan, seq.pose(0), from_annotation);
  EXPECT_EQ(scan.label, (std::vector<int32_t>{kCar, kCar, kBackground, kPedestrian}));
  // A point outside every annotated cell is "do not care".
  data::Scan far;
  far.xyz = {50.0f, 50.0f, 1.0f};
  mapping::label_from_ground_truth(far, data::Pose::Identity(), from_annotation);
  EXPECT_EQ(far.label, (std::vector<int32_t>{kIgnoreLabel}));
  fs::remove_all(root);
}
