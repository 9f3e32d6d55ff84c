#pragma once
// The simulated parking lot, after the ETH lot of the paper's data: three
// building blocks around six rows of parking bays, trees, lamp posts, fences,
// hedges, bins and containers; parked cars that change partly from day to day;
// moving cars, walking and standing people and cyclists; and the robot's
// daily loop through the lot and back.
//
// World frame: x east, y north, z up, metres; the ground rises gently to the
// north-east. One frame for all days.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "nn/rng.hpp"
#include "sim/lot_layout.hpp"
#include "sim/objects.hpp"
#include "sim/path.hpp"
#include "sim/scene.hpp"

namespace roctomap::sim {

struct LotConfig {
  // Parked cars: each bay is a two-state process from day to day
  float p_occupied_first_day = 0.5f;
  float p_keep = 0.7f;    // a parked car is still there the next day
  float p_arrive = 0.3f;  // a free bay is taken the next day
  // Movers per day (means; each day draws between half and one and a half times)
  int lot_cars = 6;    // drive in from the road, along one aisle and out
  int road_cars = 10;  // pass on the road south of the lot
  int walkers = 20;    // between doors, parked cars and sidewalks
  int groups = 4;      // of two or three people walking together
  int standing = 8;    // people standing beside parked cars or chatting
  int cyclists = 4;
  float p_no_cyclists = 0.25f;  // days without cyclists (days 9, 11 and 13 of the paper's data had none)
  // Robot
  double robot_speed = 1.5;    // m/s, +-10 % from day to day
  double sensor_height = 1.1;  // m above the ground
};

enum class MoverKind : uint8_t { kCar, kPedestrian, kCyclist };

// An object that follows a path once: it appears at the path's start at
// `start`, may stand there, walk/drive with one optional stop on the way, may
// stand at the end, and is gone afterwards. Standing, it has the static label
// (person 30, car 10, bicyclist 31); moving, the moving-* label.
struct Mover {
  MoverKind kind = MoverKind::kPedestrian;
  Path2 path;
  double start = 0.0;         // s since the day's start
  double speed = 1.3;         // m/s
  double wait_before = 0.0;   // s standing at the path's start
  double pause_at = -1.0;     // arc length of a stop on the way (< 0: none)
  double pause = 0.0;         // s
  double wait_after = 0.0;    // s standing at the end
  CarShape car;
  PersonShape person;
  uint16_t instance = 0;
};

struct MoverState {
  bool present = false, moving = false;
  Eigen::Vector2d xy{0.0, 0.0};
  double heading = 0.0, s = 0.0;  // s: arc length travelled
};
MoverState mover_state(const Mover& m, double t);

struct ParkedCar {
  int bay = 0;
  uint16_t instance = 0;
  CarShape shape;
  Eigen::Vector2f xy{0.0f, 0.0f};
  float yaw = 0.0f;
};

struct Day {
  int index = 1;                    // 1-based
  std::vector<Primitive> statics;   // structure, parked cars, containers, bins, standing people
  std::vector<ParkedCar> parked;
  std::vector<Mover> movers;
  Path2 robot_path;
  double robot_speed = 1.5;         // m/s
  double vibration_phase = 0.0;
  double duration() const { return robot_path.length() / robot_speed; }  // s
};

// The primitives of the movers present at time t (s since the day's start).
void movers_at(const Day& day, double t, std::vector<Primitive>& out);

class ParkingLot {
 public:
  // Lays out the lot and draws the parked cars and containers of all days.
  // std::invalid_argument when the instance ids would not fit in 16 bits.
  ParkingLot(const LotConfig& cfg, uint64_t seed, int days);

  int days() const { return days_; }
  int bays() const { return static_cast<int>(bays_.size()); }
  const Ground& ground() const { return ground_; }
  // Day k (1 .. days): its static world, movers and robot path.
  Day day(int k) const;
  // The lidar's pose (sensor to world) at time t of the day: on the path, at
  // the sensor height, tilted with the ground plus a little vibration.
  Eigen::Isometry3d robot_pose(const Day& day, double t) const;
  // The lot's extent for drawing, metres.
  Eigen::AlignedBox2f bounds() const { return {Eigen::Vector2f(-40.0f, -25.0f), Eigen::Vector2f(112.0f, 76.0f)}; }

 private:
  void add_day_statics(Day& day, nn::Rng& rng) const;

  LotConfig cfg_;
  uint64_t seed_ = 0;
  int days_ = 0;
  Ground ground_;
  std::vector<Primitive> structure_;  // never changes
  std::vector<Primitive> bins_;       // moved a little every day
  std::vector<lot::Bay> bays_;
  std::vector<lot::ContainerSite> sites_;
  std::vector<std::vector<bool>> site_present_;   // [day][site]
  std::vector<std::vector<lot::BayCar>> history_;  // [day][bay]
  uint32_t mover_base_ = 0;  // first instance id of day 1's movers
};

}  // namespace roctomap::sim
