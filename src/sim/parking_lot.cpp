#include "sim/parking_lot.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/hash_rng.hpp"
#include "sim/labels.hpp"

namespace roctomap::sim {
namespace {

using V2 = Eigen::Vector2d;
using V2f = Eigen::Vector2f;
constexpr float kPi = std::numbers::pi_v<float>;

// Lot geometry (see docs/simulator.md for a map). Six rows of 28 bays, 2.5 m
// by 5 m, in four groups of seven separated by 3 m islands; rows A and F are
// single, B/C and D/E back to back. Aisles 7 m wide; cross aisles west and east.
constexpr float kBayWidth = 2.5f, kBayDepth = 5.0f, kIslandWidth = 3.0f;
constexpr int kGroups = 4, kBaysPerGroup = 7;
constexpr float kGroupPitch = kBaysPerGroup * kBayWidth + kIslandWidth;  // 20.5 m
constexpr float kLotX1 = kGroups * kBaysPerGroup * kBayWidth + (kGroups - 1) * kIslandWidth;  // 79 m
struct RowSpec {
  float y0, aisle_side;
};
constexpr RowSpec kRows[] = {{0, +1}, {12, -1}, {17, +1}, {29, -1}, {34, +1}, {46, -1}};
constexpr float kAisleY[] = {8.5f, 25.5f, 42.5f};  // centre lines, 7 m wide
constexpr float kWestX = -3.5f, kEastX = 82.5f;    // cross aisles' centre lines
constexpr float kRoadY = -5.5f;                    // the public road south of the lot
constexpr float kWalkwayX = 39.2f;                 // the middle islands, kept free for walking
constexpr float kCurb = 0.12f;                     // raised sidewalks
constexpr float kNorthWalkY = 52.5f, kSouthWalkY = -10.5f, kWestWalkX = -11.5f;
constexpr float kLaneOffset = 1.8f;  // a car's lane right of a centre line

const V2 kDoors[] = {{6, 56.6}, {22, 56.6}, {64, 56.6}, {82, 56.6}, {-14.6, 12}, {-14.6, 32}};

// Instance ids: structure, then parked cars, then each day's movers.
constexpr uint32_t kMoverIdsPerDay = 400;

struct IdSource {
  uint32_t next = 1;
  uint16_t operator()() {
    if (next > 0xFFFFu) throw std::invalid_argument("simulated scene: more than 65535 object instances");
    return static_cast<uint16_t>(next++);
  }
};

void raise(std::vector<Primitive>& prims, size_t from, float dz) {
  for (size_t i = from; i < prims.size(); ++i) prims[i].centre.z() += dz;
}

// A raised slab (sidewalk, curb) from below the ground to kCurb.
Primitive slab(float x0, float y0, float x1, float y1) {
  return box({0.5f * (x0 + x1), 0.5f * (y0 + y1)}, 0.0f, x1 - x0, y1 - y0, -0.3f, kCurb, sk::kSidewalk, 0);
}

// A mesh fence from a to b, `height` high, with posts every 2.5 m.
void add_fence(std::vector<Primitive>& out, V2f a, V2f b, float height, IdSource& id) {
  const V2f d = b - a;
  const float len = d.norm(), yaw = std::atan2(d.y(), d.x());
  const uint16_t inst = id();
  for (float s = 0.0f; s < len - 1e-3f; s += 10.0f) {
    const float e = std::min(len, s + 10.0f);
    Primitive p = box(a + d * (0.5f * (s + e) / len), yaw, e - s, 0.05f, 0.0f, height, sk::kFence, inst);
    p.mesh_pitch = 0.1f;
    out.push_back(p);
  }
  for (float s = 0.0f; s <= len + 1e-3f; s += 2.5f) out.push_back(cylinder(a + d * (s / len), 0.04f, 0.0f, height + 0.05f, sk::kFence, inst));
}

void add_random_tree(std::vector<Primitive>& out, V2f xy, nn::Rng& rng, uint16_t inst, float scale = 1.0f) {
  const float crown = rng.uniform(1.4f, 2.8f) * scale;
  add_tree(out, xy, rng.uniform(0.12f, 0.24f) * scale, rng.uniform(1.8f, 3.0f) * scale, crown,
           crown * rng.uniform(0.8f, 1.3f), inst);
}

void add_bush(std::vector<Primitive>& out, V2f xy, nn::Rng& rng, uint16_t inst, float scale = 1.0f) {
  const float r = rng.uniform(0.6f, 1.4f) * scale;
  const float h = rng.uniform(0.5f, 0.9f) * scale;
  out.push_back(ellipsoid({xy.x(), xy.y(), 0.8f * h}, {r * rng.uniform(1.0f, 1.8f), r, h}, rng.uniform(0.0f, kPi),
                          sk::kVegetation, inst));
}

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

}  // namespace

MoverState mover_state(const Mover& m, double t) {
  MoverState st;
  double tau = t - m.start;
  if (tau < 0.0 || m.speed <= 0.0) return st;
  const double len = m.path.length();
  const double stop = m.pause_at >= 0.0 ? std::min(m.pause_at, len) : len;
  auto place = [&](double s, bool moving) {
    st.present = true;
    st.moving = moving;
    st.s = s;
    st.xy = m.path.at(s, &st.heading);
    return st;
  };
  if (tau < m.wait_before) return place(0.0, false);
  tau -= m.wait_before;
  if (tau < stop / m.speed) return place(tau * m.speed, true);
  tau -= stop / m.speed;
  if (m.pause_at >= 0.0) {
    if (tau < m.pause) return place(stop, false);
    tau -= m.pause;
    if (tau < (len - stop) / m.speed) return place(stop + tau * m.speed, true);
    tau -= (len - stop) / m.speed;
  }
  if (tau < m.wait_after) return place(len, false);
  return st;
}

void movers_at(const Day& day, double t, std::vector<Primitive>& out) {
  for (const Mover& m : day.movers) {
    const MoverState st = mover_state(m, t);
    if (!st.present) continue;
    const V2f xy = st.xy.cast<float>();
    const float yaw = static_cast<float>(st.heading);
    switch (m.kind) {
      case MoverKind::kCar:
        add_car(out, m.car, xy, yaw, st.moving ? sk::kMovingCar : sk::kCar, m.instance);
        break;
      case MoverKind::kPedestrian:
        add_person(out, m.person, xy, yaw, st.moving ? static_cast<float>(st.s / 0.75 * std::numbers::pi) : 0.0f,
                   st.moving ? sk::kMovingPerson : sk::kPerson, m.instance);
        break;
      case MoverKind::kCyclist:
        add_cyclist(out, m.person, xy, yaw, static_cast<float>(st.s / 2.1 * 2.0 * std::numbers::pi),
                    st.moving ? sk::kMovingBicyclist : sk::kBicyclist, m.instance);
        break;
    }
  }
}

ParkingLot::ParkingLot(const LotConfig& cfg, uint64_t seed, int days) : cfg_(cfg), seed_(seed), days_(days) {
  if (days < 1) throw std::invalid_argument("simulated parking lot: days must be at least 1");
  nn::Rng rng(hash_key(seed, 0x4C4F54));  // "LOT"
  IdSource id;

  // Ground: asphalt lanes and bays, paved plazas, grass elsewhere.
  ground_.z0 = 0.0f;
  ground_.slope_x = 0.004f;
  ground_.slope_y = 0.002f;
  ground_.default_semantic = sk::kTerrain;
  auto region = [&](float x0, float y0, float x1, float y1, uint16_t sem) { ground_.regions.push_back({x0, y0, x1, y1, sem}); };
  const float island_blocks[][2] = {{0, 5}, {12, 22}, {29, 39}, {46, 51}};
  for (int g = 0; g + 1 < kGroups; ++g)
    for (const auto& b : island_blocks)
      region(g * kGroupPitch + kBaysPerGroup * kBayWidth, b[0], (g + 1) * kGroupPitch, b[1], sk::kTerrain);
  for (const RowSpec& r : kRows) region(0, r.y0, kLotX1, r.y0 + kBayDepth, sk::kParking);
  for (float y : kAisleY) region(-7, y - 3.5f, 86, y + 3.5f, sk::kRoad);
  region(-7, -2, 0, 51, sk::kRoad);
  region(kLotX1, -2, 86, 51, sk::kRoad);
  region(-80, -9, 160, -2, sk::kRoad);
  region(-13, 51, 93, 54, sk::kSidewalk);
  region(-13, -2, -10, 51, sk::kSidewalk);
  region(-80, -12, 160, -9, sk::kSidewalk);
  region(0, -2, kLotX1, 0, sk::kSidewalk);
  region(-45, 54, 100, 80, sk::kSidewalk);
  region(-45, -2, -13, 54, sk::kSidewalk);

  std::vector<Primitive>& S = structure_;
  // Buildings: A (north-west, with a low annex), B (north-east), C (west).
  {
    const uint16_t a = id(), b = id(), c = id();
    S.push_back(box({15.5f, 64.0f}, 0.0f, 41.0f, 14.0f, 0.0f, 14.0f, sk::kBuilding, a));
    S.push_back(box({42.0f, 61.0f}, 0.0f, 12.0f, 8.0f, 0.0f, 5.5f, sk::kBuilding, a));
    S.push_back(box({73.0f, 65.0f}, 0.0f, 38.0f, 16.0f, 0.0f, 10.5f, sk::kBuilding, b));
    S.push_back(box({64.0f, 56.2f}, 0.0f, 4.0f, 1.6f, 2.7f, 3.0f, sk::kBuilding, b));  // entrance canopy
    S.push_back(box({-23.5f, 24.0f}, 0.0f, 17.0f, 44.0f, 0.0f, 18.0f, sk::kBuilding, c));
    S.push_back(box({-14.7f, 22.0f}, 0.0f, 0.6f, 3.0f, 0.0f, 3.2f, sk::kBuilding, c));  // porch
  }
  // Raised sidewalks and the curb strip south of row A.
  S.push_back(slab(-13, 51, 93, 54));
  S.push_back(slab(-13, -2, -10, 51));
  S.push_back(slab(-80, -12, 160, -9));
  S.push_back(slab(0, -2, kLotX1, 0));
  // Low hedges on the curb strip, open at the walkway.
  for (const auto& seg : {std::pair{2.0f, 16.0f}, {22.0f, 37.0f}, {42.0f, 57.0f}, {63.0f, 77.0f}}) {
    const size_t from = S.size();
    S.push_back(box({0.5f * (seg.first + seg.second), -1.0f}, 0.0f, seg.second - seg.first, 1.0f, 0.0f, 0.9f,
                    sk::kVegetation, id()));
    raise(S, from, kCurb);
  }
  // Islands: trees, car-sized hedges, bushes with lamp posts; the middle
  // islands (the walkway) keep only lamp posts at their ends.
  for (int g = 0; g + 1 < kGroups; ++g) {
    const float x = g * kGroupPitch + kBaysPerGroup * kBayWidth + 0.5f * kIslandWidth;
    for (const auto& b : island_blocks) {
      const float yc = 0.5f * (b[0] + b[1]), len = b[1] - b[0];
      if (g == 1) {
        add_lamp_post(S, {x + 1.1f, b[0] + 0.4f}, 7.0f, kPi / 2, id());
        continue;
      }
      const float kind = rng.uniform();
      if (kind < 0.45f) {
        add_random_tree(S, {x, yc}, rng, id());
        if (len > 6.0f) add_bush(S, {x, yc + 3.0f}, rng, id(), 0.8f);
      } else if (kind < 0.75f) {
        S.push_back(box({x, yc}, 0.0f, kIslandWidth - 0.5f, len - 0.8f, 0.0f, rng.uniform(1.1f, 1.6f),
                        sk::kVegetation, id()));
        S.back().yaw = 0.0f;
      } else {
        add_lamp_post(S, {x, b[0] + 0.5f}, 7.0f, 0.0f, id());
        add_bush(S, {x, yc + 0.5f}, rng, id(), 1.3f);
      }
    }
  }
  // Lamp posts along the sidewalks.
  for (float x = 0.0f; x <= 80.0f; x += 16.0f) {
    const size_t from = S.size();
    add_lamp_post(S, {x, 51.4f}, 7.5f, -kPi / 2, id());
    raise(S, from, kCurb);
  }
  for (float x = -40.0f; x <= 120.0f; x += 20.0f) {
    const size_t from = S.size();
    add_lamp_post(S, {x, -9.4f}, 8.0f, kPi / 2, id());
    raise(S, from, kCurb);
  }
  // Pedestrian-sized posts at the ends of every row, ticket machines.
  for (const RowSpec& r : kRows)
    for (float x : {-0.4f, kLotX1 + 0.4f}) S.push_back(cylinder({x, r.y0 + 2.5f}, rng.uniform(0.1f, 0.16f), 0.0f, rng.uniform(1.5f, 1.8f), sk::kPole, id()));
  S.push_back(box({-0.7f, 5.8f}, 0.0f, 0.35f, 0.5f, 0.0f, 1.6f, sk::kOtherObject, id()));
  S.push_back(box({kLotX1 + 0.7f, 40.2f}, 0.0f, 0.35f, 0.5f, 0.0f, 1.6f, sk::kOtherObject, id()));
  {
    const size_t from = S.size();
    S.push_back(box({kWalkwayX + 1.2f, 52.0f}, 0.0f, 0.5f, 0.35f, 0.0f, 1.6f, sk::kOtherObject, id()));
    raise(S, from, kCurb);
  }
  // Bollards in front of the doors of buildings A and B.
  for (int d = 0; d < 4; ++d)
    for (float dx : {-3.0f, -1.5f, 1.5f, 3.0f})
      S.push_back(cylinder({static_cast<float>(kDoors[d].x()) + dx, 55.0f}, 0.1f, 0.0f, 0.9f, sk::kPole, id()));
  // Traffic signs at the entrances and along the road.
  add_sign(S, {-7.4f, -1.6f}, 2.4f, -kPi / 2, id());
  add_sign(S, {86.4f, -1.6f}, 2.4f, -kPi / 2, id());
  for (float x = -30.0f; x <= 130.0f; x += 35.0f) {
    const size_t from = S.size();
    add_sign(S, {x, -9.3f}, rng.uniform(2.2f, 2.8f), kPi / 2, id());
    raise(S, from, kCurb);
  }
  // Recycling containers by the annex (car-sized in a row).
  for (int k = 0; k < 3; ++k) S.push_back(box({42.0f + 2.2f * k, 55.3f}, 0.0f, 1.8f, 1.5f, 0.0f, 1.6f, sk::kOtherObject, id()));
  // West grass strip: trees and bushes.
  for (float y = 3.0f; y < 50.0f; y += 9.0f) {
    add_random_tree(S, {-8.5f + rng.uniform(-0.3f, 0.3f), y + rng.uniform(-1.0f, 1.0f)}, rng, id());
    add_bush(S, {-8.5f, y + 4.5f}, rng, id());
  }
  // East: hedges (long and car-high), the fence, trees behind it.
  for (const auto& seg : {std::pair{2.0f, 14.0f}, {18.0f, 30.0f}, {34.0f, 48.0f}})
    S.push_back(box({88.0f, 0.5f * (seg.first + seg.second)}, 0.0f, 1.0f, seg.second - seg.first, 0.0f,
                    rng.uniform(1.3f, 1.7f), sk::kVegetation, id()));
  add_fence(S, {94.5f, -8.0f}, {94.5f, 56.0f}, 2.0f, id);
  for (float y = -5.0f; y < 60.0f; y += 10.0f)
    add_random_tree(S, {rng.uniform(98.0f, 108.0f), y + rng.uniform(-2.0f, 2.0f)}, rng, id(), 1.2f);
  // South: trees and bushes on the grass, a fence.
  for (float x = -40.0f; x < 125.0f; x += 8.0f) {
    add_random_tree(S, {x + rng.uniform(-1.5f, 1.5f), -16.0f + rng.uniform(-1.5f, 1.5f)}, rng, id());
    if (rng.uniform() < 0.6f) add_bush(S, {x + 4.0f, -13.8f}, rng, id());
  }
  add_fence(S, {-50.0f, -22.0f}, {130.0f, -22.0f}, 1.8f, id);
  // Plaza trees before building B.
  add_random_tree(S, {57.0f, 55.0f}, rng, id(), 0.8f);
  add_random_tree(S, {89.0f, 55.0f}, rng, id(), 0.8f);

  // Bins (moved a little every day): beside doors, along sidewalks, a row of
  // wheelie bins.
  for (const V2& d : kDoors) {
    const bool west = d.x() < -10.0;
    const V2f p = west ? V2f(-13.6f, static_cast<float>(d.y()) + 2.2f) : V2f(static_cast<float>(d.x()) + 2.2f, 55.6f);
    bins_.push_back(cylinder(p, 0.3f, 0.0f, 1.0f, sk::kOtherObject, id()));
  }
  for (float x : {10.0f, 30.0f, 50.0f, 70.0f}) bins_.push_back(cylinder({x, 53.5f}, 0.28f, kCurb, kCurb + 0.95f, sk::kOtherObject, id()));
  for (float y : {10.0f, 30.0f}) bins_.push_back(cylinder({-12.6f, y}, 0.28f, kCurb, kCurb + 0.95f, sk::kOtherObject, id()));
  for (float x : {-20.0f, 20.0f, 60.0f, 100.0f}) bins_.push_back(cylinder({x, -11.5f}, 0.28f, kCurb, kCurb + 0.95f, sk::kOtherObject, id()));
  for (int k = 0; k < 4; ++k) bins_.push_back(box({91.5f + 0.7f * k, 55.8f}, 0.0f, 0.58f, 0.72f, 0.0f, 1.07f, sk::kOtherObject, id()));

  // Bays.
  for (const RowSpec& r : kRows)
    for (int g = 0; g < kGroups; ++g)
      for (int k = 0; k < kBaysPerGroup; ++k)
        bays_.push_back({{g * kGroupPitch + (k + 0.5f) * kBayWidth, r.y0 + 0.5f * kBayDepth}, r.aisle_side});

  // Container sites: two on the east grass, one over two bays of row F
  // (building works); each present or not from day to day.
  {
    ContainerSite big, skip, works;
    big.parts.push_back(box({91.0f, 24.0f}, kPi / 2, 6.0f, 2.4f, 0.0f, 2.6f, sk::kOtherObject, id()));
    skip.parts.push_back(box({91.0f, 8.0f}, kPi / 2, 4.0f, 2.0f, 0.0f, 1.5f, sk::kOtherObject, id()));
    const int f0 = 5 * kGroups * kBaysPerGroup + 3 * kBaysPerGroup + 4;  // row F, group 4, bays 5 and 6
    const V2f c = 0.5f * (bays_[f0].centre + bays_[f0 + 1].centre);
    works.parts.push_back(box(c, 0.0f, 4.6f, 2.3f, 0.0f, 2.5f, sk::kOtherObject, id()));
    works.blocked_bays = {f0, f0 + 1};
    sites_ = {big, skip, works};
  }
  site_present_.assign(days, std::vector<bool>(sites_.size(), false));
  for (int d = 0; d < days; ++d)
    for (size_t s = 0; s < sites_.size(); ++s) {
      const bool before = d > 0 && site_present_[d - 1][s];
      site_present_[d][s] = d == 0 ? rng.uniform() < 0.5f : (before ? rng.uniform() < 0.85f : rng.uniform() < 0.2f);
    }

  // Parked cars, day by day: keep with p_keep, else the bay is free and may
  // be taken again (p_arrive) by a new car.
  history_.assign(days, std::vector<BayCar>(bays_.size()));
  for (int d = 0; d < days; ++d) {
    std::vector<bool> blocked(bays_.size(), false);
    for (size_t s = 0; s < sites_.size(); ++s)
      if (site_present_[d][s])
        for (int b : sites_[s].blocked_bays) blocked[b] = true;
    for (size_t b = 0; b < bays_.size(); ++b) {
      BayCar& car = history_[d][b];
      const BayCar* prev = d > 0 ? &history_[d - 1][b] : nullptr;
      const float u = rng.uniform(), v = rng.uniform();
      if (blocked[b]) continue;
      if (prev && prev->instance != 0 && u < cfg_.p_keep) {
        car = *prev;
        continue;
      }
      const bool arrive = d == 0 ? v < cfg_.p_occupied_first_day : v < cfg_.p_arrive;
      if (!arrive) continue;
      const Bay& bay = bays_[b];
      car.instance = id();
      car.shape = random_car(rng);
      const float gap = rng.uniform(0.25f, 0.7f);
      const float edge = bay.centre.y() + bay.aisle_side * 0.5f * kBayDepth;
      car.xy = {bay.centre.x() + rng.uniform(-0.12f, 0.12f),
                edge - bay.aisle_side * (gap + 0.5f * car.shape.length)};
      const bool nose_in = rng.uniform() < 0.75f;
      car.yaw = (nose_in ? -bay.aisle_side : bay.aisle_side) * kPi / 2 + rng.uniform(-0.03f, 0.03f);
    }
  }
  mover_base_ = id.next;
  if (mover_base_ + static_cast<uint64_t>(days) * kMoverIdsPerDay > 0x10000u)
    throw std::invalid_argument("simulated parking lot: too many days for 16-bit instance ids");
}

Day ParkingLot::day(int k) const {
  if (k < 1 || k > days_) throw std::out_of_range("simulated parking lot: day " + std::to_string(k) + " of " + std::to_string(days_));
  nn::Rng rng(hash_key(seed_, 0x444159, k));  // "DAY"
  Day day;
  day.index = k;
  IdSource id{mover_base_ + static_cast<uint32_t>(k - 1) * kMoverIdsPerDay};
  const uint32_t id_end = id.next + kMoverIdsPerDay;

  // Robot: a loop east along aisle 1, north, west along aisle 3, south and
  // home, a little off the centre lines and at a slightly different speed
  // every day.
  {
    auto j = [&] { return rng.uniform(-0.3f, 0.3f); };
    const double xw = kWestX + j(), xe = kEastX + j(), xw2 = kWestX + j();
    const double y1 = kAisleY[0] + j(), y3 = kAisleY[2] + j();
    day.robot_path = Path2({{xw, -1.0 + j()}, {xw, y1}, {xe, y1}, {xe, y3}, {xw2, y3}, {xw2, -1.0}}, 3.0);
    day.robot_speed = cfg_.robot_speed * rng.uniform(0.9f, 1.1f);
    day.vibration_phase = rng.uniform(0.0f, 6.2831853f);
  }
  const double T = day.duration();

  // Static world of the day: structure, bins, containers, parked cars.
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

  // Where a person stands beside a parked car: in the gap to the next bay,
  // level with the front seats.
  auto beside = [&](const ParkedCar& car, float side) {
    const Bay& bay = bays_[car.bay];
    return V2(bay.centre.x() + side * 0.5f * kBayWidth, car.xy.y() + bay.aisle_side * rng.uniform(-0.3f, 1.0f));
  };
  // The walking line in the aisle in front of a bay.
  auto aisle_line = [&](const ParkedCar& car) {
    const Bay& bay = bays_[car.bay];
    return static_cast<double>(bay.centre.y() + bay.aisle_side * (0.5f * kBayDepth + 0.4f));
  };

  // People standing beside parked cars or chatting in pairs on the sidewalks.
  const int standing = day.parked.empty() ? 0 : vary(cfg_.standing, rng);
  for (int i = 0; i < standing; ++i) {
    if (rng.uniform() < 0.7f) {
      const ParkedCar& car = day.parked[rng.below(day.parked.size())];
      const float side = rng.uniform() < 0.5f ? -1.0f : 1.0f;
      const V2 p = beside(car, side);
      add_person(day.statics, random_person(rng), p.cast<float>(), side > 0 ? kPi : 0.0f, 0.0f, sk::kPerson, id());
    } else {
      const V2f p(rng.uniform(-8.0f, 90.0f), rng.uniform(54.5f, 56.0f));
      const float yaw = rng.uniform(0.0f, 2 * kPi);
      const V2f o(0.45f * std::cos(yaw), 0.45f * std::sin(yaw));
      add_person(day.statics, random_person(rng), p - o, yaw, 0.0f, sk::kPerson, id());
      add_person(day.statics, random_person(rng), p + o, yaw + kPi, 0.0f, sk::kPerson, id());
    }
  }

  // Movers start from shortly before the robot sets off until it is back.
  auto start_time = [&] { return rng.uniform(-0.3f, 1.0f) * T; };
  auto add = [&](Mover m) {
    if (id.next >= id_end) return;  // the day's id range is full
    m.instance = id();
    day.movers.push_back(std::move(m));
  };
  // Cars on the road and through the lot.
  for (int i = vary(cfg_.road_cars, rng); i > 0; --i) {
    Mover m;
    m.kind = MoverKind::kCar;
    std::vector<V2> p{{-70, kRoadY}, {150, kRoadY}};
    if (rng.uniform() < 0.5f) std::reverse(p.begin(), p.end());
    m.path = Path2(offset_right(p, kLaneOffset));
    m.speed = rng.uniform(7.0f, 13.0f);
    m.start = start_time();
    m.car = random_car(rng);
    add(m);
  }
  for (int i = vary(cfg_.lot_cars, rng); i > 0; --i) {
    Mover m;
    m.kind = MoverKind::kCar;
    m.path = Path2(offset_right(lot_drive(static_cast<int>(rng.below(3)), rng.uniform() < 0.5f), kLaneOffset), 4.0);
    m.speed = rng.uniform(2.5f, 4.5f);
    m.start = start_time();
    m.car = random_car(rng);
    add(m);
  }
  // Cyclists on the road, through the lot or along the north sidewalk.
  const int cyclists = rng.uniform() < cfg_.p_no_cyclists ? 0 : vary(cfg_.cyclists, rng);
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
    m.start = start_time();
    m.person = random_person(rng);
    add(m);
  }
  // Walking people: door to car (then standing there), car to door, along a
  // sidewalk, or across the lot; alone or in groups.
  auto walk_route = [&](int kind, const ParkedCar* car) {
    std::vector<V2> p;
    if (kind <= 1 && car) {
      const V2& door = kDoors[rng.below(std::size(kDoors))];
      const double yw = aisle_line(*car);
      const V2 stand = beside(*car, rng.uniform() < 0.5f ? -1.0f : 1.0f);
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
  };
  auto walk_kind = [&] {
    const float u = rng.uniform();
    if (!day.parked.empty() && u < 0.35f) return 0;
    if (!day.parked.empty() && u < 0.6f) return 1;
    return u < 0.85f ? 2 : 3;
  };
  const int walkers = vary(cfg_.walkers, rng), groups = vary(cfg_.groups, rng);
  for (int i = 0; i < walkers + groups; ++i) {
    const bool group = i >= walkers;
    const int kind = walk_kind();
    const ParkedCar* car = day.parked.empty() ? nullptr : &day.parked[rng.below(day.parked.size())];
    const std::vector<V2> route = walk_route(kind, car);
    const int members = group ? 2 + static_cast<int>(rng.below(2)) : 1;
    const double speed = rng.uniform(1.1f, 1.6f), start = start_time();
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
      add(m);
    }
  }
  return day;
}

Eigen::Isometry3d ParkingLot::robot_pose(const Day& day, double t) const {
  const double s = std::clamp(day.robot_speed * t, 0.0, day.robot_path.length());
  double heading = 0.0;
  const V2 xy = day.robot_path.at(s, &heading);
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
