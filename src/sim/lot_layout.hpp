#pragma once
// The plan of the simulated parking lot (see docs/simulator.md for a map):
// its geometry, the bays, the container sites and the instance ids, and what
// stays the same on every day (lot_structure.cpp). What changes from day to
// day is in lot_days.hpp.
#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "nn/rng.hpp"
#include "sim/objects.hpp"
#include "sim/scene.hpp"

namespace roctomap::sim::lot {

// Six rows of 28 bays, 2.5 m by 5 m, in four groups of seven separated by 3 m
// islands; rows A and F are single, B/C and D/E back to back. Aisles 7 m wide;
// cross aisles west and east.
constexpr float kBayWidth = 2.5f, kBayDepth = 5.0f, kIslandWidth = 3.0f;
constexpr int kGroups = 4, kBaysPerGroup = 7;
constexpr float kGroupPitch = kBaysPerGroup * kBayWidth + kIslandWidth;  // 20.5 m
constexpr float kLotX1 = kGroups * kBaysPerGroup * kBayWidth + (kGroups - 1) * kIslandWidth;  // 79 m
struct RowSpec {
  float y0, aisle_side;
};
constexpr RowSpec kRows[] = {{0, +1}, {12, -1}, {17, +1}, {29, -1}, {34, +1}, {46, -1}};
constexpr float kIslandBlocks[][2] = {{0, 5}, {12, 22}, {29, 39}, {46, 51}};  // y ranges of the islands
constexpr float kAisleY[] = {8.5f, 25.5f, 42.5f};  // centre lines, 7 m wide
constexpr float kWestX = -3.5f, kEastX = 82.5f;    // cross aisles' centre lines
constexpr float kRoadY = -5.5f;                    // the public road south of the lot
constexpr float kWalkwayX = 39.2f;                 // the middle islands, kept free for walking
constexpr float kCurb = 0.12f;                     // raised sidewalks
constexpr float kNorthWalkY = 52.5f, kSouthWalkY = -10.5f, kWestWalkX = -11.5f;
constexpr float kLaneOffset = 1.8f;  // a car's lane right of a centre line

inline const Eigen::Vector2d kDoors[] = {{6, 56.6}, {22, 56.6}, {64, 56.6}, {82, 56.6}, {-14.6, 12}, {-14.6, 32}};

// Instance ids: structure, then parked cars, then each day's movers.
constexpr uint32_t kMoverIdsPerDay = 400;

struct IdSource {
  uint32_t next = 1;
  uint16_t operator()() {
    if (next > 0xFFFFu) throw std::invalid_argument("simulated scene: more than 65535 object instances");
    return static_cast<uint16_t>(next++);
  }
};

struct Bay {
  Eigen::Vector2f centre;
  float aisle_side;  // +1: the bay opens to an aisle north of it, -1: south
};

// The car in a bay on one day.
struct BayCar {
  uint16_t instance = 0;  // 0: free
  CarShape shape;
  Eigen::Vector2f xy{0.0f, 0.0f};
  float yaw = 0.0f;
};

// Containers present on some days; where they stand, no car parks.
struct ContainerSite {
  std::vector<Primitive> parts;
  std::vector<int> blocked_bays;
};

// --- lot_structure.cpp ---
// Asphalt lanes and bays, paved plazas, grass elsewhere; the gentle slope.
Ground lot_ground();
// Buildings, sidewalks, hedges, islands, posts, signs, trees and fences.
std::vector<Primitive> lot_structure(nn::Rng& rng, IdSource& id);
// Bins beside doors and along the sidewalks (each day moves them a little).
std::vector<Primitive> lot_bins(IdSource& id);
// Row by row, group by group, bay by bay.
std::vector<Bay> lot_bays();
// Two sites on the east grass, one over two bays of row F (building works).
std::vector<ContainerSite> container_sites(const std::vector<Bay>& bays, IdSource& id);

}  // namespace roctomap::sim::lot
