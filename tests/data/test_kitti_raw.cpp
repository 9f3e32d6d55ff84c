// KITTI raw: oxts poses (hand-computed case and the real drive), timestamps,
// tracklets (parser errors and the real drive's tracks), and the real drive's
// static structure lining up in the world frame.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>

#include "data/kitti_raw.hpp"
#include "data/oxts.hpp"
#include "data/tracklets.hpp"
#include "core/classes.hpp"
#include "common/data_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::data;

namespace {

using roctomap::testing::expect_data_error;

const fs::path kDay = fs::path(ROCTOMAP_SHARED_DATA_DIR) / "kitti_raw" / "2011_09_26";
const char* kDrive = "2011_09_26_drive_0001_sync";

#define SKIP_WITHOUT_DRIVE()                                                                         \
  if (!fs::is_directory(kDay / kDrive))                                                              \
  GTEST_SKIP() << "no KITTI raw drive at " << (kDay / kDrive) << " (shared data not present)"


// Reference nearest-neighbour search: points hashed into 1 m cells, a query
// looks at the 27 cells around it, so distances up to 1 m are exact and
// anything farther reads as infinity.
class VoxelHash {
 public:
  explicit VoxelHash(const std::vector<Eigen::Vector3d>& points) {
    for (const auto& p : points) cells_[key(cell(p))].push_back(p);
  }
  double nearest(const Eigen::Vector3d& q) const {
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3i c = cell(q);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (const auto& p : it->second) best = std::min(best, (p - q).squaredNorm());
        }
    return best <= 1.0 ? std::sqrt(best) : std::numeric_limits<double>::infinity();
  }

 private:
  static Eigen::Vector3i cell(const Eigen::Vector3d& p) { return p.array().floor().cast<int>(); }
  static int64_t key(const Eigen::Vector3i& c) {
    return (int64_t(c.x()) & 0x1FFFFF) | (int64_t(c.y()) & 0x1FFFFF) << 21 | (int64_t(c.z()) & 0x1FFFFF) << 42;
  }
  std::unordered_map<int64_t, std::vector<Eigen::Vector3d>> cells_;
};

std::vector<Eigen::Vector3d> to_world(const Scan& s, const Pose& pose) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) out.push_back(pose * s.point(i).cast<double>());
  return out;
}

// Median distance from the static points of scan b to scan a, both through
// their poses: background points at least 1 m from every tracked box, above
// the ground (-1.2 < z < 2 in the sensor frame) and 5-30 m away.
double median_static_distance(const KittiRawDrive& drive, size_t a, size_t b, const Pose& pose_a, const Pose& pose_b) {
  const Scan sa = drive.scan(a), sb = drive.scan(b);
  const VoxelHash ref(to_world(sa, pose_a));
  std::vector<TrackletBox> grown = boxes_at_frame(drive.tracklets(), static_cast<int>(drive.frame(b)));
  for (auto& box : grown) {
    box.h += 2;
    box.w += 2;
    box.l += 2;
  }
  std::vector<double> d;
  for (size_t i = 0; i < sb.size(); ++i) {
    const Eigen::Vector3d p = sb.point(i).cast<double>();
    const double range = p.head<2>().norm();
    if (sb.label[i] != kBackground || p.z() <= -1.2 || p.z() >= 2.0 || range < 5 || range > 30) continue;
    if (std::any_of(grown.begin(), grown.end(), [&](const TrackletBox& box) { return box.contains(p); })) continue;
    // Seen by scan a too: within 30 m of it, where its points are dense.
    const Eigen::Vector3d w = pose_b * p;
    if ((w - pose_a.translation()).head<2>().norm() > 30) continue;
    d.push_back(ref.nearest(w));
  }
  EXPECT_GT(d.size(), 500u) << "too few static points of scan " << b << " seen by scan " << a;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

}  // namespace

TEST(Oxts, HandComputedPoses) {
  // At the equator the Mercator scale is 1: 0.001 degree of longitude is
  // er * 0.001 * pi / 180 = 111.3195 m east.
  const double er = 6378137.0, east = er * 0.001 * M_PI / 180.0;
  std::vector<OxtsRecord> r(3);
  r[1].lon = 0.001;
  r[1].alt = 2.0;
  r[2].lon = 0.001;
  r[2].yaw = M_PI / 2;  // facing north
  const std::vector<Pose> imu = oxts_to_imu_poses(r);
  EXPECT_TRUE(imu[0].isApprox(Pose::Identity(), 1e-12));
  EXPECT_LT((imu[1].translation() - Eigen::Vector3d(east, 0, 2)).norm(), 1e-9);
  EXPECT_LT((imu[2].linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);

  // Relative to the first pose, which here faces north: east becomes -y.
  std::vector<OxtsRecord> north = r;
  for (auto& x : north) x.yaw = M_PI / 2;
  EXPECT_LT((oxts_to_imu_poses(north)[1].translation() - Eigen::Vector3d(0, -east, 2)).norm(), 1e-9);

  // Velodyne poses: T_w_velo = T_w_imu * T_velo_imu^-1; the velodyne origin
  // of frame 0 sits at the velodyne's position in the IMU frame.
  Pose T_velo_imu = Pose::Identity();
  T_velo_imu.translation() << -0.8, 0.3, -0.8;  // IMU origin in velodyne coordinates
  const std::vector<Pose> velo = oxts_to_velo_poses(r, T_velo_imu);
  EXPECT_LT((velo[0].translation() - Eigen::Vector3d(0.8, -0.3, 0.8)).norm(), 1e-12);
  EXPECT_LT((velo[1].translation() - Eigen::Vector3d(east + 0.8, -0.3, 2.8)).norm(), 1e-9);
}

TEST(KittiRaw, Timestamps) {
  const fs::path path = fs::temp_directory_path() / ("roctomap_test_timestamps_" + std::to_string(::getpid()) + ".txt");
  std::ofstream(path) << "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.067476\n";
  const std::vector<double> t = read_raw_timestamps(path.string());
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0], 1317042145.964389445, 1e-6);  // calendar.timegm((2011, 9, 26, 13, 2, 25)) + .964389445
  EXPECT_NEAR(t[1] - t[0], 0.103086555, 1e-6);
  std::ofstream(path) << "2011-09-26 13:02:25.9\n2011-09-26 13:02\n";
  expect_data_error([&] { read_raw_timestamps(path.string()); }, path.string(), "line 2: expected 'YYYY-MM-DD");
  fs::remove(path);
}

TEST(Tracklets, MalformedXml) {
  const fs::path path = fs::temp_directory_path() / ("roctomap_test_tracklets_" + std::to_string(::getpid()) + ".xml");
  const std::string head = "<?xml version=\"1.0\"?>\n<!DOCTYPE boost_serialization>\n<boost_serialization version=\"9\">\n<tracklets>\n";
  const std::string pose = "<item><tx>1</tx><ty>2</ty><tz>-1</tz><rx>0</rx><ry>0</ry><rz>0.5</rz><state>1</state></item>\n";
  const std::string item = "<item><objectType>Car</objectType><h>1.5</h><w>1.6</w><l>4</l><first_frame>3</first_frame>\n"
                           "<poses><count>2</count><item_version>2</item_version>" + pose + pose + "</poses><finished>1</finished></item>\n";
  const auto write = [&](const std::string& text) { std::ofstream(path) << text; };

  write(head + "<count>1</count>\n" + item + "</tracklets>\n</boost_serialization>\n");
  const std::vector<Tracklet> ok = read_tracklets(path.string());
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].type, "Car");
  EXPECT_EQ(ok[0].first_frame, 3);
  EXPECT_EQ(ok[0].last_frame(), 4);
  EXPECT_DOUBLE_EQ(ok[0].poses[1].rz, 0.5);
  EXPECT_TRUE(boxes_at_frame(ok, 2).empty());
  const std::vector<TrackletBox> boxes = boxes_at_frame(ok, 4);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_LT((boxes[0].center - Eigen::Vector3d(1, 2, -0.25)).norm(), 1e-12);  // raised by h/2
  // Yaw 0.5, l/2 = 2 along the heading, w/2 = 0.8 across it, h/2 = 0.75 up.
  const Eigen::Vector3d heading(std::cos(0.5), std::sin(0.5), 0), across(-std::sin(0.5), std::cos(0.5), 0);
  EXPECT_TRUE(boxes[0].contains(boxes[0].center + 1.9 * heading));
  EXPECT_FALSE(boxes[0].contains(boxes[0].center + 2.1 * heading));
  EXPECT_TRUE(boxes[0].contains(boxes[0].center + 0.7 * across));
  EXPECT_FALSE(boxes[0].contains(boxes[0].center + 0.9 * across));
  EXPECT_FALSE(boxes[0].contains(boxes[0].center + Eigen::Vector3d(0, 0, 0.8)));

  const struct {
    std::string text, problem;
  } bad[] = {
      {head + "<count>1</count>\n" + item, "is never closed"},
      {head + "<count>1</count>\n" + item + "</tracklet>\n</boost_serialization>\n", "</tracklet> closes <tracklets>"},
      {head + "<count>2</count>\n" + item + "</tracklets>\n</boost_serialization>\n", "<count> is 2 but there are 1 items"},
      {head + "<count>1</count>\n" + std::string(item).replace(item.find("<h>1.5"), 6, "<h>1.x") + "</tracklets>\n</boost_serialization>\n",
       "<h> '1.x' is not a finite number"},
      {head + "<count>1</count>\n" + std::string(item).replace(item.find("<w>1.6</w>"), 10, "") + "</tracklets>\n</boost_serialization>\n",
       "missing <w>"},
      {"<tracklets><count>0</count></tracklets>", "expected <boost_serialization>"},
      {"", "expected the root element"},
      {head + "<count 1</count>", "'<' inside the start tag"},
  };
  for (const auto& b : bad) {
    write(b.text);
    expect_data_error([&] { read_tracklets(path.string()); }, path.string(), b.problem);
  }
  fs::remove(path);
}

TEST(KittiRaw, OpenValidates) {
  SKIP_WITHOUT_DRIVE();
  expect_data_error([&] { KittiRawDrive::open(kDay.string(), "2011_09_26_drive_9999_sync"); }, "drive_9999", "does not exist");

  // A copy of the drive's metadata with only 40 oxts records but scan 49: too few.
  const fs::path tmp = fs::temp_directory_path() / ("roctomap_test_kitti_raw_" + std::to_string(::getpid()));
  const fs::path drive = tmp / kDrive;
  fs::create_directories(drive / "oxts" / "data");
  fs::create_directories(drive / "velodyne_points" / "data");
  fs::copy_file(kDay / "calib_imu_to_velo.txt", tmp / "calib_imu_to_velo.txt");
  fs::copy_file(kDay / kDrive / "velodyne_points" / "timestamps.txt", drive / "velodyne_points" / "timestamps.txt");
  for (int k = 0; k < 40; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%010d.txt", k);
    fs::copy_file(kDay / kDrive / "oxts" / "data" / name, drive / "oxts" / "data" / name);
  }
  fs::copy_file(kDay / kDrive / "velodyne_points" / "data" / "0000000049.bin", drive / "velodyne_points" / "data" / "0000000049.bin");
  expect_data_error([&] { KittiRawDrive::open(tmp.string(), kDrive); }, "oxts", "has 40 oxts records for scans up to frame 49");
  fs::remove(tmp / "calib_imu_to_velo.txt");
  expect_data_error([&] { KittiRawDrive::open(tmp.string(), kDrive); }, "calib_imu_to_velo.txt", "cannot open");
  fs::remove_all(tmp);
}

TEST(KittiRaw, PosesAreASmoothDrive) {
  SKIP_WITHOUT_DRIVE();
  const KittiRawDrive drive = KittiRawDrive::open(kDay.string(), kDrive);
  ASSERT_EQ(drive.size(), 50u);
  double path = 0, max_step = 0;
  for (size_t i = 1; i < drive.size(); ++i) {
    const double step = (drive.pose(i).translation() - drive.pose(i - 1).translation()).norm();
    max_step = std::max(max_step, step);
    path += step;
    EXPECT_LT(step, 2.0) << "scan " << i;
    EXPECT_NEAR(drive.time(i) - drive.time(i - 1), 0.1, 0.02) << "scan " << i;
    // Roll and pitch stay small: the world z stays (nearly) up.
    EXPECT_GT((drive.pose(i).linear() * Eigen::Vector3d::UnitZ()).z(), 0.99);
  }
  std::cout << "[ drive    ] path length over " << drive.size() << " scans ("
            << drive.time(drive.size() - 1) - drive.time(0) << " s): " << path << " m, largest step " << max_step << " m\n";
  EXPECT_GT(path, 10.0);   // moving
  EXPECT_LT(path, 100.0);  // under 72 km/h over 4.9 s
}

TEST(KittiRaw, StaticStructureLinesUp) {
  SKIP_WITHOUT_DRIVE();
  const KittiRawDrive drive = KittiRawDrive::open(kDay.string(), kDrive);
  const Pose I = Pose::Identity();
  // The scans are not deskewed: at about 12 m/s a point straight behind the
  // car is displaced by up to 0.6 m against one straight ahead. Scan 10 sees
  // the structure of scan 0 from the same side; scan 40 (50 m on) sees it
  // behind itself, so its bound is looser (a 0.4 m shift brings its median
  // from 0.30 to 0.18 m).
  const struct {
    size_t scan;
    double max_posed, min_identity;
  } pairs[] = {{10, 0.3, 0.5}, {40, 0.4, 1.0}};
  for (const auto& c : pairs) {
    const double posed = median_static_distance(drive, 0, c.scan, drive.pose(0), drive.pose(c.scan));
    const double identity = median_static_distance(drive, 0, c.scan, I, I);
    std::cout << "[ align    ] scan " << c.scan << " vs scan 0, median nearest-neighbour distance of static points: "
              << posed << " m with poses, " << identity << " m with identity poses (inf: > 1 m)\n";
    EXPECT_LT(posed, c.max_posed) << "scan " << c.scan;
    // Identity poses fail the same bound by far: the check can fail.
    EXPECT_GT(identity, c.min_identity) << "scan " << c.scan;
    EXPECT_GT(identity, 5 * posed) << "scan " << c.scan;
  }
}

TEST(KittiRaw, LabelsMatchTracklets) {
  SKIP_WITHOUT_DRIVE();
  const KittiRawDrive drive = KittiRawDrive::open(kDay.string(), kDrive);
  ASSERT_TRUE(drive.has_labels());
  std::map<std::string, std::set<int>> tracks;  // type -> tracklets with a box in frames 0..49
  for (size_t i = 0; i < drive.size(); ++i)
    for (const TrackletBox& b : boxes_at_frame(drive.tracklets(), static_cast<int>(drive.frame(i)))) tracks[b.type].insert(b.tracklet);
  std::cout << "[ tracks   ] " << drive.tracklets().size() << " tracklets in the drive; in scans 0-49:";
  for (const auto& [type, ids] : tracks) std::cout << ' ' << type << ' ' << ids.size();
  std::cout << '\n';
  EXPECT_EQ(tracks["Car"].size(), 9u);
  EXPECT_EQ(tracks["Tram"].size(), 1u);
  EXPECT_EQ(tracks["Cyclist"].size(), 1u);
  EXPECT_EQ(tracks.size(), 3u);

  std::map<int32_t, size_t> total;
  for (size_t i = 0; i < drive.size(); ++i) {
    const Scan s = drive.scan(i);
    ASSERT_EQ(s.label.size(), s.size());
    ASSERT_EQ(s.instance.size(), s.size());
    EXPECT_EQ(s.index, static_cast<int64_t>(i));
    std::map<int32_t, size_t> count;
    for (size_t k = 0; k < s.size(); ++k) {
      ++count[s.label[k]];
      // A labelled point lies in the box of its instance.
      if (s.instance[k] != 0) {
        const Tracklet& t = drive.tracklets().at(s.instance[k] - 1);
        EXPECT_GE(static_cast<int>(i), t.first_frame);
        EXPECT_LE(static_cast<int>(i), t.last_frame());
      }
    }
    for (const auto& [c, n] : count) total[c] += n;
    const auto boxes = boxes_at_frame(drive.tracklets(), static_cast<int>(i));
    const bool has_car = std::any_of(boxes.begin(), boxes.end(), [](const TrackletBox& b) { return b.type == "Car"; });
    const bool has_tram = std::any_of(boxes.begin(), boxes.end(), [](const TrackletBox& b) { return b.type == "Tram"; });
    if (has_car) {
      EXPECT_GT(count[kCar], 0u) << "scan " << i;
    } else {
      EXPECT_EQ(count[kCar], 0u) << "scan " << i;
    }
    if (has_tram) {
      EXPECT_GT(count[kIgnoreLabel], 0u) << "scan " << i;  // a Tram box is "do not care"
    }
  }
  std::cout << "[ labels   ] points over 50 scans: background " << total[kBackground] << ", car " << total[kCar]
            << ", cyclist " << total[kCyclist] << ", pedestrian " << total[kPedestrian] << ", ignore " << total[kIgnoreLabel]
            << '\n';
  EXPECT_EQ(total[kPedestrian], 0u);
  EXPECT_GT(total[kCyclist], 0u);
}
