// KITTI 3D object frames: the labels, boxes and points of the 30 real frames
// checked against the files themselves (object counts, point counts) and
// against the physics of the scene (the points inside each Car box form a
// car-sized cluster, pedestrians are tall), the label-to-lidar conversion
// against a hand-computed case, and every damaged input named in its error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "data/kitti_object.hpp"
#include "core/classes.hpp"
#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::data;

namespace {

const std::string& kTraining = roctomap::testing::kKittiTraining;

// The 30 real frames (16 full scans, 14 cropped to the camera's view), read
// once for the whole file.
const std::vector<KittiObjectFrame>& frames() {
  static const std::vector<KittiObjectFrame> all = [] {
    std::vector<KittiObjectFrame> v;
    for (int i : list_kitti_object_frames(kTraining)) v.push_back(read_kitti_object_frame(kTraining, i));
    return v;
  }();
  return all;
}

// The frames cropped to the camera's field of view (../shared/data/README.md).
bool is_camera_crop(int64_t index) {
  return index == 7 || index == 9 || (index >= 10 && index <= 14) || (index >= 16 && index <= 18) ||
         (index >= 22 && index <= 25) || index == 114 || index == 217;
}

std::string label_path(int index) { return kTraining + "/label_2/" + kitti_frame_name(index) + ".txt"; }
std::string calib_path(int index) { return kTraining + "/calib/" + kitti_frame_name(index) + ".txt"; }

// Extent (max - min) of the points in the box frame.
Eigen::Vector3d extent_in_box(const Scan& scan, const Box3& box, const std::vector<int32_t>& idx) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (int32_t i : idx) {
    const Eigen::Vector3d q = to_box_frame(box, scan.point(i).cast<double>());
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  return hi - lo;
}

// The message of the DataError that `f` throws ("" if none).
template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------- real frames

TEST(KittiObject, ListsTheThirtyFrames) {
  SKIP_WITHOUT_KITTI();
  EXPECT_EQ(list_kitti_object_frames(kTraining),
            (std::vector<int>{0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10,  11,  12,  13,  14,
                              15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 76, 114, 152, 217}));
}

TEST(KittiObject, ObjectCountsEqualTheLabelFiles) {
  SKIP_WITHOUT_KITTI();
  // Reference: the first word of every non-blank line of every label file.
  std::map<std::string, int> from_files, from_reader;
  for (const KittiObjectFrame& fr : frames()) {
    std::ifstream f(label_path(static_cast<int>(fr.scan.index)));
    for (std::string line; std::getline(f, line);) {
      std::istringstream ls(line);
      std::string type;
      if (ls >> type) ++from_files[type];
    }
    ASSERT_EQ(fr.boxes.size(), fr.labels.size());
    ASSERT_EQ(fr.box_class.size(), fr.labels.size());
    for (size_t b = 0; b < fr.labels.size(); ++b) {
      ++from_reader[fr.labels[b].type];
      EXPECT_EQ(fr.box_class[b], kitti_class(fr.labels[b].type));
    }
  }
  EXPECT_EQ(from_reader, from_files);
  const std::map<std::string, int> expected{{"Car", 81},  {"Pedestrian", 20}, {"Cyclist", 9}, {"Van", 7},
                                            {"Truck", 4}, {"Tram", 2},        {"Misc", 2},    {"DontCare", 98}};
  EXPECT_EQ(from_reader, expected);
}

TEST(KittiObject, PointCountsEqualFileSizeOver16) {
  SKIP_WITHOUT_KITTI();
  for (const KittiObjectFrame& fr : frames()) {
    const auto bytes = fs::file_size(kTraining + "/velodyne/" + kitti_frame_name(static_cast<int>(fr.scan.index)) + ".bin");
    EXPECT_EQ(fr.scan.size() * 16, bytes) << "frame " << fr.scan.index;
    EXPECT_EQ(fr.scan.intensity.size(), fr.scan.size());
  }
}

TEST(KittiObject, PointsPerBoxTable) {
  SKIP_WITHOUT_KITTI();
  std::map<std::string, std::vector<size_t>> counts;
  for (const KittiObjectFrame& fr : frames())
    for (size_t b = 0; b < fr.labels.size(); ++b)
      if (has_3d_box(fr.labels[b])) counts[fr.labels[b].type].push_back(points_in_box(fr.scan, fr.boxes[b]).size());
  std::printf("points per box      boxes    min  median     max  >=10 pts\n");
  for (auto& [type, v] : counts) {
    std::sort(v.begin(), v.end());
    const auto ten = std::count_if(v.begin(), v.end(), [](size_t n) { return n >= 10; });
    std::printf("  %-14s  %6zu %6zu %7zu %7zu %9td\n", type.c_str(), v.size(), v.front(), v[v.size() / 2], v.back(),
                ten);
  }
  EXPECT_EQ(counts.count("DontCare"), 0u) << "DontCare has no 3D box";
  EXPECT_EQ(counts["Car"].size(), 81u);
}

TEST(KittiObject, CarBoxesHoldCarSizedClusters) {
  SKIP_WITHOUT_KITTI();
  int big = 0, eligible = 0, with20 = 0, near_eligible = 0, near_with20 = 0;
  for (const KittiObjectFrame& fr : frames()) {
    for (size_t b = 0; b < fr.labels.size(); ++b) {
      const KittiLabel& l = fr.labels[b];
      if (l.type != "Car") continue;
      const Box3& box = fr.boxes[b];
      const std::vector<int32_t> in = points_in_box(fr.scan, box);
      // A camera-view crop cuts a car that the image truncates (frame 11 box 4,
      // truncated 0.98, keeps a 0.86 m sliver), so the extent is checked on
      // the cars the crop leaves whole.
      const bool cut = is_camera_crop(fr.scan.index) && l.truncated >= 0.5;
      if (in.size() >= 50 && !cut) {
        ++big;
        const Eigen::Vector3d ext = extent_in_box(fr.scan, box, in);
        // Within the box (the test of contains) and car-sized: a car seen
        // from any side shows at least one of its long or wide faces and most
        // of its height.
        EXPECT_TRUE((ext.array() <= box.size.array() + 1e-3).all())
            << "frame " << fr.scan.index << " box " << b << " extent " << ext.transpose();
        EXPECT_GE(std::max(ext.x(), ext.y()), 1.2) << "frame " << fr.scan.index << " box " << b;
        // Most of its height, unless something in front hides the lower part
        // (frame 22 box 1, partly occluded at 37 m: 0.74 m of 1.52 m).
        if (l.occluded == 0) {
          EXPECT_GE(ext.z(), 0.8) << "frame " << fr.scan.index << " box " << b;
        }
      }
      if (l.occluded <= 1 && l.truncated < 0.5) {
        ++eligible;
        with20 += in.size() >= 20;
        if (box.center.head<2>().norm() < 35.0) {
          ++near_eligible;
          near_with20 += in.size() >= 20;
        }
      }
    }
  }
  const double frac = static_cast<double>(with20) / eligible;
  std::printf("Car boxes with >= 50 points: %d; visible Car boxes (occluded <= 1, truncated < 0.5) with >= 20 points: "
              "%d / %d = %.3f; within 35 m: %d / %d\n",
              big, with20, eligible, frac, near_with20, near_eligible);
  EXPECT_GE(big, 20);
  // Measured 45 / 59 over the 30 frames: the visible cars with fewer than 20
  // points are 39 to 69 m away, where the HDL-64E's rings are 0.3-0.5 m apart
  // (the nearest, frame 217 box 4 at 39.2 m, has 18).
  EXPECT_GE(frac, 0.75);
  EXPECT_EQ(near_with20, near_eligible) << "every visible car within 35 m has at least 20 points";
}

TEST(KittiObject, YawConventionPutsTheCarPointsInside) {
  SKIP_WITHOUT_KITTI();
  // Points inside the Car boxes for yaw = -ry - pi/2 (the conversion), the
  // mirrored convention ry - pi/2, and the 90-degree-off -ry.
  double chosen = 0, mirrored = 0, quarter = 0;
  for (const KittiObjectFrame& fr : frames())
    for (size_t b = 0; b < fr.labels.size(); ++b) {
      if (fr.labels[b].type != "Car") continue;
      Box3 box = fr.boxes[b];
      chosen += points_in_box(fr.scan, box).size();
      box.yaw = fr.labels[b].rotation_y - 0.5 * std::numbers::pi;
      mirrored += points_in_box(fr.scan, box).size();
      box.yaw = -fr.labels[b].rotation_y;
      quarter += points_in_box(fr.scan, box).size();
    }
  std::printf("points in Car boxes: yaw = -ry - pi/2: %.0f, ry - pi/2: %.0f, -ry: %.0f\n", chosen, mirrored, quarter);
  EXPECT_GT(chosen, 1.15 * mirrored);
  EXPECT_GT(chosen, 2.0 * quarter);
}

TEST(KittiObject, PedestriansAreTall) {
  SKIP_WITHOUT_KITTI();
  int checked = 0;
  for (const KittiObjectFrame& fr : frames())
    for (size_t b = 0; b < fr.labels.size(); ++b) {
      if (fr.labels[b].type != "Pedestrian") continue;
      const std::vector<int32_t> in = points_in_box(fr.scan, fr.boxes[b]);
      if (in.size() < 30) continue;
      ++checked;
      EXPECT_GT(extent_in_box(fr.scan, fr.boxes[b], in).z(), 0.8) << "frame " << fr.scan.index << " box " << b;
    }
  EXPECT_GE(checked, 10);
}

TEST(KittiObject, PointLabels) {
  SKIP_WITHOUT_KITTI();
  std::map<int, size_t> total;
  for (const KittiObjectFrame& fr : frames()) {
    const std::vector<int32_t> label = label_points(fr);
    ASSERT_EQ(label.size(), fr.scan.size());
    size_t in_view = 0;
    for (size_t i = 0; i < label.size(); ++i) {
      ++total[label[i]];
      const bool seen = in_camera_view(fr.calib, fr.scan.point(i));
      in_view += seen;
      if (!seen && label[i] == kBackground) ADD_FAILURE() << "background point outside the camera view";
    }
    // Every point of a Car/Pedestrian/Cyclist box carries that class.
    for (size_t b = 0; b < fr.boxes.size(); ++b) {
      if (fr.box_class[b] == kIgnoreLabel) continue;
      for (int32_t i : points_in_box(fr.scan, fr.boxes[b])) {
        EXPECT_EQ(label[i], fr.box_class[b]) << "frame " << fr.scan.index << " box " << b;
      }
    }
    const double view = static_cast<double>(in_view) / fr.scan.size();
    if (is_camera_crop(fr.scan.index)) {
      // The crops keep a 5-pixel margin around the image: about 2 % of their
      // points project just outside it.
      EXPECT_GT(view, 0.97) << "frame " << fr.scan.index << " is cropped to the camera view";
    } else {  // the camera's 82-degree horizontal view of a 360-degree scan
      EXPECT_TRUE(view > 0.10 && view < 0.30) << "frame " << fr.scan.index << " in view " << view;
    }
  }
  std::printf("point labels over 30 frames: ignore %zu, background %zu, car %zu, pedestrian %zu, cyclist %zu\n",
              total[kIgnoreLabel], total[kBackground], total[kCar], total[kPedestrian], total[kCyclist]);
  EXPECT_GT(total[kCar], 10000u);
  EXPECT_GT(total[kPedestrian], 1000u);
  EXPECT_GT(total[kCyclist], 1000u);
}

TEST(KittiObject, ObjectSamples) {
  SKIP_WITHOUT_KITTI();
  std::map<int, int> n10, n50;
  for (const KittiObjectFrame& fr : frames()) {
    for (const ObjectSampleRef& s : object_samples(fr)) {
      ++n10[s.label];
      EXPECT_EQ(s.frame, fr.scan.index);
      EXPECT_EQ(s.label, kitti_class(fr.labels[s.box].type));
      EXPECT_GE(s.point_indices.size(), 10u);
      for (int32_t i : s.point_indices) EXPECT_TRUE(contains(fr.boxes[s.box], fr.scan.point(i)));
    }
    for (const ObjectSampleRef& s : object_samples(fr, 50)) ++n50[s.label];
  }
  std::printf("object samples >= 10 points: car %d, pedestrian %d, cyclist %d; >= 50 points: %d, %d, %d\n", n10[kCar],
              n10[kPedestrian], n10[kCyclist], n50[kCar], n50[kPedestrian], n50[kCyclist]);
  // 81 Car boxes, 75 of them with 10 points or more (table above); every
  // Pedestrian and Cyclist box has at least 18.
  EXPECT_EQ(n10[kCar], 75);
  EXPECT_EQ(n10[kPedestrian], 20);
  EXPECT_EQ(n10[kCyclist], 9);
  EXPECT_LE(n50[kCar], n10[kCar]);
}

// ------------------------------------------------------- hand-computed cases

// Tr_velo_to_cam of a level lidar: camera x = -lidar y, y = -lidar z, z = lidar x.
KittiCalib level_calib() {
  KittiCalib c;
  c.velo_to_cam << 0, -1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0, 0, 0, 0, 1;
  c.P2 << 700, 0, 600, 0, 0, 700, 180, 0, 0, 0, 1, 0;
  return c;
}

TEST(KittiObjectConversion, LabelToLidarBoxByHand) {
  KittiLabel l;
  l.type = "Car";
  l.h = 1.5;
  l.w = 1.6;
  l.l = 4.0;
  l.location_cam = {1.0, 1.7, 10.0};  // 1 m right, on a road 1.7 m below the camera
  l.rotation_y = 0.0;                  // heading along camera x: to the lidar's right
  const Box3 b = label_to_lidar_box(l, level_calib());
  EXPECT_NEAR((b.center - Eigen::Vector3d(10.0, -1.0, -1.7 + 0.75)).norm(), 0.0, 1e-12) << b.center.transpose();
  EXPECT_EQ(b.size, Eigen::Vector3d(4.0, 1.6, 1.5));
  EXPECT_NEAR(b.yaw, -0.5 * std::numbers::pi, 1e-12);
  // Its length runs along lidar y: 1.9 m to the side is inside, 1.9 m ahead is not.
  EXPECT_TRUE(contains(b, Eigen::Vector3f(10.0f, -2.9f, -1.0f)));
  EXPECT_FALSE(contains(b, Eigen::Vector3f(11.9f, -1.0f, -1.0f)));
  EXPECT_TRUE(contains(b, Eigen::Vector3f(10.0f, -1.0f, -1.7f + 0.01f)));
  EXPECT_FALSE(contains(b, Eigen::Vector3f(10.0f, -1.0f, -1.7f - 0.01f)));
  EXPECT_TRUE(contains(b, Eigen::Vector3f(10.0f, -1.0f, -1.7f - 0.01f), 0.05f));

  // ry = -pi/2: heading along camera z, i.e. lidar x: (-sin ry, -cos ry) = (1, 0).
  l.rotation_y = -0.5 * std::numbers::pi;
  const Box3 f = label_to_lidar_box(l, level_calib());
  EXPECT_NEAR(std::remainder(f.yaw, 2 * std::numbers::pi), 0.0, 1e-12);
  EXPECT_TRUE(contains(f, Eigen::Vector3f(11.9f, -1.0f, -1.0f)));

  // With a rectifying rotation, R0_rect is undone too.
  KittiCalib c = level_calib();
  c.R0_rect.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Box3 r = label_to_lidar_box(l, c);
  const Eigen::Vector4d back = c.R0_rect * c.velo_to_cam * (r.center - Eigen::Vector3d(0, 0, 0.75)).homogeneous();
  EXPECT_NEAR((back.head<3>() - l.location_cam).norm(), 0.0, 1e-12);
}

TEST(KittiObjectConversion, DontCareHasNoBox) {
  KittiLabel l;
  l.type = "DontCare";
  l.h = l.w = l.l = -1;
  l.location_cam = {-1000, -1000, -1000};
  EXPECT_FALSE(has_3d_box(l));
  const Box3 b = label_to_lidar_box(l, level_calib());
  EXPECT_EQ(b.size, Eigen::Vector3d::Zero());
  EXPECT_EQ(kitti_class("DontCare"), kIgnoreLabel);
  for (const char* t : {"Van", "Truck", "Tram", "Person_sitting", "Misc"}) EXPECT_EQ(kitti_class(t), kIgnoreLabel) << t;
  EXPECT_EQ(kitti_class("Car"), kCar);
  EXPECT_EQ(kitti_class("Pedestrian"), kPedestrian);
  EXPECT_EQ(kitti_class("Cyclist"), kCyclist);
}

TEST(KittiObjectConversion, CameraView) {
  const KittiCalib c = level_calib();
  EXPECT_TRUE(in_camera_view(c, Eigen::Vector3f(10, 0, 0)));     // image centre (600, 180)
  EXPECT_FALSE(in_camera_view(c, Eigen::Vector3f(-10, 0, 0)));   // behind: projects into the image too
  EXPECT_TRUE(in_camera_view(c, Eigen::Vector3f(10, -8.9f, 0)));  // u = 600 + 700 * 0.89 = 1223
  EXPECT_TRUE(in_camera_view(c, Eigen::Vector3f(10, -9.1f, 0)));   // u = 1237; the image ends at 1242
  EXPECT_FALSE(in_camera_view(c, Eigen::Vector3f(10, -9.2f, 0)));  // u = 1244
  EXPECT_FALSE(in_camera_view(c, Eigen::Vector3f(10, 0, 2.6f)));   // v = 180 - 182 < 0
}

TEST(KittiObjectConversion, LabelPointsPrecedence) {
  // With level_calib, ry = -pi/2 gives yaw 0: a car at camera (0, 1.7, 10)
  // spans lidar x 8..12, y -0.8..0.8, z -1.7..-0.2; a van at camera
  // (-5, 1.7, 20) spans x 18..22, y 4.2..5.8.
  KittiObjectFrame fr;
  fr.calib = level_calib();
  fr.scan.xyz = {10, 0,    -1,  // 0 inside the car (u 600, v 250)
                 10, 0.9f, -1,  // 1 0.1 m beside the car
                 10, 3,    -1,  // 2 free space in view (u 390, v 250)
                 -10, 0,   0,   // 3 behind the camera
                 20, 5,    -1,  // 4 inside the van
                 20, 5.9f, -1,  // 5 0.1 m beside the van
                 20, 6.3f, -1};  // 6 0.5 m beside the van
  KittiLabel car;
  car.type = "Car";
  car.h = 1.5;
  car.w = 1.6;
  car.l = 4.0;
  car.location_cam = {0.0, 1.7, 10.0};
  car.rotation_y = -0.5 * std::numbers::pi;
  KittiLabel van = car;
  van.type = "Van";
  van.location_cam = {-5.0, 1.7, 20.0};
  KittiLabel dontcare;
  dontcare.type = "DontCare";
  dontcare.h = dontcare.w = dontcare.l = -1;
  dontcare.location_cam = {-1000, -1000, -1000};
  const double region[4] = {380, 240, 610, 260};  // covers points 0 and 2
  std::copy(region, region + 4, dontcare.bbox);
  fr.labels = {car, van, dontcare};
  for (const auto& l : fr.labels) {
    fr.boxes.push_back(label_to_lidar_box(l, fr.calib));
    fr.box_class.push_back(kitti_class(l.type));
  }
  const int32_t I = kIgnoreLabel, B = kBackground, C = kCar;
  EXPECT_EQ(label_points(fr), (std::vector<int32_t>{C, I, I, I, I, I, B}));
  PointLabelConfig keep_regions;
  keep_regions.ignore_dontcare_regions = false;
  EXPECT_EQ(label_points(fr, keep_regions), (std::vector<int32_t>{C, I, B, I, I, I, B}));
  PointLabelConfig open;
  open.ignore_margin = 0.0f;
  open.ignore_outside_camera = false;
  open.ignore_dontcare_regions = false;
  EXPECT_EQ(label_points(fr, open), (std::vector<int32_t>{C, B, B, B, I, B, B}));

  const std::vector<ObjectSampleRef> samples = object_samples(fr, 1);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].box, 0);
  EXPECT_EQ(samples[0].label, kCar);
  EXPECT_EQ(samples[0].point_indices, (std::vector<int32_t>{0}));
  EXPECT_TRUE(object_samples(fr, 2).empty());
}

// ------------------------------------------------------------------ bad input

class KittiObjectErrors : public roctomap::testing::TempDirTest {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
};

const char* kGoodLabel =
    "Car 0.00 0 1.85 387.63 181.54 423.81 203.12 1.67 1.87 3.69 -16.53 2.39 58.49 1.57\n"
    "Cyclist 0.00 3 -1.65 676.60 163.95 688.98 193.93 1.86 0.60 2.02 4.59 1.32 45.84 -1.55\n"
    "\n"
    "DontCare -1 -1 -10 503.89 169.71 590.61 190.13 -1 -1 -1 -1000 -1000 -1000 -10\n";

TEST_F(KittiObjectErrors, LabelsParse) {
  const auto labels = read_kitti_labels(write("ok.txt", std::string(kGoodLabel) + "Car 0 1 0 1 2 3 4 1.5 1.6 4 1 2 3 0.5 0.87\n"));
  ASSERT_EQ(labels.size(), 4u);
  EXPECT_EQ(labels[0].type, "Car");
  EXPECT_EQ(labels[0].bbox[2], 423.81);
  EXPECT_EQ(labels[0].l, 3.69);
  EXPECT_EQ(labels[0].location_cam, Eigen::Vector3d(-16.53, 2.39, 58.49));
  EXPECT_EQ(labels[1].occluded, 3);
  EXPECT_FALSE(labels[1].has_score);
  EXPECT_EQ(labels[2].type, "DontCare");
  EXPECT_TRUE(labels[3].has_score);
  EXPECT_EQ(labels[3].score, 0.87);
}

TEST_F(KittiObjectErrors, CutLabelLineNamesFileAndLine) {
  SKIP_WITHOUT_KITTI();
  // A copy of a real label file whose second line is cut in half.
  std::ifstream in(label_path(1));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GE(lines.size(), 3u);
  lines[1] = lines[1].substr(0, lines[1].size() / 2);
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  const std::string p = write("000001.txt", text);
  const std::string msg = error_of([&] { read_kitti_labels(p); });
  EXPECT_NE(msg.find(p), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
}

TEST_F(KittiObjectErrors, MalformedLabelLines) {
  struct Case {
    const char* line;
    const char* says;
  };
  for (const Case c : {Case{"Car 0.00 0 1.85 387.63 181.54 423.81 203.12 1.67 1.87 3.69 -16.53 2.39 58.49", "15 fields"},
                       Case{"Car 0.00 0 1.85 387.63 181.54 423.81 203.12 1.67 1.87 3.69 -16.53 2.39 58.49 1.57 1 2",
                            "15 fields"},
                       Case{"Car 0.00 0 1.85 387.63 181.54 x 203.12 1.67 1.87 3.69 -16.53 2.39 58.49 1.57", "field 7"},
                       Case{"Car 0.00 0 1.85 387.63 181.54 423.81 203.12 1.67 1.87 3.69 -16.53 nan 58.49 1.57", "field 13"},
                       Case{"Car 0.00 0 1.85 387.63 181.54 423.81 203.12 1.67 nan 3.69 -16.53 2.39 58.49 1.57", "field 10"},
                       Case{"Pedestrian 0 0 0 1 2 3 4 inf 0.6 0.8 1 2 3 0", "field 9"},
                       Case{"Car 0.00 0.5 1.85 387.63 181.54 423.81 203.12 1.67 1.87 3.69 -16.53 2.39 58.49 1.57", "occluded"},
                       Case{"Bus 0.00 0 1.85 387.63 181.54 423.81 203.12 1.67 1.87 3.69 -16.53 2.39 58.49 1.57", "Bus"}}) {
    const std::string p = write("bad.txt", std::string(kGoodLabel) + c.line + "\n");
    const std::string msg = error_of([&] { read_kitti_labels(p); });
    EXPECT_NE(msg.find(p), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 5"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
  }
}

TEST_F(KittiObjectErrors, RealCalibrationReads) {
  SKIP_WITHOUT_KITTI();
  const KittiCalib c = read_kitti_object_calib(calib_path(0));
  EXPECT_EQ(c.R0_rect(0, 0), 9.999128e-01);
  EXPECT_EQ(c.R0_rect(2, 1), 4.123522e-03);
  EXPECT_EQ(c.R0_rect(3, 3), 1.0);
  EXPECT_EQ(c.velo_to_cam(2, 3), -3.321029e-01);
  EXPECT_EQ(c.P2(0, 3), 4.575831e+01);
  EXPECT_EQ(c.image_width, 1242);
}

TEST_F(KittiObjectErrors, CalibrationErrorsNameFileAndEntry) {
  SKIP_WITHOUT_KITTI();
  std::ifstream in(calib_path(0));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  auto without = [&](const std::string& key, const std::string& replacement) {
    std::string text;
    for (const auto& l : lines) text += (l.rfind(key + ":", 0) == 0 ? replacement : l) + "\n";
    return text;
  };
  struct Case {
    std::string text, says;
  };
  for (const Case& c : {Case{without("Tr_velo_to_cam", ""), "missing calibration entry Tr_velo_to_cam"},
                        Case{without("R0_rect", "R0_rect: 1 0 0 0 1 0 0 0"), "R0_rect has 8 values, expected 9"},
                        Case{without("P2", ""), "missing calibration entry P2"},
                        Case{without("Tr_velo_to_cam", "Tr_velo_to_cam: 1 0 0 0 0 1 0 0 0 0 1 zero"), "Tr_velo_to_cam"},
                        Case{without("Tr_velo_to_cam", "Tr_velo_to_cam: 2 0 0 0 0 1 0 0 0 0 1 0"), "orthonormal"}}) {
    const std::string p = write("calib.txt", c.text);
    const std::string msg = error_of([&] { read_kitti_object_calib(p); });
    EXPECT_NE(msg.find(p), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
  }
}

TEST_F(KittiObjectErrors, MissingFilesAndFolders) {
  const std::string root = dir_.string();
  EXPECT_NE(error_of([&] { list_kitti_object_frames(root); }).find(root + "/velodyne"), std::string::npos);
  EXPECT_NE(error_of([&] { read_kitti_labels(root + "/none.txt"); }).find("none.txt"), std::string::npos);
  EXPECT_NE(error_of([&] { read_kitti_object_calib(root + "/none.txt"); }).find("none.txt"), std::string::npos);
  fs::create_directories(dir_ / "velodyne");
  write("velodyne/000003.bin", "");
  write("velodyne/000001.bin", "");
  write("velodyne/notes.txt", "");
  write("velodyne/12.bin", "");
  EXPECT_EQ(list_kitti_object_frames(root), (std::vector<int>{1, 3}));
  // The scan is there but its calib and labels are not.
  const std::string msg = error_of([&] { read_kitti_object_frame(root, 3); });
  EXPECT_NE(msg.find("000003.txt"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { read_kitti_object_frame(root, 4); }).find("000004.bin"), std::string::npos);
}

TEST_F(KittiObjectErrors, LabelledFolderPairsScansLabelsAndCalibration) {
  const std::string root = dir_.string();
  fs::create_directories(dir_ / "velodyne");
  write("velodyne/000001.bin", "");
  write("velodyne/000003.bin", "");
  // Scans but no labels at all.
  std::string msg = error_of([&] { list_labelled_kitti_frames(root); });
  EXPECT_NE(msg.find(root + "/label_2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("label folder not found"), std::string::npos) << msg;
  fs::create_directories(dir_ / "label_2");
  fs::create_directories(dir_ / "calib");
  write("label_2/000001.txt", kGoodLabel);
  write("calib/000001.txt", "");
  write("calib/000003.txt", "");
  // A scan without its label file.
  msg = error_of([&] { list_labelled_kitti_frames(root); });
  EXPECT_NE(msg.find("label_2/000003.txt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("velodyne/000003.bin has no label file"), std::string::npos) << msg;
  write("label_2/000003.txt", kGoodLabel);
  EXPECT_EQ(list_labelled_kitti_frames(root), (std::vector<int>{1, 3}));
  // Labels of a frame that has no scan.
  write("label_2/000007.txt", kGoodLabel);
  msg = error_of([&] { list_labelled_kitti_frames(root); });
  EXPECT_NE(msg.find("label_2/000007.txt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no scan"), std::string::npos) << msg;
  fs::remove(dir_ / "label_2/000007.txt");
  // A scan without calibration.
  fs::remove(dir_ / "calib/000003.txt");
  msg = error_of([&] { list_labelled_kitti_frames(root); });
  EXPECT_NE(msg.find("calib/000003.txt"), std::string::npos) << msg;
}

TEST(KittiObject, RealFolderIsFullyLabelled) {
  SKIP_WITHOUT_KITTI();
  EXPECT_EQ(list_labelled_kitti_frames(kTraining), list_kitti_object_frames(kTraining));
}

}  // namespace
