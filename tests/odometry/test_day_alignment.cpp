// Days without poses: estimated by odometry and aligned to the map of the
// days before, on a tiny simulated lot with its poses withheld (compared
// with the withheld poses); a day that does not overlap the map is refused;
// a day that loses part of its recording and drifts inside the map is
// refused; the registration map in map.h5 round-trips and old files have none.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>

#include "common/data_testing.hpp"
#include "common/sim_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "core/classes.hpp"
#include "core/hdf5_io.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"
#include "odometry/metrics.hpp"
#include "odometry/synthetic_scene.hpp"
#include "pipeline/day_odometry.hpp"
#include "pipeline/day_poses.hpp"
#include "pipeline/experiment_stages.hpp"
#include "pipeline/registration_map_file.hpp"

namespace roctomap::pipeline {
namespace {

namespace fs = std::filesystem;

class DayAlignment : public testing::TempDirTest {
 protected:
  // Three short days of closely spaced scans (one per second of the drive).
  void simulate(int days) {
    sim::SimConfig cfg = sim::preset("small");
    cfg.days = days;
    cfg.scans_per_day = 25;
    cfg.turn_stride = 10;
    cfg.sensor.azimuth_steps = 512;
    cfg.bev_days = {};
    sim::simulate_dataset(cfg, path("truth"));
    fs::copy(path("truth"), path("withheld"), fs::copy_options::recursive);
    for (int d = 1; d <= days; ++d) fs::remove(fs::path(path("withheld")) / "sequences" / day(d) / "poses.txt");
  }
  static std::string day(int d) {
    char b[8];
    std::snprintf(b, sizeof b, "%02d", d);
    return b;
  }
  const data::ClassMap cm_ = data::default_semantickitti_class_map();
};

using Cell = std::tuple<int, int, int>;
Cell cell_of(const Eigen::Vector3d& p, double res) {
  return {static_cast<int>(std::floor(p.x() / res)), static_cast<int>(std::floor(p.y() / res)),
          static_cast<int>(std::floor(p.z() / res))};
}

// The acceptance test of issue 16 item 7: ATE at most 0.10 m in the world
// frame (no alignment beyond the gauge of day 1's first pose) and 85 % of car
// points in the same 0.4 m cell (93 and 95 % measured).
TEST_F(DayAlignment, ParkedCarsLandInTheSameCellsOnEveryDay) {
  simulate(2);
  const DayPoses est = prepare_day_poses(path("withheld"), {"01", "02"}, path("out"), cm_, std::nullopt, 1,
                                         DayOdometryConfig{}, false);
  ASSERT_EQ(est.pose_files.size(), 2u);
  ASSERT_EQ(est.map.days().size(), 2u);
  // The estimated world is day 1's first scan; the truth's differs by a fixed transform (the gauge).
  data::Pose gauge = data::Pose::Identity();
  for (const std::string d : {"01", "02"}) {
    const auto truth = data::SemanticKittiSequence::open(path("truth"), d, cm_);
    const auto mine = data::SemanticKittiSequence::open(path("withheld"), d, cm_, {est.pose_files.at(d)});
    ASSERT_EQ(mine.size(), truth.size());
    if (d == "01") gauge = truth.pose(0) * mine.pose(0).inverse();
    std::vector<odometry::Pose> t, e;
    size_t car_points = 0, same_cell = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      t.push_back(truth.pose(i));
      e.push_back(gauge * mine.pose(i));
      const data::Scan scan = truth.scan(i);
      for (size_t k = 0; k < scan.size(); ++k) {
        if (scan.label[k] != kCar) continue;
        const Eigen::Vector3d p = scan.point(k).cast<double>();
        ++car_points;
        same_cell += cell_of(t.back() * p, 0.4) == cell_of(e.back() * p, 0.4);
      }
    }
    const odometry::AbsoluteError ate = odometry::absolute_trajectory_error(t, e, false);
    EXPECT_LT(ate.rms, 0.10) << "day " << d;
    ASSERT_GT(car_points, 1000u) << "day " << d;
    // Cell boundaries cut some points whatever the error; 0.4 m cells and centimetre errors leave most in place.
    EXPECT_GT(double(same_cell) / double(car_points), 0.85) << "day " << d;
  }
  // A second call over the same output folder reuses the estimated poses.
  const auto before = fs::last_write_time(est.pose_files.at("02"));
  const DayPoses again = prepare_day_poses(path("withheld"), {"01", "02"}, path("out"), cm_, std::nullopt, 1,
                                           DayOdometryConfig{}, false);
  EXPECT_EQ(fs::last_write_time(again.pose_files.at("02")), before);
}

TEST_F(DayAlignment, TheExperimentsEstimatedDatasetLinksTheScansAndHoldsPosesNearTheTruth) {
  simulate(1);
  const nlohmann::json out = estimated_poses_stage(path("truth"), {"01"}, path("est"));
  const fs::path seq = fs::path(path("est")) / "sequences" / "01";
  EXPECT_TRUE(fs::is_symlink(seq / "velodyne"));
  EXPECT_TRUE(fs::is_symlink(seq / "labels"));
  const auto truth = data::SemanticKittiSequence::open(path("truth"), "01", cm_);
  const auto est = data::SemanticKittiSequence::open(path("est"), "01", cm_);
  ASSERT_EQ(est.size(), truth.size());
  EXPECT_EQ(est.scan(3).label, truth.scan(3).label);
  EXPECT_LT((est.pose(0).matrix() - truth.pose(0).matrix()).norm(), 1e-12);  // the gauge
  double worst = 0;
  for (size_t i = 0; i < est.size(); ++i)
    worst = std::max(worst, (est.pose(i).translation() - truth.pose(i).translation()).norm());
  EXPECT_LT(worst, 0.2);
  EXPECT_LT(out["01"]["ate_m"].get<double>(), 0.10);
  // Rerun into the same folder: the links are replaced, not followed.
  estimated_poses_stage(path("truth"), {"01"}, path("est"));
  EXPECT_TRUE(fs::exists(fs::path(path("truth")) / "sequences" / "01" / "velodyne" / "000000.bin"));
}

TEST_F(DayAlignment, ADayThatDoesNotOverlapTheMapIsRefused) {
  simulate(1);
  // Day 02: the walled yard of the odometry tests, somewhere else entirely
  // (and tipped on its side, so that not even its floor looks like the lot's).
  const fs::path seq = fs::path(path("withheld")) / "sequences" / "02";
  fs::create_directories(seq / "velodyne");
  std::vector<double> times;
  for (int k = 0; k < 3; ++k) {
    std::vector<float> xyz;
    const Eigen::Matrix3d tip = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
    for (const Eigen::Vector3d& p : testing::yard_scan(testing::yard_pose(k), 360)) {
      const Eigen::Vector3d q = tip * p;
      xyz.insert(xyz.end(), {float(q.x()), float(q.y()), float(q.z())});
    }
    char name[32];
    std::snprintf(name, sizeof name, "%06d.bin", k);
    data::write_velodyne_bin((seq / "velodyne" / name).string(), xyz);
    times.push_back(0.1 * k);
  }
  data::write_times((seq / "times.txt").string(), times);
  try {
    prepare_day_poses(path("withheld"), {"01", "02"}, path("out"), cm_, std::nullopt, 1, DayOdometryConfig{}, false);
    ADD_FAILURE() << "no DayAlignmentError";
  } catch (const DayAlignmentError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("day 02 does not align with the map of day 01"), std::string::npos) << msg;
    EXPECT_NE(msg.find(seq.string()), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(fs::path(path("out")) / "poses" / "02" / "poses.txt"));  // nothing written for it
}

// Day `to` of `dir`: the scans `keep` of day `from` (renumbered), their times,
// calib.txt, and no poses.txt.
void copy_scans(const fs::path& dir, const std::string& from, const std::string& to, const std::vector<size_t>& keep) {
  const fs::path src = dir / "sequences" / from, dst = dir / "sequences" / to;
  fs::create_directories(dst / "velodyne");
  fs::create_directories(dst / "labels");
  const std::vector<double> times = data::read_times((src / "times.txt").string());
  std::vector<double> kept;
  char a[32], b[32];
  for (size_t k = 0; k < keep.size(); ++k) {
    for (const auto& [sub, ext] : {std::pair{"velodyne", "bin"}, std::pair{"labels", "label"}}) {
      std::snprintf(a, sizeof a, "%06zu.%s", keep[k], ext);
      std::snprintf(b, sizeof b, "%06zu.%s", k, ext);
      fs::copy_file(src / sub / a, dst / sub / b);
    }
    kept.push_back(times.at(keep[k]));
  }
  data::write_times((dst / "times.txt").string(), kept);
  fs::copy_file(src / "calib.txt", dst / "calib.txt");
}

// Issue 16 item 5: the small preset's lot (one scan per 3.2 m), day 01 with
// its poses; day 02 without them and with two scans (6.4 m of the drive)
// lost from the recording. The constant-velocity guess is then 6.4 m behind,
// ICP settles on a wrong fit and the day went on 6.8 m off (world ATE 7.8 m)
// with 86 % of its first scan aligned and no refusal; the prior-map fit of
// the scan after the gap is 0.28 against a median of 0.94 before it. The
// same scans without the gap are not refused, against a sparser map either.
TEST_F(DayAlignment, ADayThatLosesPartOfItsRecordingAndDriftsInsideTheMapIsRefused) {
  testing::simulate_tiny_lot(path("lot"), 2, 80, 512);
  const fs::path lot = path("lot");
  std::vector<size_t> intact, gap;
  for (size_t i = 0; i < 16; ++i) {
    intact.push_back(i);
    if (i < 10 || i > 11) gap.push_back(i);
  }
  copy_scans(lot, "02", "03", intact);
  copy_scans(lot, "02", "04", gap);
  // Scans 0-15 of day 02, intact: aligned, not refused, on the withheld poses.
  const DayPoses good = prepare_day_poses(lot.string(), {"01", "03"}, path("out"), cm_, std::nullopt, 1,
                                          DayOdometryConfig{}, false);
  const auto truth = data::SemanticKittiSequence::open(lot.string(), "02", cm_);
  const auto mine = data::SemanticKittiSequence::open(lot.string(), "03", cm_, {good.pose_files.at("03")});
  double worst = 0;
  for (size_t i = 0; i < mine.size(); ++i)
    worst = std::max(worst, (mine.pose(i).translation() - truth.pose(i).translation()).norm());
  EXPECT_LT(worst, 0.2);
  // Nor against a map of every 8th scan of day 01 (25.6 m apart: good scans fit 0.60-0.86, not 0.88-0.98).
  EXPECT_NO_THROW(prepare_day_poses(lot.string(), {"01", "03"}, path("sparse"), cm_, std::nullopt, 8,
                                    DayOdometryConfig{}, false));
  // With the gap and the check off, the day is tracked on metres off (scan 10 of day 04 is scan 12 of day 02).
  DayOdometryConfig unchecked;
  unchecked.min_relative_prior_fit = 0;
  const DayPoses off = prepare_day_poses(lot.string(), {"01", "04"}, path("unchecked"), cm_, std::nullopt, 1,
                                         unchecked, false);
  const auto drifted = data::SemanticKittiSequence::open(lot.string(), "04", cm_, {off.pose_files.at("04")});
  ASSERT_EQ(drifted.size(), 14u);
  EXPECT_GT((drifted.pose(13).translation() - truth.pose(15).translation()).norm(), 3.0);
  // With the gap: refused at the scan after it, naming the day, the scan and the fit; nothing written.
  try {
    prepare_day_poses(lot.string(), {"01", "04"}, path("out"), cm_, std::nullopt, 1, DayOdometryConfig{}, false);
    ADD_FAILURE() << "no DayAlignmentError";
  } catch (const DayAlignmentError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find((lot / "sequences" / "04").string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("day 04 drifted off the map of day 01 at scan 10: only "), std::string::npos) << msg;
    EXPECT_NE(msg.find("for the day's scans before it (the median; at least 75% of that needed)"), std::string::npos)
        << msg;
  }
  EXPECT_FALSE(fs::exists(fs::path(path("out")) / "poses" / "04" / "poses.txt"));
}

// The first scan's backstop (min_first_scan_prior_fit): a day whose first
// scan fits the earlier days' map worse than asked is refused before its
// poses are written. Asked for more than any fit can be (a fit is a share of
// points), the good day of the test above is refused at its first scan; the
// default lets it through.
TEST_F(DayAlignment, AFirstScanThatFitsThePriorMapTooLittleIsRefused) {
  testing::simulate_tiny_lot(path("lot"), 2, 80, 512);
  const fs::path lot = path("lot");
  std::vector<size_t> first;
  for (size_t i = 0; i < 6; ++i) first.push_back(i);
  copy_scans(lot, "02", "03", first);
  DayOdometryConfig strict;
  strict.min_first_scan_prior_fit = 1.01;
  try {
    prepare_day_poses(lot.string(), {"01", "03"}, path("strict"), cm_, std::nullopt, 1, strict, false);
    ADD_FAILURE() << "no DayAlignmentError";
  } catch (const DayAlignmentError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find((lot / "sequences" / "03").string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("day 03 does not align with the map of day 01: after registration only "), std::string::npos)
        << msg;
    EXPECT_NE(msg.find("(at least 101% needed); does the day start where day 01 started?"), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(fs::path(path("strict")) / "poses" / "03" / "poses.txt"));
  const DayPoses good = prepare_day_poses(lot.string(), {"01", "03"}, path("out"), cm_, std::nullopt, 1,
                                          DayOdometryConfig{}, false);
  EXPECT_TRUE(fs::exists(good.pose_files.at("03")));
}

TEST_F(DayAlignment, RegistrationMapRoundTripsInsideAMapFileAndOldFilesHaveNone) {
  odometry::RegistrationMap map(1.0, 5);
  data::Pose start = data::Pose::Identity();
  start.translation() = Eigen::Vector3d(1, 2, 3);
  map.begin_day("01", start);
  map.add_scan(testing::yard_scan(testing::yard_pose(0), 90), testing::yard_pose(0));
  map.end_day();
  map.begin_day("02", testing::yard_pose(3));
  map.add_scan(testing::yard_scan(testing::yard_pose(3), 90), testing::yard_pose(3));
  map.end_day();
  // An "old" map file: any HDF5 file without the group.
  const std::string file = path("map.h5");
  core::write_file(file, [](const core::Hdf5File& f) { core::write_attr_i64(f, "/", "format_version", 1); });
  EXPECT_FALSE(read_registration_map(file).has_value());
  write_registration_map(file, map);
  write_registration_map(file, map);  // replaces the group
  const std::optional<odometry::RegistrationMap> back = read_registration_map(file);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->points(), map.points());
  ASSERT_EQ(back->days().size(), 2u);
  EXPECT_EQ(back->days()[1].name, "02");
  EXPECT_EQ(back->days()[0].end, map.days()[0].end);
  EXPECT_LT((back->days()[0].start.matrix() - start.matrix()).norm(), 1e-15);
  EXPECT_EQ(back->voxels().num_points(), map.voxels().num_points());
  // The map after day 01 alone is the prefix.
  EXPECT_EQ(map.first_days(1).points().size(), map.days()[0].end);
  // Another version is refused, naming the file.
  {
    const core::QuietHdf5 quiet;
    core::Hdf5File f{file, core::Handle(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose)};
    ASSERT_TRUE(f.id.ok());
    ASSERT_GE(H5Adelete_by_name(f.get(), "/registration_map", "format_version", H5P_DEFAULT), 0);
    core::write_attr_i64(f, "/registration_map", "format_version", 2);
  }
  testing::expect_data_error([&] { read_registration_map(file); }, file, "registration map format version 2");
}

}  // namespace
}  // namespace roctomap::pipeline
