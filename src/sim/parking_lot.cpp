// The simulated parking lot: laid out once (structure, bays, container sites
// and the parked cars of all days), then asked for one day at a time (its
// robot loop, static world and movers). The parts are in lot_structure.cpp,
// parked_cars.cpp, day_movers.cpp and movers.cpp.
#include "sim/parking_lot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/hash_rng.hpp"
#include "sim/labels.hpp"
#include "sim/lot_days.hpp"

namespace roctomap::sim {
namespace {

using namespace lot;

// Robot: a loop east along aisle 1, north, west along aisle 3, south and
// home, a little off the centre lines and at a slightly different speed
// every day.
void draw_robot_loop(Day& day, const LotConfig& cfg, nn::Rng& rng) {
  auto j = [&] { return rng.uniform(-0.3f, 0.3f); };
  const double xw = kWestX + j(), xe = kEastX + j(), xw2 = kWestX + j();
  const double y1 = kAisleY[0] + j(), y3 = kAisleY[2] + j();
  day.robot_path = Path2({{xw, -1.0 + j()}, {xw, y1}, {xe, y1}, {xe, y3}, {xw2, y3}, {xw2, -1.0}}, 3.0);
  day.robot_speed = cfg.robot_speed * rng.uniform(0.9f, 1.1f);
  day.vibration_phase = rng.uniform(0.0f, 6.2831853f);
}

}  // namespace

ParkingLot::ParkingLot(const LotConfig& cfg, uint64_t seed, int days) : cfg_(cfg), seed_(seed), days_(days) {
  if (days < 1) throw std::invalid_argument("simulated parking lot: days must be at least 1");
  nn::Rng rng(hash_key(seed, 0x4C4F54));  // "LOT"
  IdSource id;
  ground_ = lot_ground();
  structure_ = lot_structure(rng, id);
  bins_ = lot_bins(id);
  bays_ = lot_bays();
  sites_ = container_sites(bays_, id);
  site_present_ = site_presence(sites_.size(), days, rng);
  history_ = parked_car_history(cfg_, bays_, sites_, site_present_, rng, id);
  mover_base_ = id.next;
  if (mover_base_ + static_cast<uint64_t>(days) * kMoverIdsPerDay > 0x10000u)
    throw std::invalid_argument("simulated parking lot: too many days for 16-bit instance ids");
}

// Static world of the day: structure, bins (moved a little), containers,
// parked cars.
void ParkingLot::add_day_statics(Day& day, nn::Rng& rng) const {
  const int k = day.index;
  day.statics = structure_;
  for (Primitive b : bins_) {
    b.centre.x() += rng.uniform(-0.3f, 0.3f);
    b.centre.y() += rng.uniform(-0.3f, 0.3f);
    day.statics.push_back(b);
  }
  for (size_t s = 0; s < sites_.size(); ++s)
    if (site_present_[k - 1][s]) day.statics.insert(day.statics.end(), sites_[s].parts.begin(), sites_[s].parts.end());
  for (size_t b = 0; b < bays_.size(); ++b) {
    const BayCar& c = history_[k - 1][b];
    if (c.instance == 0) continue;
    day.parked.push_back({static_cast<int>(b), c.instance, c.shape, c.xy, c.yaw});
    add_car(day.statics, c.shape, c.xy, c.yaw, sk::kCar, c.instance);
  }
}

Day ParkingLot::day(int k) const {
  if (k < 1 || k > days_) throw std::out_of_range("simulated parking lot: day " + std::to_string(k) + " of " + std::to_string(days_));
  nn::Rng rng(hash_key(seed_, 0x444159, k));  // "DAY"
  Day day;
  day.index = k;
  IdSource id{mover_base_ + static_cast<uint32_t>(k - 1) * kMoverIdsPerDay};
  const uint32_t id_end = id.next + kMoverIdsPerDay;
  draw_robot_loop(day, cfg_, rng);
  add_day_statics(day, rng);
  DayDraw draw{cfg_, bays_, day, rng, id, id_end, day.duration()};
  add_standing_people(draw);
  add_movers(draw);
  return day;
}

Eigen::Isometry3d ParkingLot::robot_pose(const Day& day, double t) const {
  const double s = std::clamp(day.robot_speed * t, 0.0, day.robot_path.length());
  double heading = 0.0;
  const Eigen::Vector2d xy = day.robot_path.at(s, &heading);
  const Eigen::Vector3d normal = Eigen::Vector3d(-ground_.slope_x, -ground_.slope_y, 1.0).normalized();
  // Small roll and pitch from the ground's roughness (about 0.25 degrees).
  const double roll = 0.004 * std::sin(0.9 * s + day.vibration_phase);
  const double pitch = 0.004 * std::sin(1.3 * s + 2.0 * day.vibration_phase);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal) *
                   Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(
      xy.x(), xy.y(), ground_.height(static_cast<float>(xy.x()), static_cast<float>(xy.y())) + cfg_.sensor_height);
  return pose;
}

}  // namespace roctomap::sim
