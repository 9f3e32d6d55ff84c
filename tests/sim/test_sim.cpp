// The lidar simulator: ray casting against hand-computed ranges, the HDL-32E
// model, labels, day-to-day changes, the written dataset and its determinism.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <unordered_map>

#include "data/velodyne_bin.hpp"
#include "sim/bev.hpp"
#include "sim/hdl32_sensor.hpp"
#include "sim/labels.hpp"
#include "sim/objects.hpp"
#include "sim/parking_lot.hpp"
#include "sim/scene.hpp"
#include "sim/simulate.hpp"
#include "core/image.hpp"

namespace roctomap::sim {
namespace {

namespace fs = std::filesystem;

// ---- helpers ---------------------------------------------------------------

// A fresh folder under the system temp dir, removed when the guard dies.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("roctomap_test_sim_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string str() const { return path.string(); }
};

std::string read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(f, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

std::vector<uint32_t> read_labels(const fs::path& p) {
  const std::string raw = read_all(p);
  std::vector<uint32_t> out(raw.size() / 4);
  std::memcpy(out.data(), raw.data(), out.size() * 4);
  return out;
}

Eigen::Isometry3d parse_pose(const std::string& line) {
  std::istringstream ss(line);
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) ss >> p.matrix()(r, c);
  return p;
}

SimConfig tiny_config() {
  SimConfig c = preset("small");
  c.days = 2;
  c.scans_per_day = 6;
  c.sensor.azimuth_steps = 256;
  c.bev_days = {1};
  c.bev_scans = 6;
  return c;
}

// The tiny dataset, simulated once per test process.
const TempDir& tiny_dataset() {
  static const TempDir dir = [] {
    TempDir d("tiny");
    simulate_dataset(tiny_config(), d.str());
    return d;
  }();
  return dir;
}

// A sensor 1 m above flat ground at the origin, looking along +x.
Eigen::Isometry3d sensor_at_origin() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 1);
  return pose;
}

Hdl32Config exact_sensor(int azimuth_steps = 2170) {
  Hdl32Config c;
  c.azimuth_steps = azimuth_steps;
  c.range_sigma = 0.0f;
  c.dropout = 0.0f;
  return c;
}

std::vector<size_t> points_with_instance(const LidarScan& s, uint16_t instance) {
  std::vector<size_t> out;
  for (size_t i = 0; i < s.size(); ++i)
    if (instance_of(s.label[i]) == instance) out.push_back(i);
  return out;
}

// ---- ray casting against hand-computed ranges -------------------------------

TEST(SimScene, RangesOfPrimitivesMatchGeometry) {
  struct Case {
    const char* name;
    Primitive prim;
    float expected;  // range along +x from (0, 0, 1)
  };
  const float s2 = std::sqrt(2.0f);
  const Case cases[] = {
      {"box", box({11, 0}, 0, 2, 2, 0, 2, sk::kBuilding, 1), 10.0f},
      {"yawed box corner", box({10, 0}, std::numbers::pi_v<float> / 4, 2, 2, 0, 2, sk::kBuilding, 1), 10.0f - s2},
      {"cylinder", cylinder({10, 0}, 0.5f, 0, 2, sk::kPole, 1), 9.5f},
      {"ellipsoid", ellipsoid({10, 0, 1}, {2, 1, 1}, 0, sk::kVegetation, 1), 8.0f},
      {"yawed ellipsoid", ellipsoid({10, 0, 1}, {2, 1, 1}, std::numbers::pi_v<float> / 2, sk::kVegetation, 1), 9.0f},
  };
  for (const Case& c : cases) {
    const Scene scene(Ground{}, {c.prim});
    const Hit hit = scene.cast({0, 0, 1}, {1, 0, 0}, 70.0f);
    ASSERT_TRUE(hit.valid()) << c.name;
    EXPECT_NEAR(hit.t, c.expected, 1e-4f) << c.name;
    EXPECT_EQ(hit.instance, 1) << c.name;
  }
  // Sloped ground: straight down from 2 m above the origin's level at (10, -5).
  Ground g;
  g.slope_x = 0.01f;
  g.slope_y = -0.02f;
  g.regions.push_back({0, -20, 20, 20, sk::kParking});
  const Scene sloped(g, {});
  const Hit down = sloped.cast({10, -5, 2}, {0, 0, -1}, 70.0f);
  EXPECT_NEAR(down.t, 2.0f - (0.01f * 10 + 0.02f * 5), 1e-5f);
  EXPECT_EQ(down.semantic, sk::kParking);
  // The nearest of two objects on one ray; far objects through the grid.
  const Scene two(Ground{}, {box({31, 0}, 0, 2, 2, 0, 2, sk::kCar, 2), box({51, 0}, 0, 2, 2, 0, 2, sk::kCar, 3)});
  EXPECT_EQ(two.cast({0, 0, 1}, {1, 0, 0}, 70.0f).instance, 2);
  EXPECT_NEAR(two.cast({0, 0, 1}, {1, 0, 0}, 70.0f).t, 30.0f, 1e-4f);
  EXPECT_FALSE(two.cast({0, 0, 1}, {1, 0, 0}, 25.0f).valid());
}

// ---- the HDL-32E model ------------------------------------------------------

TEST(SimSensor, RingElevationsAreTheHdl32s) {
  // Velodyne HDL-32E datasheet, lowest beam first.
  const double datasheet[kHdl32Beams] = {-30.67, -29.33, -28.00, -26.67, -25.33, -24.00, -22.67, -21.33,
                                         -20.00, -18.67, -17.33, -16.00, -14.67, -13.33, -12.00, -10.67,
                                         -9.33,  -8.00,  -6.67,  -5.33,  -4.00,  -2.67,  -1.33,  0.00,
                                         1.33,   2.67,   4.00,   5.33,   6.67,   8.00,   9.33,   10.67};
  const auto e = beam_elevations_deg();
  for (int k = 0; k < kHdl32Beams; ++k) EXPECT_NEAR(e[k], datasheet[k], 0.005) << "beam " << k;

  // Every point of a noise-free scan lies on its beam's cone.
  const Scene scene(Ground{}, {box({12, 0}, 0, 2, 30, 0, 6, sk::kBuilding, 1)});
  const LidarScan s = scan_hdl32(scene, {}, sensor_at_origin(), exact_sensor(512), 7);
  ASSERT_GT(s.size(), 1000u);
  std::set<int> rings;
  for (size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f p(s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2]);
    const double elev = std::atan2(p.z(), std::hypot(p.x(), p.y())) * 180.0 / std::numbers::pi;
    ASSERT_NEAR(elev, e[s.ring[i]], 1e-3) << "point " << i;
    rings.insert(s.ring[i]);
  }
  EXPECT_EQ(rings.size(), static_cast<size_t>(kHdl32Beams));  // the wall spans every beam
}

TEST(SimSensor, BoxAtKnownRangeWithinNoiseAndNothingBeyondMaxRange) {
  const Scene scene(Ground{}, {box({10.5f, 0}, 0, 1, 2, 0, 2, sk::kBuilding, 1),
                               box({75.5f, 20}, 0, 1, 20, 0, 20, sk::kBuilding, 2)});
  Hdl32Config cfg;  // the real sensor: 2 cm noise, 5 % dropouts
  cfg.azimuth_steps = 2170;
  const LidarScan s = scan_hdl32(scene, {}, sensor_at_origin(), cfg, 11);
  const std::vector<size_t> front = points_with_instance(s, 1);
  // About 68 columns x 9 beams of the face, less 5 % dropouts.
  ASSERT_GT(front.size(), 400u);
  double sum = 0.0;
  for (size_t i : front) {
    const Eigen::Vector3f p(s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2]);
    EXPECT_NEAR(p.x(), 10.0f, 0.1f) << "point " << i;  // 5 sigma
    sum += p.x();
  }
  EXPECT_NEAR(sum / front.size(), 10.0, 0.005);
  EXPECT_TRUE(points_with_instance(s, 2).empty()) << "the wall 75 m away is beyond the 70 m range";
  for (size_t i = 0; i < s.size(); ++i)
    EXPECT_LE(Eigen::Vector3f(s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2]).norm(), 70.0f);
  // Dropouts: about 5 % of the rays that meet a surface return nothing.
  const LidarScan all = scan_hdl32(scene, {}, sensor_at_origin(), exact_sensor(2170), 11);
  const double kept = static_cast<double>(s.size()) / all.size();
  EXPECT_NEAR(kept, 0.95, 0.01);
}

TEST(SimSensor, OcclusionHidesWhatIsBehind) {
  const Scene scene(Ground{}, {box({10.5f, 0}, 0, 1, 2, 0, 3, sk::kCar, 1),     // in front, |y| <= 1
                               box({20.5f, 0}, 0, 1, 8, 0, 2, sk::kBuilding, 2),  // behind, wider
                               box({25.5f, 0}, 0, 1, 1, 0, 1.5f, sk::kPole, 3)}); // behind, fully hidden
  const LidarScan s = scan_hdl32(scene, {}, sensor_at_origin(), exact_sensor(2170), 3);
  const double shadow = std::atan(1.0 / 10.0);  // half-angle of the front box's silhouette
  const std::vector<size_t> behind = points_with_instance(s, 2);
  ASSERT_GT(behind.size(), 100u) << "the wide box shows beside the front one";
  for (size_t i : behind) {
    const double bearing = std::atan2(s.xyz[3 * i + 1], s.xyz[3 * i]);
    EXPECT_GT(std::fabs(bearing), shadow - 1e-3) << "point " << i << " is inside the shadow";
  }
  EXPECT_TRUE(points_with_instance(s, 3).empty());
  EXPECT_GT(points_with_instance(s, 1).size(), 100u);
}

TEST(SimSensor, OutputDoesNotDependOnThreads) {
  const ParkingLot lot(LotConfig{}, 5, 1);
  const Day day = lot.day(1);
  const Scene scene(lot.ground(), day.statics);
  std::vector<Primitive> movers;
  movers_at(day, 30.0, movers);
  Hdl32Config cfg;
  cfg.azimuth_steps = 512;
  omp_set_num_threads(1);
  const LidarScan a = scan_hdl32(scene, movers, lot.robot_pose(day, 30.0), cfg, 99);
  omp_set_num_threads(2);
  const LidarScan b = scan_hdl32(scene, movers, lot.robot_pose(day, 30.0), cfg, 99);
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.label, b.label);
}

// ---- labels -----------------------------------------------------------------

TEST(SimLabels, ParkedCarPointsAreCarAndWalkingPersonMovingPerson) {
  // A parked car 8 m ahead, broadside.
  std::vector<Primitive> prims;
  CarShape car;
  add_car(prims, car, {8.0f, 0.0f}, std::numbers::pi_v<float> / 2, sk::kCar, 7);
  const Scene scene(Ground{}, prims);
  const LidarScan s = scan_hdl32(scene, {}, sensor_at_origin(), exact_sensor(1024), 1);
  size_t on_car = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const float x = s.xyz[3 * i], y = s.xyz[3 * i + 1], z = s.xyz[3 * i + 2] + 1.0f;
    const bool inside = std::fabs(x - 8.0f) < 0.5f * car.width + 0.02f && std::fabs(y) < 0.5f * car.length + 0.02f &&
                        z > 0.02f && z < car.height() + 0.02f;
    if (!inside) continue;
    ++on_car;
    EXPECT_EQ(s.label[i], pack_label(sk::kCar, 7)) << "point " << i;
  }
  EXPECT_GT(on_car, 100u);

  // A pedestrian walking across in front of the sensor, stopping half-way.
  Day day;
  Mover m;
  m.kind = MoverKind::kPedestrian;
  m.path = Path2({{6.0, -5.0}, {6.0, 5.0}});
  m.speed = 1.0;
  m.start = 0.0;
  m.pause_at = 5.0;
  m.pause = 4.0;
  m.instance = 42;
  day.movers.push_back(m);
  EXPECT_FALSE(mover_state(m, -1.0).present);
  EXPECT_TRUE(mover_state(m, 2.0).moving);
  EXPECT_FALSE(mover_state(m, 7.0).moving);  // the stop, at y = 0
  EXPECT_NEAR(mover_state(m, 7.0).xy.y(), 0.0, 1e-9);
  EXPECT_TRUE(mover_state(m, 10.0).moving);
  EXPECT_FALSE(mover_state(m, 15.0).present);  // gone at the end of its path

  const Scene ground_only(Ground{}, {});
  for (const auto& [t, expected] : {std::pair{4.5, sk::kMovingPerson}, {7.0, sk::kPerson}}) {
    std::vector<Primitive> movers;
    movers_at(day, t, movers);
    const LidarScan p = scan_hdl32(ground_only, movers, sensor_at_origin(), exact_sensor(1024), 2);
    const std::vector<size_t> on_person = points_with_instance(p, 42);
    EXPECT_GT(on_person.size(), 20u) << "t = " << t;
    for (size_t i : on_person) EXPECT_EQ(semantic_of(p.label[i]), expected) << "t = " << t;
  }
}

// ---- the parking lot over days ------------------------------------------------

TEST(SimParkingLot, LayoutChangesBetweenDaysButSomeCarsStay) {
  const ParkingLot lot(LotConfig{}, 1, 3);
  const Day d1 = lot.day(1), d2 = lot.day(2);
  std::map<uint16_t, ParkedCar> cars1;
  for (const ParkedCar& c : d1.parked) cars1[c.instance] = c;
  size_t stayed = 0, arrived = 0;
  for (const ParkedCar& c : d2.parked) {
    const auto it = cars1.find(c.instance);
    if (it == cars1.end()) {
      ++arrived;
      continue;
    }
    ++stayed;
    EXPECT_EQ(it->second.bay, c.bay);
    EXPECT_EQ(it->second.xy, c.xy) << "a car that stays does not move";
  }
  const size_t left = d1.parked.size() - stayed;
  EXPECT_GT(stayed, 0u);
  EXPECT_GT(arrived, 0u);
  EXPECT_GT(left, 0u);
  // Keep probability 0.7 (binomial over about 80 cars).
  EXPECT_NEAR(static_cast<double>(stayed) / d1.parked.size(), 0.7, 0.15);
  EXPECT_GT(d1.parked.size(), static_cast<size_t>(lot.bays() / 4));
  // Movers of all three kinds and a loop that ends where it started.
  std::set<MoverKind> kinds;
  for (const Mover& m : d1.movers) kinds.insert(m.kind);
  EXPECT_TRUE(kinds.count(MoverKind::kCar) && kinds.count(MoverKind::kPedestrian));
  EXPECT_LT((d1.robot_path.at(0.0) - d1.robot_path.at(d1.robot_path.length())).norm(), 1.5);
  EXPECT_GT(d1.robot_path.length(), 200.0);
  // The same seed gives the same lot.
  const ParkingLot again(LotConfig{}, 1, 3);
  EXPECT_EQ(again.day(2).parked.size(), d2.parked.size());
}

// ---- the written dataset --------------------------------------------------------

TEST(SimDataset, FilesParseAndAgree) {
  const fs::path root = tiny_dataset().path;
  const std::set<uint16_t> known = {sk::kCar, sk::kBicyclist, sk::kPerson, sk::kRoad, sk::kParking, sk::kSidewalk,
                                    sk::kBuilding, sk::kFence, sk::kVegetation, sk::kTrunk, sk::kTerrain, sk::kPole,
                                    sk::kTrafficSign, sk::kOtherObject, sk::kMovingCar, sk::kMovingBicyclist,
                                    sk::kMovingPerson};
  for (int day = 1; day <= 2; ++day) {
    const fs::path seq = root / "sequences" / (day == 1 ? "01" : "02");
    const std::vector<std::string> poses = lines_of(seq / "poses.txt"), times = lines_of(seq / "times.txt");
    ASSERT_EQ(poses.size(), 6u) << seq;
    ASSERT_EQ(times.size(), 6u) << seq;
    double last = -1.0;
    for (size_t i = 0; i < 6; ++i) {
      char name[16];
      std::snprintf(name, sizeof name, "%06zu", i);
      const fs::path bin = seq / "velodyne" / (std::string(name) + ".bin");
      const fs::path label = seq / "labels" / (std::string(name) + ".label");
      const data::Scan scan = data::read_velodyne_bin(bin.string());
      ASSERT_GT(scan.size(), 3000u);
      EXPECT_EQ(fs::file_size(bin), 16 * scan.size());
      EXPECT_EQ(fs::file_size(label), 4 * scan.size());
      for (float r : scan.intensity) ASSERT_EQ(r, 0.0f);
      for (uint32_t l : read_labels(label)) ASSERT_TRUE(known.count(semantic_of(l))) << l;
      const Eigen::Isometry3d p = parse_pose(poses[i]);
      EXPECT_NEAR((p.linear().transpose() * p.linear() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-6);
      const double t = std::stod(times[i]);
      EXPECT_GT(t, last);
      last = t;
    }
    EXPECT_NE(read_all(seq / "calib.txt").find("Tr: 1 0 0 0 0 1 0 0 0 0 1 0"), std::string::npos);
    const std::string yaml = read_all(seq / "day.yaml");
    EXPECT_NE(yaml.find("start_time: " + std::to_string(day == 1 ? 32400 : 118800) + ".0"), std::string::npos) << yaml;
  }
  EXPECT_TRUE(fs::exists(root / "summary.json"));
}

TEST(SimDataset, SameSeedSameBytesAcrossThreadCountsOtherSeedDiffers) {
  const fs::path a = tiny_dataset().path;
  TempDir b("seed_b"), c("seed_c");
  omp_set_num_threads(1);
  simulate_dataset(tiny_config(), b.str());
  omp_set_num_threads(2);
  SimConfig other = tiny_config();
  other.seed = 2;
  simulate_dataset(other, c.str());
  size_t compared = 0, differ = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file() || e.path().filename() == "summary.json") continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(b.path / rel)) << rel;
    EXPECT_EQ(read_all(e.path()), read_all(b.path / rel)) << rel;
    ++compared;
    if (rel.extension() == ".bin" && read_all(e.path()) != read_all(c.path / rel)) ++differ;
  }
  EXPECT_GE(compared, 33u);  // 2 days x (6 scans x 2 + 4 text files), one PNG
  EXPECT_GT(differ, 0u) << "another seed gives another dataset";
}

TEST(SimDataset, PosesPutStaticStructureInOnePlace) {
  // Two noise-free scans 3 s apart; building points of the second lie on the
  // walls seen by the first (point-to-plane distance via a voxel hash).
  TempDir dir("poses");
  SimConfig cfg = preset("small");
  cfg.days = 1;
  cfg.scans_per_day = 2;
  cfg.turn_stride = 30;
  cfg.sensor.azimuth_steps = 1024;
  cfg.sensor.range_sigma = 0.0f;
  cfg.sensor.dropout = 0.0f;
  cfg.bev_days = {};
  simulate_dataset(cfg, dir.str());
  const fs::path seq = dir.path / "sequences" / "01";
  const std::vector<std::string> poses = lines_of(seq / "poses.txt");
  ASSERT_EQ(poses.size(), 2u);

  auto building_points = [&](int i, const Eigen::Isometry3d& pose) {
    const std::string stem = i == 0 ? "000000" : "000001";
    const data::Scan s = data::read_velodyne_bin((seq / "velodyne" / (stem + ".bin")).string());
    const std::vector<uint32_t> labels = read_labels(seq / "labels" / (stem + ".label"));
    std::vector<Eigen::Vector3d> out;
    for (size_t k = 0; k < s.size(); ++k)
      if (semantic_of(labels[k]) == sk::kBuilding) out.push_back(pose * s.point(k).cast<double>());
    return out;
  };
  const Eigen::Isometry3d p0 = parse_pose(poses[0]), p1 = parse_pose(poses[1]);
  EXPECT_GT((p0.translation() - p1.translation()).norm(), 2.0);
  const std::vector<Eigen::Vector3d> first = building_points(0, p0);

  constexpr double kVoxel = 0.5;
  auto key = [](const Eigen::Vector3d& p) {
    const int64_t x = static_cast<int64_t>(std::floor(p.x() / kVoxel)), y = static_cast<int64_t>(std::floor(p.y() / kVoxel)),
                  z = static_cast<int64_t>(std::floor(p.z() / kVoxel));
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  std::unordered_map<int64_t, std::vector<size_t>> grid;
  for (size_t i = 0; i < first.size(); ++i) grid[key(first[i])].push_back(i);
  auto plane_distances = [&](const std::vector<Eigen::Vector3d>& pts) {
    std::vector<double> d;
    for (const Eigen::Vector3d& q : pts) {
      std::vector<Eigen::Vector3d> nb;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(key(q + kVoxel * Eigen::Vector3d(dx, dy, dz)));
            if (it == grid.end()) continue;
            for (size_t i : it->second)
              if ((first[i] - q).norm() < 0.6) nb.push_back(first[i]);
          }
      if (nb.size() < 6) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& p : nb) mean += p;
      mean /= nb.size();
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& p : nb) cov += (p - mean) * (p - mean).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      d.push_back(std::fabs(eig.eigenvectors().col(0).dot(q - mean)));
    }
    std::sort(d.begin(), d.end());
    return d;
  };
  const std::vector<double> d = plane_distances(building_points(1, p1));
  ASSERT_GT(d.size(), 200u);
  EXPECT_LT(d[d.size() / 2], 0.01) << "median point-to-wall distance";
  EXPECT_LT(d[d.size() * 8 / 10], 0.03) << "80th percentile";
  // A pose off by one degree of yaw puts the walls apart.
  Eigen::Isometry3d off = p1;
  off.linear() = Eigen::AngleAxisd(std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()) * p1.linear();
  const std::vector<double> wrong = plane_distances(building_points(1, off));
  EXPECT_GT(wrong.empty() ? 1.0 : wrong[wrong.size() / 2], 0.05);
}

TEST(SimDataset, BirdsEyeViewHasColouredPixels) {
  const fs::path png = tiny_dataset().path / "bev_day01.png";
  ASSERT_TRUE(fs::exists(png));
  const Image img = read_png(png.string());
  size_t car = 0, coloured = 0;
  for (const Rgb& c : img.pixels()) {
    car += c == semantic_colour(sk::kCar);
    coloured += c.r != c.g || c.g != c.b;
  }
  EXPECT_GT(car, 50u);
  EXPECT_GT(coloured, 1000u);
  EXPECT_FALSE(fs::exists(tiny_dataset().path / "bev_day02.png"));
}

TEST(SimDataset, RefusesAnExistingDatasetUnlessForced) {
  TempDir dir("force");
  SimConfig cfg = tiny_config();
  cfg.days = 1;
  cfg.scans_per_day = 2;
  simulate_dataset(cfg, dir.str());
  try {
    simulate_dataset(cfg, dir.str());
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  cfg.force = true;
  EXPECT_NO_THROW(simulate_dataset(cfg, dir.str()));
}

TEST(SimDataset, PresetsAndSummary) {
  EXPECT_THROW(preset("huge"), std::invalid_argument);
  EXPECT_EQ(preset("paper").sensor.azimuth_steps, 2170);
  EXPECT_EQ(preset("small").sensor.azimuth_steps, 512);
  SimConfig bad = tiny_config();
  bad.days = 0;
  TempDir dir("bad");
  EXPECT_THROW(simulate_dataset(bad, dir.str()), std::invalid_argument);

  TempDir ok("summary");
  SimConfig cfg = tiny_config();
  std::vector<int> seen;
  const SimSummary s = simulate_dataset(cfg, ok.str(), [&](const DayStats& d) { seen.push_back(d.day); });
  EXPECT_EQ(seen, (std::vector<int>{1, 2}));
  EXPECT_EQ(s.scans, 12);
  uint64_t total = s.points_unlabeled;
  for (uint64_t n : s.points_per_class) total += n;
  EXPECT_NEAR(static_cast<double>(total) / s.scans, s.mean_points_per_scan, 1e-6);
  EXPECT_GT(s.points_per_semantic.at(sk::kCar), 0u);
  EXPECT_GT(s.points_per_class[kBackground], s.points_per_class[kCar]);
  const std::string json = read_all(ok.path / "summary.json");
  for (const char* k : {"\"preset\"", "\"points_per_semantic_id\"", "\"points_per_class\"", "\"wall_seconds\""})
    EXPECT_NE(json.find(k), std::string::npos) << k;
}

}  // namespace
}  // namespace roctomap::sim
