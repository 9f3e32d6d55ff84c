// A day's people and movers in the simulated parking lot: people standing
// beside parked cars or chatting, cars on the road and through the lot,
// cyclists, and people walking alone or in groups. The draws follow one fixed
// order from the day's generator, so a day is a function of the seed.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/labels.hpp"
#include "sim/lot_days.hpp"

namespace roctomap::sim::lot {
namespace {

using V2 = Eigen::Vector2d;
using V2f = Eigen::Vector2f;
constexpr float kPi = std::numbers::pi_v<float>;

int vary(int mean, nn::Rng& rng) {
  return static_cast<int>(std::lround(mean * rng.uniform(0.5f, 1.5f)));
}

// Centre lines of a drive in from the road, along aisle `aisle` and out again,
// from the west (east = false) or the east.
std::vector<V2> lot_drive(int aisle, bool from_east) {
  std::vector<V2> p{{-70, kRoadY}, {kWestX, kRoadY}, {kWestX, kAisleY[aisle]}, {kEastX, kAisleY[aisle]},
                    {kEastX, kRoadY}, {150, kRoadY}};
  if (from_east) std::reverse(p.begin(), p.end());
  return p;
}

// Where a person stands beside a parked car: in the gap to the next bay,
// level with the front seats.
V2 beside(DayDraw& d, const ParkedCar& car, float side) {
  const Bay& bay = d.bays[car.bay];
  return V2(bay.centre.x() + side * 0.5f * kBayWidth, car.xy.y() + bay.aisle_side * d.rng.uniform(-0.3f, 1.0f));
}

// The walking line in the aisle in front of a bay.
double aisle_line(const DayDraw& d, const ParkedCar& car) {
  const Bay& bay = d.bays[car.bay];
  return static_cast<double>(bay.centre.y() + bay.aisle_side * (0.5f * kBayDepth + 0.4f));
}

// Movers start from shortly before the robot sets off until it is back.
double start_time(DayDraw& d) { return d.rng.uniform(-0.3f, 1.0f) * d.T; }

void add(DayDraw& d, Mover m) {
  if (d.id.next >= d.id_end) return;  // the day's id range is full
  m.instance = d.id();
  d.day.movers.push_back(std::move(m));
}

// Cars on the road and through the lot.
void add_cars(DayDraw& d) {
  nn::Rng& rng = d.rng;
  for (int i = vary(d.cfg.road_cars, rng); i > 0; --i) {
    Mover m;
    m.kind = MoverKind::kCar;
    std::vector<V2> p{{-70, kRoadY}, {150, kRoadY}};
    if (rng.uniform() < 0.5f) std::reverse(p.begin(), p.end());
    m.path = Path2(offset_right(p, kLaneOffset));
    m.speed = rng.uniform(7.0f, 13.0f);
    m.start = start_time(d);
    m.car = random_car(rng);
    add(d, m);
  }
  for (int i = vary(d.cfg.lot_cars, rng); i > 0; --i) {
    Mover m;
    m.kind = MoverKind::kCar;
    m.path = Path2(offset_right(lot_drive(static_cast<int>(rng.below(3)), rng.uniform() < 0.5f), kLaneOffset), 4.0);
    m.speed = rng.uniform(2.5f, 4.5f);
    m.start = start_time(d);
    m.car = random_car(rng);
    add(d, m);
  }
}

// Cyclists on the road, through the lot or along the north sidewalk.
void add_cyclists(DayDraw& d) {
  nn::Rng& rng = d.rng;
  const int cyclists = rng.uniform() < d.cfg.p_no_cyclists ? 0 : vary(d.cfg.cyclists, rng);
  for (int i = 0; i < cyclists; ++i) {
    Mover m;
    m.kind = MoverKind::kCyclist;
    const float route = rng.uniform();
    std::vector<V2> p;
    double offset = 0.0;
    if (route < 0.4f) {
      p = {{-70, kRoadY}, {150, kRoadY}};
      if (rng.uniform() < 0.5f) std::reverse(p.begin(), p.end());
      offset = 3.0;
    } else if (route < 0.75f) {
      p = lot_drive(static_cast<int>(rng.below(3)), rng.uniform() < 0.5f);
      offset = 1.2;
    } else {
      p = {{-12, kNorthWalkY}, {93, kNorthWalkY}};
      if (rng.uniform() < 0.5f) std::reverse(p.begin(), p.end());
    }
    m.path = Path2(offset_right(p, offset), 3.0);
    m.speed = rng.uniform(3.5f, 6.0f);
    m.start = start_time(d);
    m.person = random_person(rng);
    add(d, m);
  }
}

// A walking route: door to car (kind 0), car to door (1), along a sidewalk
// (2), or across the lot (3).
std::vector<V2> walk_route(DayDraw& d, int kind, const ParkedCar* car) {
  nn::Rng& rng = d.rng;
  std::vector<V2> p;
  if (kind <= 1 && car) {
    const V2& door = kDoors[rng.below(std::size(kDoors))];
    const double yw = aisle_line(d, *car);
    const V2 stand = beside(d, *car, rng.uniform() < 0.5f ? -1.0f : 1.0f);
    if (door.x() < -10.0) {
      p = {door, {kWestWalkX, door.y()}, {kWestWalkX, yw}, {stand.x(), yw}, stand};
    } else {
      p = {door, {door.x(), kNorthWalkY}, {kWalkwayX, kNorthWalkY}, {kWalkwayX, yw}, {stand.x(), yw}, stand};
    }
    if (kind == 1) std::reverse(p.begin(), p.end());
  } else if (kind == 2) {
    const int which = static_cast<int>(rng.below(3));
    if (which == 0) p = {{-50, kSouthWalkY}, {130, kSouthWalkY}};
    if (which == 1) p = {{-12, kNorthWalkY}, {93, kNorthWalkY}};
    if (which == 2) p = {{kWestWalkX, -1}, {kWestWalkX, 53}};
    if (rng.uniform() < 0.5f) std::reverse(p.begin(), p.end());
  } else {
    const double x_end = rng.uniform() < 0.5f ? -50.0 : 130.0;
    p = {{kWalkwayX, kNorthWalkY}, {kWalkwayX, -1}, {kWalkwayX, kSouthWalkY}, {x_end, kSouthWalkY}};
    if (rng.uniform() < 0.5f) std::reverse(p.begin(), p.end());
  }
  return p;
}

int walk_kind(DayDraw& d) {
  const float u = d.rng.uniform();
  if (!d.day.parked.empty() && u < 0.35f) return 0;
  if (!d.day.parked.empty() && u < 0.6f) return 1;
  return u < 0.85f ? 2 : 3;
}

// Walking people: door to car (then standing there), car to door, along a
// sidewalk, or across the lot; alone or in groups.
void add_walkers(DayDraw& d) {
  nn::Rng& rng = d.rng;
  const Day& day = d.day;
  const int walkers = vary(d.cfg.walkers, rng), groups = vary(d.cfg.groups, rng);
  for (int i = 0; i < walkers + groups; ++i) {
    const bool group = i >= walkers;
    const int kind = walk_kind(d);
    const ParkedCar* car = day.parked.empty() ? nullptr : &day.parked[rng.below(day.parked.size())];
    const std::vector<V2> route = walk_route(d, kind, car);
    const int members = group ? 2 + static_cast<int>(rng.below(2)) : 1;
    const double speed = rng.uniform(1.1f, 1.6f), start = start_time(d);
    const bool pauses = kind >= 2 && rng.uniform() < 0.3f;
    const double pause_at = rng.uniform(0.3f, 0.7f), pause = rng.uniform(3.0f, 15.0f);
    const double wait = rng.uniform(5.0f, 40.0f);
    for (int j = 0; j < members; ++j) {
      Mover m;
      m.kind = MoverKind::kPedestrian;
      const double lateral = j == 0 ? 0.0 : (j == 1 ? 0.65 : -0.65);
      m.path = Path2(offset_right(route, lateral), 1.0);
      m.speed = speed;
      m.start = start + (j == 0 ? 0.0 : rng.uniform(0.0f, 0.4f));
      if (pauses) {
        m.pause_at = pause_at * m.path.length();
        m.pause = pause;
      }
      if (kind == 0) m.wait_after = wait;
      if (kind == 1) m.wait_before = wait;
      m.person = random_person(rng);
      add(d, m);
    }
  }
}

}  // namespace

void add_standing_people(DayDraw& d) {
  nn::Rng& rng = d.rng;
  Day& day = d.day;
  IdSource& id = d.id;
  const int standing = day.parked.empty() ? 0 : vary(d.cfg.standing, rng);
  for (int i = 0; i < standing; ++i) {
    if (rng.uniform() < 0.7f) {
      const ParkedCar& car = day.parked[rng.below(day.parked.size())];
      const float side = rng.uniform() < 0.5f ? -1.0f : 1.0f;
      const V2 p = beside(d, car, side);
      add_person(day.statics, random_person(rng), p.cast<float>(), side > 0 ? kPi : 0.0f, 0.0f, sk::kPerson, id());
    } else {
      const V2f p(rng.uniform(-8.0f, 90.0f), rng.uniform(54.5f, 56.0f));
      const float yaw = rng.uniform(0.0f, 2 * kPi);
      const V2f o(0.45f * std::cos(yaw), 0.45f * std::sin(yaw));
      add_person(day.statics, random_person(rng), p - o, yaw, 0.0f, sk::kPerson, id());
      add_person(day.statics, random_person(rng), p + o, yaw + kPi, 0.0f, sk::kPerson, id());
    }
  }
}

void add_movers(DayDraw& d) {
  add_cars(d);
  add_cyclists(d);
  add_walkers(d);
}

}  // namespace roctomap::sim::lot
