// Ground removal and the ground level under objects: a simulated sloped
// street with a curb and objects standing on it (ground and object points
// known by construction), and the labelled objects of the real KITTI frames
// (cars' upper parts must not be ground; levels at the boxes' bottoms).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>

#include "data/hdl32.hpp"
#include "data/kitti_object.hpp"
#include "mapping/ground.hpp"
#include "core/classes.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::mapping;

namespace {

const std::string kTraining = std::string(ROCTOMAP_SHARED_DATA_DIR) + "/kitti_object/training";

// The simulated street: a 5-degree slope along x, the sensor 1.73 m above
// the road at the origin, and a 15 cm curb up to the sidewalk at y > 6 m.
float street_z(float x, float y) {
  return -1.73f + std::tan(5.0f * std::numbers::pi_v<float> / 180.0f) * x + (y > 6.0f ? 0.15f : 0.0f);
}

struct Street {
  data::Scan scan;
  std::vector<uint8_t> is_ground;  // [n] truth
  std::vector<float> height;       // [n] above the street under the point
  std::vector<std::vector<int32_t>> objects;  // the points of each box and cylinder
};

void add(Street& s, float x, float y, float h, bool ground) {
  s.scan.xyz.insert(s.scan.xyz.end(), {x, y, street_z(x, y) + h});
  s.is_ground.push_back(ground ? 1 : 0);
  s.height.push_back(h);
}

// Ground sampled like a lidar (density falling as 1/r from 3 to 50 m, with
// 2 cm noise), then boxes (vehicles) and cylinders (poles, people) whose
// surfaces follow the street under them.
Street make_street(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  Street s;
  for (int k = 0; k < 60000; ++k) {
    const float r = 3.0f + 47.0f * u(rng), a = 2.0f * std::numbers::pi_v<float> * u(rng);
    add(s, r * std::cos(a), r * std::sin(a), noise(rng), true);
  }
  // Boxes: centre (x, y), length, width, height
  const float boxes[][5] = {{8, 2, 4.2f, 1.8f, 1.5f},  {-12, -3, 4.5f, 1.9f, 1.6f}, {20, -4, 4.0f, 1.7f, 1.4f},
                            {-25, 3, 6.0f, 2.4f, 2.8f}, {3, -9, 4.0f, 1.8f, 1.5f},   {15, 9, 2.0f, 2.0f, 1.0f},
                            {-6, 10, 3.0f, 1.0f, 2.0f}, {30, 1, 4.2f, 1.8f, 1.5f}};
  auto begin_object = [&] { s.objects.emplace_back(); };
  for (const auto& b : boxes) {
    begin_object();
    const size_t first = s.scan.size();
    const int n = static_cast<int>(300 * b[2] * b[4]);
    for (int k = 0; k < n; ++k) {
      const float h = b[4] * u(rng), t = u(rng) - 0.5f;
      const int side = k % 4;
      const float x = b[0] + (side < 2 ? t * b[2] : (side == 2 ? 0.5f : -0.5f) * b[2]);
      const float y = b[1] + (side < 2 ? (side == 0 ? 0.5f : -0.5f) * b[3] : t * b[3]);
      add(s, x, y, h, false);
    }
    for (int k = 0; k < 200; ++k)  // top
      add(s, b[0] + (u(rng) - 0.5f) * b[2], b[1] + (u(rng) - 0.5f) * b[3], b[4], false);
    for (size_t i = first; i < s.scan.size(); ++i) s.objects.back().push_back(static_cast<int32_t>(i));
  }
  // Cylinders: centre (x, y), radius, height
  const float cylinders[][4] = {{5, -5, 0.3f, 1.8f}, {-4, 7, 0.1f, 4.0f}, {12, 7.5f, 0.25f, 1.7f},
                                {-18, -8, 0.3f, 1.8f}, {25, -10, 0.15f, 3.0f}};
  for (const auto& c : cylinders) {
    begin_object();
    for (int k = 0; k < 400; ++k) {
      const float a = 2.0f * std::numbers::pi_v<float> * u(rng);
      s.objects.back().push_back(static_cast<int32_t>(s.scan.size()));
      add(s, c[0] + c[2] * std::cos(a), c[1] + c[2] * std::sin(a), c[3] * u(rng), false);
    }
  }
  return s;
}

}  // namespace

// Ground recall 1.000 and object rejection 0.983 measured (seeds 7, 8): the
// floors leave margin for other seeds. Object points count from 0.25 m up:
// below the threshold (0.2 m) plus the noise, a point is indistinguishable
// from the road it stands on. The measured misses all lie below 0.36 m.
TEST(Ground, SlopedStreetWithCurbAndObjects) {
  for (uint32_t seed : {7u, 8u}) {
    const Street s = make_street(seed);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<uint8_t> mask = ground_mask(s.scan);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    size_t ground = 0, ground_hit = 0, object = 0, object_ok = 0, curb = 0, curb_hit = 0;
    for (size_t i = 0; i < s.scan.size(); ++i) {
      if (s.is_ground[i]) {
        ++ground;
        ground_hit += mask[i];
        const float y = s.scan.xyz[3 * i + 1];
        if (std::abs(y - 6.0f) < 1.0f) {
          ++curb;
          curb_hit += mask[i];
        }
      } else if (s.height[i] > 0.25f) {
        ++object;
        object_ok += mask[i] ? 0 : 1;
      }
    }
    const double recall = double(ground_hit) / ground, rejection = double(object_ok) / object;
    const double curb_recall = double(curb_hit) / curb;
    std::printf("seed %u: ground recall %.4f (%zu points), within 1 m of the curb %.4f, object points non-ground %.4f "
                "(%zu), %.1f ms\n",
                seed, recall, ground, curb_recall, rejection, object, ms);
    EXPECT_GT(recall, 0.95) << "seed " << seed;
    EXPECT_GT(curb_recall, 0.95) << "seed " << seed;
    EXPECT_GT(rejection, 0.95) << "seed " << seed;
  }
}

// The detector measures a cluster's height from ground_level: on the sloped
// street it must find the road under every object, wherever it stands on
// the slope or the curb: within 8 cm of the street's height at the object's
// centroid (5 cm measured with the local plane through the ground around
// the object; its median alone is up to 9 cm off, the downhill side seen
// denser than the uphill one), and not the object's lowest point (on a
// 5-degree slope a 4 m car's downhill end is 17 cm below its centre). On
// the open road the planes are the road within the noise.
TEST(Ground, GroundLevelIsTheRoadUnderEachObject) {
  const Street s = make_street(7);
  GroundPlanes planes;
  ground_mask(s.scan, {}, &planes);
  ASSERT_EQ(planes.planes.size(), static_cast<size_t>(planes.side * planes.side));
  for (size_t o = 0; o < s.objects.size(); ++o) {
    const std::vector<int32_t>& idx = s.objects[o];
    double cx = 0, cy = 0;
    float lowest = 1e9f;
    for (int32_t i : idx) cx += s.scan.xyz[3 * i], cy += s.scan.xyz[3 * i + 1], lowest = std::min(lowest, s.scan.xyz[3 * i + 2]);
    cx /= idx.size(), cy /= idx.size();
    const float level = ground_level(s.scan, planes, idx);
    const float road = street_z(static_cast<float>(cx), static_cast<float>(cy));
    EXPECT_NEAR(level, road, 0.08f) << "object " << o;
    if (o < 8 && o != 5 && o != 6) {  // the boxes 4 m long or more along the slope
      EXPECT_GT(level - lowest, 0.1f) << "object " << o << ": not its lowest point";
    }
    std::printf("object %zu: ground level %+.3f m from the road (lowest point %+.3f)\n", o, level - road, lowest - road);
  }
  for (const auto& [x, y] : {std::pair{-35.0f, -20.0f}, {40.0f, 15.0f}, {0.0f, 30.0f}, {-10.0f, -30.0f}})
    EXPECT_NEAR(planes.z_at(x, y), street_z(x, y), 0.05f) << x << ", " << y;
}

// Far from the sensor the ground around an object is one ring's arc: a
// plane through it is free to tilt about the arc, so the level must not
// extrapolate one (it takes the median of the arc's heights instead).
TEST(Ground, GroundLevelFromOneRingDoesNotTilt) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.03f);
  data::Scan scan;
  // Dense road near the sensor, so that the planes exist; one ring at 40 m.
  for (int k = 0; k < 4000; ++k) {
    const float r = 3.0f + 12.0f * (k % 97) / 97.0f, a = 2.0f * std::numbers::pi_v<float> * k / 4000.0f;
    scan.xyz.insert(scan.xyz.end(), {r * std::cos(a), r * std::sin(a), -1.73f + noise(rng)});
  }
  for (int k = 0; k < 2000; ++k) {
    const float a = 2.0f * std::numbers::pi_v<float> * k / 2000.0f;
    scan.xyz.insert(scan.xyz.end(), {40.0f * std::cos(a), 40.0f * std::sin(a), -1.73f + noise(rng)});
  }
  // A car's visible side 1.5 m beyond the ring, 0.3-1.5 m above the road.
  std::vector<int32_t> car;
  for (int k = 0; k < 60; ++k) {
    car.push_back(static_cast<int32_t>(scan.size()));
    scan.xyz.insert(scan.xyz.end(), {41.5f, -2.0f + 4.0f * (k % 20) / 20.0f, -1.73f + 0.3f + 0.4f * (k / 20)});
  }
  GroundPlanes planes;
  ground_mask(scan, {}, &planes);
  EXPECT_NEAR(ground_level(scan, planes, car), -1.73f, 0.03f);
}

// Without any ground plane (too few points for one), an object stands on its
// lowest point, and the planes answer NaN.
TEST(Ground, GroundLevelWithoutPlanesIsTheLowestPoint) {
  data::Scan scan;
  scan.xyz = {5, 0, -0.5f, 5, 0.2f, 0.3f, 5.1f, 0, -0.9f};
  GroundPlanes planes;
  ground_mask(scan, {}, &planes);
  EXPECT_TRUE(std::isnan(planes.z_at(5, 0)));
  EXPECT_FLOAT_EQ(ground_level(scan, planes, {0, 1, 2}), -0.9f);
  EXPECT_FLOAT_EQ(ground_level(scan, planes, {0, 1}), -0.5f);
  EXPECT_TRUE(std::isnan(GroundPlanes{}.z_at(0, 0)));
}

TEST(Ground, EmptyAndTinyScans) {
  data::Scan scan;
  EXPECT_TRUE(ground_mask(scan).empty());
  scan.xyz = {1, 2, -1.7f, 3, 4, -1.7f};
  EXPECT_EQ(ground_mask(scan).size(), 2u);  // too few points for any plane: nothing is ground
}

// The upper parts of labelled cars (more than 0.3 m above the box bottom)
// in the real KITTI frames.
TEST(Ground, KittiCarsAreNotGround) {
  if (!fs::is_directory(kTraining)) GTEST_SKIP() << "shared KITTI samples not found at " << kTraining;
  size_t car_points = 0, car_ok = 0, points = 0, ground = 0;
  double ms = 0.0;
  int frames = 0;
  for (int index : data::list_kitti_object_frames(kTraining)) {
    const data::KittiObjectFrame frame = data::read_kitti_object_frame(kTraining, index);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<uint8_t> mask = ground_mask(frame.scan);
    ++frames;
    ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    points += mask.size();
    for (uint8_t m : mask) ground += m;
    size_t frame_points = 0, frame_ok = 0;
    for (size_t b = 0; b < frame.boxes.size(); ++b) {
      if (frame.box_class[b] != kCar) continue;
      const double bottom = frame.boxes[b].center.z() - 0.5 * frame.boxes[b].size.z();
      for (int32_t i : data::points_in_box(frame.scan, frame.boxes[b])) {
        if (frame.scan.xyz[3 * i + 2] <= bottom + 0.3) continue;
        ++frame_points;
        frame_ok += mask[i] ? 0 : 1;
      }
    }
    car_points += frame_points;
    car_ok += frame_ok;
    if (frame_points > 0) std::printf("frame %06d: car points non-ground %.4f (%zu)\n", index, double(frame_ok) / frame_points, frame_points);
  }
  const double rate = double(car_ok) / car_points;
  std::printf("KITTI: car points non-ground %.4f of %zu; ground %.3f of all points; %.1f ms per frame\n", rate,
              car_points, double(ground) / points, ms / frames);
  EXPECT_GT(rate, 0.95);
}

// The ground level under each labelled object of the real KITTI frames (as
// the detector sees them: HDL-32E rings, the object's non-ground points)
// against the bottom of its box, which the annotators put on the road. On
// the 30 frames: 95 % of the 73 objects within 0.15 m, median 0.039 m (the
// cells' planes, the former level: 75 %, 0.070 m).
TEST(Ground, KittiLevelsAreTheBoxBottoms) {
  if (!fs::is_directory(kTraining)) GTEST_SKIP() << "shared KITTI samples not found at " << kTraining;
  std::vector<std::vector<float>> error(kNumClasses);  // level - box bottom
  std::vector<float> near_err, far_err;
  for (int index : data::list_kitti_object_frames(kTraining)) {
    const data::KittiObjectFrame frame = data::read_kitti_object_frame(kTraining, index);
    std::vector<int32_t> kept;
    const data::Scan scan = data::convert_to_hdl32(frame.scan, {}, &kept);
    std::vector<int32_t> box_of(frame.scan.size(), -1);
    for (size_t b = 0; b < frame.boxes.size(); ++b)
      if (frame.box_class[b] >= kCar)
        for (int32_t k : data::points_in_box(frame.scan, frame.boxes[b])) box_of[k] = static_cast<int32_t>(b);
    GroundPlanes planes;
    const std::vector<uint8_t> ground = ground_mask(scan, {}, &planes);
    std::vector<std::vector<int32_t>> per_box(frame.boxes.size());
    for (size_t k = 0; k < kept.size(); ++k)
      if (box_of[kept[k]] >= 0 && !ground[k]) per_box[box_of[kept[k]]].push_back(static_cast<int32_t>(k));
    for (size_t b = 0; b < per_box.size(); ++b) {
      if (per_box[b].size() < 10) continue;
      const data::Box3& box = frame.boxes[b];
      const float e = ground_level(scan, planes, per_box[b]) - static_cast<float>(box.center.z() - 0.5 * box.size.z());
      error[frame.box_class[b]].push_back(e);
      (std::hypot(box.center.x(), box.center.y()) < 30.0 ? near_err : far_err).push_back(e);
      std::printf("frame %06d %-10s range %5.1f m: level - box bottom %+.2f m\n", index,
                  class_names()[frame.box_class[b]].c_str(), std::hypot(box.center.x(), box.center.y()), e);
    }
  }
  struct Summary {
    double median = 0, within = 0;  // |error|; the share within 0.15 m
  };
  auto summary = [](const char* what, std::vector<float> v) {
    size_t within = 0;
    for (float& e : v) within += std::abs(e) <= 0.15f, e = std::abs(e);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const Summary s{v[v.size() / 2], double(within) / v.size()};
    std::printf("%-10s %3zu objects: median |error| %.3f m, within 0.15 m %.2f\n", what, v.size(), s.median, s.within);
    return s;
  };
  std::vector<float> all;
  for (int c = kCar; c <= kCyclist; ++c) {
    ASSERT_FALSE(error[c].empty()) << class_names()[c];
    all.insert(all.end(), error[c].begin(), error[c].end());
    EXPECT_LT(summary(class_names()[c].c_str(), error[c]).median, 0.065) << class_names()[c];
  }
  const Summary overall = summary("all", all);
  EXPECT_GT(overall.within, 0.85);
  EXPECT_GT(summary("< 30 m", near_err).within, 0.88);
  EXPECT_GT(summary(">= 30 m", far_err).within, 0.75);
}
