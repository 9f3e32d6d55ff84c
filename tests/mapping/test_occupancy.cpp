// Occupancy (Sec. III-C): with retention 0 our insertion must give exactly the
// tree of plain OcTree::insertPointCloud (every leaf's key, depth and
// log-odds, bit for bit), over scans of a simulated day with points beyond
// max_range, at the origin and NaN; retention keeps a cell that was hit from
// being cleared for retention_s seconds.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>

#include "mapping/occupancy.hpp"
#include "sim/hdl32_sensor.hpp"
#include "sim/parking_lot.hpp"
#include "sim/scene.hpp"

// The reference is OctoMap's code as this build compiles it: its templates
// are instantiated in our objects (with -march=native g++ fuses some of the
// ray geometry's multiply-adds), and those copies are the ones that run,
// also for calls from liboctomap. OccupancyMap calls the same computeRayKeys.

using namespace roctomap;
using namespace roctomap::mapping;

namespace {

// The reference: plain OctoMap with the same parameters.
std::unique_ptr<octomap::OcTree> reference_tree(const OccupancyConfig& c) {
  auto t = std::make_unique<octomap::OcTree>(c.resolution);
  t->setProbHit(c.prob_hit);
  t->setProbMiss(c.prob_miss);
  t->setClampingThresMin(c.clamp_min);
  t->setClampingThresMax(c.clamp_max);
  return t;
}

// Non-finite points are left out of the reference cloud (OctoMap's handling
// of them is undefined behaviour: floor(NaN) cast to int).
void reference_insert(octomap::OcTree& tree, const std::vector<float>& xyz, const Eigen::Vector3d& origin,
                      double max_range) {
  octomap::Pointcloud cloud;
  for (size_t i = 0; i + 2 < xyz.size(); i += 3)
    if (std::isfinite(xyz[i]) && std::isfinite(xyz[i + 1]) && std::isfinite(xyz[i + 2]))
      cloud.push_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  tree.insertPointCloud(cloud, octomap::point3d(float(origin.x()), float(origin.y()), float(origin.z())), max_range,
                        false, false);
}

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

// Same nodes (count), same leaves in the same order with the same key, depth
// and log-odds bits.
void expect_identical(const octomap::OcTree& ours, const octomap::OcTree& ref, const std::string& what) {
  ASSERT_EQ(ours.size(), ref.size()) << what;
  ASSERT_EQ(ours.calcNumNodes(), ref.calcNumNodes()) << what;
  auto a = ours.begin_leafs(), b = ref.begin_leafs();
  size_t i = 0;
  for (; a != ours.end_leafs() && b != ref.end_leafs(); ++a, ++b, ++i) {
    ASSERT_EQ(a.getKey(), b.getKey()) << what << " leaf " << i;
    ASSERT_EQ(a.getDepth(), b.getDepth()) << what << " leaf " << i;
    ASSERT_EQ(bits(a->getLogOdds()), bits(b->getLogOdds()))
        << what << " leaf " << i << ": " << a->getLogOdds() << " vs " << b->getLogOdds();
  }
  EXPECT_TRUE(a == ours.end_leafs() && b == ref.end_leafs()) << what << ": leaf counts differ";
}

struct WorldScan {
  std::vector<float> xyz;  // [n, 3] world frame
  Eigen::Vector3d origin;
  double time;
};

// Scans of a simulated day (the paper's 2,170 azimuth steps or fewer), in the
// world frame, with a few special points appended: NaN, exactly at the
// origin, beyond max_range, at max_range.
std::vector<WorldScan> simulated_day(int scans, int azimuth_steps, double every_s, uint64_t seed) {
  const sim::ParkingLot lot(sim::LotConfig{}, seed, 1);
  const sim::Day day = lot.day(1);
  const sim::Scene scene(lot.ground(), day.statics);
  sim::Hdl32Config sensor;
  sensor.azimuth_steps = azimuth_steps;
  std::vector<WorldScan> out;
  std::vector<sim::Primitive> movers;
  for (int i = 0; i < scans; ++i) {
    const double t = 20.0 + every_s * i;
    const Eigen::Isometry3d pose = lot.robot_pose(day, t);
    movers.clear();
    sim::movers_at(day, t, movers);
    const sim::LidarScan s = sim::scan_hdl32(scene, movers, pose, sensor, 1000 + i);
    WorldScan w;
    w.origin = pose.translation();
    w.time = t;
    for (size_t p = 0; p < s.size(); ++p) {
      const Eigen::Vector3d q = pose * Eigen::Vector3d(s.xyz[3 * p], s.xyz[3 * p + 1], s.xyz[3 * p + 2]);
      w.xyz.insert(w.xyz.end(), {float(q.x()), float(q.y()), float(q.z())});
    }
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Eigen::Vector3f o = w.origin.cast<float>();
    w.xyz.insert(w.xyz.end(), {nan, 1.0f, 2.0f, o.x(), o.y(), o.z(), o.x() + 80.0f, o.y() + 3.0f, o.z() + 1.0f,
                               o.x(), o.y() - 60.0f, o.z(), o.x() - 100.0f, o.y() - 70.0f, o.z() + 20.0f});
    out.push_back(std::move(w));
  }
  return out;
}

}  // namespace

TEST(Occupancy, IdenticalToInsertPointCloudOverASimulatedDay) {
  OccupancyConfig cfg;
  cfg.retention_s = 0.0;
  const auto scans = simulated_day(8, 1024, 7.0, 3);
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    OccupancyMap map(cfg);
    auto ref = reference_tree(cfg);
    for (size_t i = 0; i < scans.size(); ++i) {
      const auto& s = scans[i];
      ScanInsertion ins;
      map.insert(s.xyz.data(), s.xyz.size() / 3, s.origin, s.time, &ins);
      reference_insert(*ref, s.xyz, s.origin, cfg.max_range);
      expect_identical(map.tree(), *ref, "threads " + std::to_string(threads) + " scan " + std::to_string(i));
      EXPECT_EQ(ins.retained, 0);
      // The special points: NaN invalid, origin valid, beyond max_range invalid.
      const size_t n = s.xyz.size() / 3;
      EXPECT_EQ(ins.point_valid[n - 5], 0);
      EXPECT_EQ(ins.point_valid[n - 4], 1);
      EXPECT_EQ(ins.point_valid[n - 3], 0);
      EXPECT_EQ(ins.point_valid[n - 1], 0);
    }
  }
}

// Scans from nearly one pose drive cells to the clamps, so that later scans
// meet pruned nodes (early aborts, expansions); the movers change cells.
TEST(Occupancy, IdenticalWithClampedAndPrunedCells) {
  OccupancyConfig cfg;
  cfg.retention_s = 0.0;
  const auto scans = simulated_day(14, 256, 0.7, 8);
  OccupancyMap map(cfg);
  auto ref = reference_tree(cfg);
  for (size_t i = 0; i < scans.size(); ++i) {
    const auto& s = scans[i];
    map.insert(s.xyz.data(), s.xyz.size() / 3, s.origin, s.time, nullptr);
    reference_insert(*ref, s.xyz, s.origin, cfg.max_range);
    expect_identical(map.tree(), *ref, "scan " + std::to_string(i));
  }
  size_t pruned = 0, clamped = 0;
  for (auto it = ref->begin_leafs(); it != ref->end_leafs(); ++it) {
    pruned += it.getDepth() < 16;
    clamped += it->getLogOdds() <= ref->getClampingThresMinLog() || it->getLogOdds() >= ref->getClampingThresMaxLog();
  }
  EXPECT_GT(pruned, 1000u);
  EXPECT_GT(clamped, 1000u);
}

// The general path (no grid: a scan too large for max_grid_blocks) gives the
// same tree.
TEST(Occupancy, GeneralPathIdenticalToInsertPointCloud) {
  const auto scans = simulated_day(3, 512, 9.0, 5);
  for (size_t max_blocks : {size_t{32768}, size_t{1}}) {
    OccupancyConfig cfg;
    cfg.retention_s = 0.0;
    cfg.max_grid_blocks = max_blocks;
    OccupancyMap map(cfg);
    auto ref = reference_tree(cfg);
    for (size_t i = 0; i < scans.size(); ++i) {
      const auto& s = scans[i];
      map.insert(s.xyz.data(), s.xyz.size() / 3, s.origin, s.time, nullptr);
      reference_insert(*ref, s.xyz, s.origin, cfg.max_range);
      expect_identical(map.tree(), *ref, "max_grid_blocks " + std::to_string(max_blocks) + " scan " + std::to_string(i));
    }
  }
}

// With retention, the grid path and the general path (one time lookup per
// free cell) agree on the tree, the counts and the times, scan after scan.
TEST(Occupancy, RetentionSameOnBothPaths) {
  const auto scans = simulated_day(4, 512, 2.0, 6);
  OccupancyConfig cfg;
  cfg.retention_s = 5.0;  // some cells retained, some released within the scans
  OccupancyConfig general = cfg;
  general.max_grid_blocks = 1;
  OccupancyMap a(cfg), b(general);
  int64_t retained = 0;
  for (size_t i = 0; i < scans.size(); ++i) {
    const auto& s = scans[i];
    ScanInsertion ia, ib;
    a.insert(s.xyz.data(), s.xyz.size() / 3, s.origin, s.time, &ia);
    b.insert(s.xyz.data(), s.xyz.size() / 3, s.origin, s.time, &ib);
    expect_identical(a.tree(), b.tree(), "scan " + std::to_string(i));
    EXPECT_EQ(ia.retained, ib.retained) << "scan " << i;
    EXPECT_EQ(ia.free_updates, ib.free_updates) << "scan " << i;
    EXPECT_EQ(ia.occupied_updates, ib.occupied_updates) << "scan " << i;
    EXPECT_EQ(ia.point_key, ib.point_key);
    EXPECT_EQ(ia.point_valid, ib.point_valid);
    retained += ia.retained;
  }
  EXPECT_GT(retained, 0);
  std::stringstream sa, sb;
  std::vector<uint64_t> ka, kb;
  std::vector<double> ta, tb;
  a.write(sa, &ka, &ta);
  b.write(sb, &kb, &tb);
  EXPECT_EQ(ka, kb);
  EXPECT_EQ(ta, tb);
}

TEST(Occupancy, PointKeysAndCounts) {
  OccupancyConfig cfg;
  cfg.retention_s = 0.0;
  OccupancyMap map(cfg);
  const std::vector<float> xyz = {5.1f, 0.3f, 0.1f, 5.15f, 0.35f, 0.05f, 200.0f, 0.0f, 0.0f};
  ScanInsertion ins;
  map.insert(xyz.data(), 3, Eigen::Vector3d(0.1, 0.1, 0.1), 0.0, &ins);
  ASSERT_EQ(ins.point_key.size(), 3u);
  EXPECT_EQ(ins.point_key[0], map.tree().coordToKey(octomap::point3d(5.1f, 0.3f, 0.1f)));
  EXPECT_EQ(ins.point_key[0], ins.point_key[1]);
  EXPECT_EQ(ins.point_valid[0], 1);
  EXPECT_EQ(ins.point_valid[2], 0);
  EXPECT_EQ(ins.occupied_updates, 1);
  // The 200 m point clears 60 m of x: 150 cells from the origin cell on, less
  // the endpoint cell of the other two (occupied wins).
  EXPECT_EQ(ins.free_updates, 149);
  EXPECT_TRUE(map.occupied(ins.point_key[0]));
}

// Sec. III-C: a cell hit at t = 0 and crossed by rays at t = 100 s stays
// occupied with a retention of 300 s and is cleared by rays at t = 400 s.
TEST(Occupancy, RetentionKeepsAHitCellForRetentionSeconds) {
  const std::vector<float> hit = {10.1f, 0.2f, 0.2f};    // the cell (25, 0, 0) from the origin cell
  const std::vector<float> behind = {20.1f, 0.2f, 0.2f};  // a ray through it
  const Eigen::Vector3d origin(0.2, 0.2, 0.2);
  for (double retention : {0.0, 300.0}) {
    OccupancyConfig cfg;
    cfg.retention_s = retention;
    OccupancyMap map(cfg);
    auto ref = reference_tree(cfg);
    ScanInsertion ins;
    map.insert(hit.data(), 1, origin, 0.0, &ins);
    reference_insert(*ref, hit, origin, cfg.max_range);
    const octomap::OcTreeKey k = ins.point_key[0];
    EXPECT_EQ(map.last_occupied(k), 0.0);
    EXPECT_TRUE(map.occupied(k));
    // Three crossings at 100 s would clear it in plain OctoMap (0.85 - 3 * 0.41 < 0).
    for (int r = 0; r < 3; ++r) {
      map.insert(behind.data(), 1, origin, 100.0 + r, &ins);
      reference_insert(*ref, behind, origin, cfg.max_range);
      EXPECT_EQ(ins.retained, retention > 0 ? 1 : 0);
    }
    if (retention > 0) {
      EXPECT_TRUE(map.occupied(k)) << "retained";
    } else {
      EXPECT_FALSE(map.occupied(k));
      expect_identical(map.tree(), *ref, "retention 0");
    }
    for (int r = 0; r < 3; ++r) {
      map.insert(behind.data(), 1, origin, 400.0 + r, &ins);
      EXPECT_EQ(ins.retained, 0);
    }
    EXPECT_FALSE(map.occupied(k)) << "retention " << retention;
    EXPECT_EQ(map.last_occupied(k), 0.0);
    EXPECT_EQ(map.last_occupied(ins.point_key[0]), 402.0);
  }
}

// A map of a few scans of simulated day 2, written with write().
struct WrittenMap {
  OccupancyMap map;
  std::stringstream stream;
  std::vector<uint64_t> keys;
  std::vector<double> times;
  WrittenMap(const OccupancyConfig& cfg, int azimuth_steps, int scans) : map(cfg) {
    for (const auto& s : simulated_day(2, azimuth_steps, 5.0, scans))
      map.insert(s.xyz.data(), s.xyz.size() / 3, s.origin, s.time, nullptr);
    map.write(stream, &keys, &times);
  }
};

TEST(Occupancy, WriteReadRoundTrip) {
  OccupancyConfig cfg;
  WrittenMap w(cfg, 256, 4);
  OccupancyMap& map = w.map;
  std::stringstream& ss = w.stream;
  const std::vector<uint64_t>& keys = w.keys;
  const std::vector<double>& times = w.times;
  OccupancyMap back(cfg);
  back.read(ss, keys, times);
  expect_identical(back.tree(), map.tree(), "round trip");
  ASSERT_FALSE(keys.empty());
  for (size_t i = 0; i < keys.size(); i += 97)
    EXPECT_EQ(back.last_occupied(OccupancyMap::unpack(keys[i])), times[i]);
  // The next scan updates both alike.
  const auto more = simulated_day(3, 256, 5.0, 4);
  map.insert(more[2].xyz.data(), more[2].xyz.size() / 3, more[2].origin, more[2].time, nullptr);
  back.insert(more[2].xyz.data(), more[2].xyz.size() / 3, more[2].origin, more[2].time, nullptr);
  expect_identical(back.tree(), map.tree(), "after one more scan");
}

// A damaged .ot stream is refused before libOctomap reads it (its reader
// recurses on an uninitialised byte past the end of a truncated stream).
TEST(Occupancy, DamagedTreeStreamsAreRefused) {
  OccupancyConfig cfg;
  const std::string good = WrittenMap(cfg, 64, 2).stream.str();
  EXPECT_NO_THROW(check_tree_stream(good));
  const size_t data = good.find("data\n") + 5;
  ASSERT_LT(data, good.size());

  auto refused = [&](const std::string& bytes, const std::string& why, const char* what) {
    try {
      check_tree_stream(bytes);
      ADD_FAILURE() << "accepted " << what;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << what << ": " << e.what();
    }
    std::istringstream in(bytes);
    OccupancyMap m(cfg);
    EXPECT_THROW(m.read(in, {}, {}), std::runtime_error) << what;
  };
  refused(good.substr(0, good.size() - 1), "end early", "a stream one byte short");
  refused(good.substr(0, data + 7), "end early", "a stream cut in the second node");
  refused(good + "x", "after the last node", "a byte after the last node");
  refused("", "Octomap OcTree file", "an empty stream");
  refused(good.substr(0, data - 5), "no 'data' line", "a header without data");
  std::string other = good;
  other.replace(other.find("id OcTree"), 9, "id OcTrez");
  refused(other, "not OcTree", "another tree type");
  std::string fewer = good;
  const size_t s = fewer.find("size ");
  fewer.replace(s, fewer.find('\n', s) - s, "size 3");
  refused(fewer, "more nodes than", "a node count too small");
  std::string nan = good;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + data, &q, sizeof q);
  refused(nan, "not finite", "NaN log-odds");
  // A chain of single children 17 levels deep: below the leaf depth.
  std::string deep = "# Octomap OcTree file\nid OcTree\nsize 18\nres 0.4\ndata\n";
  for (int d = 0; d <= 17; ++d) {
    const float v = 0.5f;
    deep.append(reinterpret_cast<const char*>(&v), sizeof v);
    deep.push_back(d < 17 ? '\x01' : '\x00');
  }
  refused(deep, "depth 16 has children", "a node below the leaf depth");
}

// Points outside the tree, up to a corrupt file's 1e30, are never hits and
// give the tree plain OctoMap gives, on both paths, with or without a range
// limit, where OctoMap's own key computation would be undefined behaviour on
// them (the ASan/UBSan build runs this).
TEST(Occupancy, PointsFarOutsideTheTreeAsOctoMap) {
  const float far = 1e30f;
  for (double max_range : {60.0, -1.0})
    for (size_t blocks : {size_t{32768}, size_t{1}}) {
      OccupancyConfig cfg;
      cfg.max_range = max_range;
      cfg.max_grid_blocks = blocks;
      // Two near points and one outside the tree that OctoMap handles (20 km:
      // its key is computed without overflow and is out of range).
      std::vector<float> xyz = {3.0f, 1.0f, 0.5f, -4.0f, 2.0f, 1.0f, 20000.0f, 0.0f, 0.0f};
      const std::vector<float> farther = {far, 0.0f, 0.0f, 0.0f, -far, 1.0f, 1.0f, 1.0f, far};
      OccupancyMap ours(cfg);
      auto ref = reference_tree(cfg);
      // With a range limit OctoMap cuts even the 1e30 rays without a key
      // computation (their direction is zero: the norm overflows), so the
      // reference takes them; without one it computes their keys: left out.
      std::vector<float> for_ref = xyz;
      if (max_range >= 0) for_ref.insert(for_ref.end(), farther.begin(), farther.end());
      reference_insert(*ref, for_ref, Eigen::Vector3d(0.1, 0.2, 0.3), max_range);
      xyz.insert(xyz.end(), farther.begin(), farther.end());
      ScanInsertion ins;
      ours.insert(xyz.data(), xyz.size() / 3, Eigen::Vector3d(0.1, 0.2, 0.3), 0.0, &ins);
      expect_identical(ours.tree(), *ref, "far points, max_range " + std::to_string(max_range));
      for (size_t i = 2; i < xyz.size() / 3; ++i) EXPECT_EQ(ins.point_valid[i], 0) << "point " << i;
      // An origin far outside: no rays at all, and no crash.
      OccupancyMap lost(cfg);
      lost.insert(xyz.data(), xyz.size() / 3, Eigen::Vector3d(1e30, 0, 0), 0.0, &ins);
    }
}
