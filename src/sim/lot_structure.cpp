// The parts of the simulated parking lot that are the same on every day: the
// ground's surfaces, the structure (buildings, sidewalks, islands, posts,
// signs, vegetation, fences), the bins' home places, the bays and the
// container sites. Each step draws from the lot's generator in a fixed order.
#include <cmath>
#include <numbers>

#include "sim/labels.hpp"
#include "sim/lot_layout.hpp"

namespace roctomap::sim::lot {
namespace {

using V2 = Eigen::Vector2d;
using V2f = Eigen::Vector2f;
constexpr float kPi = std::numbers::pi_v<float>;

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

// Buildings: A (north-west, with a low annex), B (north-east), C (west).
void add_buildings(std::vector<Primitive>& S, IdSource& id) {
  const uint16_t a = id(), b = id(), c = id();
  S.push_back(box({15.5f, 64.0f}, 0.0f, 41.0f, 14.0f, 0.0f, 14.0f, sk::kBuilding, a));
  S.push_back(box({42.0f, 61.0f}, 0.0f, 12.0f, 8.0f, 0.0f, 5.5f, sk::kBuilding, a));
  S.push_back(box({73.0f, 65.0f}, 0.0f, 38.0f, 16.0f, 0.0f, 10.5f, sk::kBuilding, b));
  S.push_back(box({64.0f, 56.2f}, 0.0f, 4.0f, 1.6f, 2.7f, 3.0f, sk::kBuilding, b));  // entrance canopy
  S.push_back(box({-23.5f, 24.0f}, 0.0f, 17.0f, 44.0f, 0.0f, 18.0f, sk::kBuilding, c));
  S.push_back(box({-14.7f, 22.0f}, 0.0f, 0.6f, 3.0f, 0.0f, 3.2f, sk::kBuilding, c));  // porch
}

// Raised sidewalks and the curb strip south of row A, with low hedges on the
// strip, open at the walkway.
void add_sidewalks(std::vector<Primitive>& S, IdSource& id) {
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
}

// Islands: trees, car-sized hedges, bushes with lamp posts; the middle
// islands (the walkway) keep only lamp posts at their ends.
void add_islands(std::vector<Primitive>& S, nn::Rng& rng, IdSource& id) {
  for (int g = 0; g + 1 < kGroups; ++g) {
    const float x = g * kGroupPitch + kBaysPerGroup * kBayWidth + 0.5f * kIslandWidth;
    for (const auto& b : kIslandBlocks) {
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
}

// Lamp posts along the sidewalks, posts at the row ends, ticket machines,
// bollards, traffic signs and the recycling containers.
void add_posts_and_signs(std::vector<Primitive>& S, nn::Rng& rng, IdSource& id) {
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
}

// Around the lot: the west grass strip, the east hedges, fence and trees, the
// south trees and fence, the plaza trees before building B.
void add_surroundings(std::vector<Primitive>& S, nn::Rng& rng, IdSource& id) {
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
}

}  // namespace

Ground lot_ground() {
  Ground ground;
  ground.z0 = 0.0f;
  ground.slope_x = 0.004f;
  ground.slope_y = 0.002f;
  ground.default_semantic = sk::kTerrain;
  auto region = [&](float x0, float y0, float x1, float y1, uint16_t sem) { ground.regions.push_back({x0, y0, x1, y1, sem}); };
  for (int g = 0; g + 1 < kGroups; ++g)
    for (const auto& b : kIslandBlocks)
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
  return ground;
}

std::vector<Primitive> lot_structure(nn::Rng& rng, IdSource& id) {
  std::vector<Primitive> S;
  add_buildings(S, id);
  add_sidewalks(S, id);
  add_islands(S, rng, id);
  add_posts_and_signs(S, rng, id);
  add_surroundings(S, rng, id);
  return S;
}

std::vector<Primitive> lot_bins(IdSource& id) {
  std::vector<Primitive> bins;
  for (const V2& d : kDoors) {
    const bool west = d.x() < -10.0;
    const V2f p = west ? V2f(-13.6f, static_cast<float>(d.y()) + 2.2f) : V2f(static_cast<float>(d.x()) + 2.2f, 55.6f);
    bins.push_back(cylinder(p, 0.3f, 0.0f, 1.0f, sk::kOtherObject, id()));
  }
  for (float x : {10.0f, 30.0f, 50.0f, 70.0f}) bins.push_back(cylinder({x, 53.5f}, 0.28f, kCurb, kCurb + 0.95f, sk::kOtherObject, id()));
  for (float y : {10.0f, 30.0f}) bins.push_back(cylinder({-12.6f, y}, 0.28f, kCurb, kCurb + 0.95f, sk::kOtherObject, id()));
  for (float x : {-20.0f, 20.0f, 60.0f, 100.0f}) bins.push_back(cylinder({x, -11.5f}, 0.28f, kCurb, kCurb + 0.95f, sk::kOtherObject, id()));
  for (int k = 0; k < 4; ++k) bins.push_back(box({91.5f + 0.7f * k, 55.8f}, 0.0f, 0.58f, 0.72f, 0.0f, 1.07f, sk::kOtherObject, id()));
  return bins;
}

std::vector<Bay> lot_bays() {
  std::vector<Bay> bays;
  for (const RowSpec& r : kRows)
    for (int g = 0; g < kGroups; ++g)
      for (int k = 0; k < kBaysPerGroup; ++k)
        bays.push_back({{g * kGroupPitch + (k + 0.5f) * kBayWidth, r.y0 + 0.5f * kBayDepth}, r.aisle_side});
  return bays;
}

std::vector<ContainerSite> container_sites(const std::vector<Bay>& bays, IdSource& id) {
  ContainerSite big, skip, works;
  big.parts.push_back(box({91.0f, 24.0f}, kPi / 2, 6.0f, 2.4f, 0.0f, 2.6f, sk::kOtherObject, id()));
  skip.parts.push_back(box({91.0f, 8.0f}, kPi / 2, 4.0f, 2.0f, 0.0f, 1.5f, sk::kOtherObject, id()));
  const int f0 = 5 * kGroups * kBaysPerGroup + 3 * kBaysPerGroup + 4;  // row F, group 4, bays 5 and 6
  const V2f c = 0.5f * (bays[f0].centre + bays[f0 + 1].centre);
  works.parts.push_back(box(c, 0.0f, 4.6f, 2.3f, 0.0f, 2.5f, sk::kOtherObject, id()));
  works.blocked_bays = {f0, f0 + 1};
  return {big, skip, works};
}

}  // namespace roctomap::sim::lot
