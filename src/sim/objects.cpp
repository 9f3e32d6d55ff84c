#include "sim/objects.hpp"

#include <cmath>
#include <iterator>

#include "sim/labels.hpp"

namespace roctomap::sim {
namespace {

// A point `ahead` metres along the heading and `left` metres to its left.
Eigen::Vector2f local(Eigen::Vector2f xy, float yaw, float ahead, float left) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  return {xy.x() + c * ahead - s * left, xy.y() + s * ahead + c * left};
}

// The size ranges of one kind of car, m: uniform in [lo, hi]; the cabin's
// length is a fraction of the car's, its offset (backwards) one too.
struct CarKind {
  float below;  // the kind is drawn when the kind draw is below this
  float length[2], width[2], clearance, body_height[2], cabin_height[2], cabin_length[2], cabin_offset;
};
constexpr CarKind kCarKinds[] = {
    {0.3f, {3.8f, 4.3f}, {1.68f, 1.78f}, 0.17f, {0.65f, 0.75f}, {0.48f, 0.58f}, {0.5f, 0.6f}, -0.05f},    // compact
    {0.7f, {4.4f, 4.95f}, {1.77f, 1.88f}, 0.18f, {0.68f, 0.78f}, {0.45f, 0.55f}, {0.45f, 0.6f}, -0.07f},  // saloon or estate
    {0.9f, {4.3f, 4.9f}, {1.84f, 1.96f}, 0.25f, {0.8f, 0.92f}, {0.58f, 0.68f}, {0.55f, 0.65f}, -0.08f},   // SUV
    {1.0f, {4.9f, 5.4f}, {1.94f, 2.04f}, 0.22f, {0.95f, 1.05f}, {0.85f, 1.0f}, {0.75f, 0.82f}, -0.08f},   // van: the rest
};

}  // namespace

Primitive box(Eigen::Vector2f xy, float yaw, float length, float width, float z0, float z1, uint16_t semantic,
              uint16_t instance) {
  Primitive p;
  p.shape = Shape::kBox;
  p.centre = {xy.x(), xy.y(), 0.5f * (z0 + z1)};
  p.half = {0.5f * length, 0.5f * width, 0.5f * (z1 - z0)};
  p.yaw = yaw;
  p.semantic = semantic;
  p.instance = instance;
  return p;
}

Primitive cylinder(Eigen::Vector2f xy, float radius, float z0, float z1, uint16_t semantic, uint16_t instance) {
  Primitive p;
  p.shape = Shape::kCylinder;
  p.centre = {xy.x(), xy.y(), 0.5f * (z0 + z1)};
  p.half = {radius, radius, 0.5f * (z1 - z0)};
  p.semantic = semantic;
  p.instance = instance;
  return p;
}

Primitive ellipsoid(Eigen::Vector3f centre, Eigen::Vector3f semi_axes, float yaw, uint16_t semantic,
                    uint16_t instance) {
  Primitive p;
  p.shape = Shape::kEllipsoid;
  p.centre = centre;
  p.half = semi_axes;
  p.yaw = yaw;
  p.semantic = semantic;
  p.instance = instance;
  return p;
}

CarShape random_car(nn::Rng& rng) {
  const float draw = rng.uniform();
  const CarKind* k = &kCarKinds[std::size(kCarKinds) - 1];
  for (size_t i = 0; i + 1 < std::size(kCarKinds); ++i)
    if (draw < kCarKinds[i].below) {
      k = &kCarKinds[i];
      break;
    }
  CarShape c;
  c.length = rng.uniform(k->length[0], k->length[1]);
  c.width = rng.uniform(k->width[0], k->width[1]);
  c.clearance = k->clearance;
  c.body_height = rng.uniform(k->body_height[0], k->body_height[1]);
  c.cabin_height = rng.uniform(k->cabin_height[0], k->cabin_height[1]);
  c.cabin_length = c.length * rng.uniform(k->cabin_length[0], k->cabin_length[1]);
  c.cabin_offset = k->cabin_offset * c.length;
  return c;
}

PersonShape random_person(nn::Rng& rng) {
  PersonShape p;
  p.height = rng.uniform(1.55f, 1.95f);
  p.shoulder = rng.uniform(0.36f, 0.48f) * p.height / 1.75f;
  return p;
}

void add_car(std::vector<Primitive>& out, const CarShape& c, Eigen::Vector2f xy, float yaw, uint16_t semantic,
             uint16_t instance) {
  const float body_top = c.clearance + c.body_height;
  out.push_back(box(xy, yaw, c.length, c.width, c.clearance, body_top, semantic, instance));
  out.push_back(box(local(xy, yaw, c.cabin_offset, 0.0f), yaw, c.cabin_length, c.width - 0.14f, body_top,
                    body_top + c.cabin_height, semantic, instance));
  const float wheel = 0.3f + 0.5f * c.clearance;  // radius
  for (float ahead : {0.5f * c.length - 0.85f, -0.5f * c.length + 0.85f})
    for (float side : {-1.0f, 1.0f})
      out.push_back(box(local(xy, yaw, ahead, side * (0.5f * c.width - 0.13f)), yaw, 2.0f * wheel, 0.22f, 0.0f,
                        std::max(2.0f * wheel, c.clearance + 0.05f), semantic, instance));
}

void add_person(std::vector<Primitive>& out, const PersonShape& p, Eigen::Vector2f xy, float yaw, float gait,
                uint16_t semantic, uint16_t instance) {
  const float h = p.height, swing = 0.22f * std::sin(gait) * h / 1.75f;
  const float hip = 0.48f * h, leg_r = 0.075f * h / 1.75f;
  for (float side : {-1.0f, 1.0f})
    out.push_back(cylinder(local(xy, yaw, side * swing, side * 0.095f), leg_r, 0.0f, hip, semantic, instance));
  out.push_back(ellipsoid({xy.x(), xy.y(), 0.65f * h}, {0.13f * h / 1.75f, 0.5f * p.shoulder - 0.04f, 0.19f * h}, yaw,
                          semantic, instance));
  for (float side : {-1.0f, 1.0f})
    out.push_back(cylinder(local(xy, yaw, -side * 0.6f * swing, side * (0.5f * p.shoulder)), 0.045f, 0.42f * h,
                           0.8f * h, semantic, instance));
  const float head = 0.11f * h / 1.75f;
  out.push_back(ellipsoid({xy.x(), xy.y(), h - head}, {head, head * 0.9f, head}, yaw, semantic, instance));
}

void add_cyclist(std::vector<Primitive>& out, const PersonShape& rider, Eigen::Vector2f xy, float yaw, float gait,
                 uint16_t semantic, uint16_t instance) {
  // Bicycle: two wheels, the frame and the handlebar.
  for (float ahead : {0.52f, -0.52f})
    out.push_back(box(local(xy, yaw, ahead, 0.0f), yaw, 0.66f, 0.05f, 0.0f, 0.66f, semantic, instance));
  out.push_back(box(xy, yaw, 0.95f, 0.06f, 0.5f, 0.82f, semantic, instance));
  out.push_back(box(local(xy, yaw, 0.45f, 0.0f), yaw, 0.08f, 0.56f, 0.98f, 1.04f, semantic, instance));
  // Rider: legs on the pedals, a leaning torso, arms to the handlebar, head.
  const float s = rider.height / 1.75f, pedal = 0.16f * std::sin(gait);
  for (float side : {-1.0f, 1.0f})
    out.push_back(cylinder(local(xy, yaw, -0.05f + side * pedal, side * 0.12f), 0.07f * s, 0.35f, 0.98f * s + 0.1f,
                           semantic, instance));
  out.push_back(ellipsoid({local(xy, yaw, -0.02f, 0.0f).x(), local(xy, yaw, -0.02f, 0.0f).y(), 1.3f * s},
                          {0.28f * s, 0.5f * rider.shoulder - 0.03f, 0.26f * s}, yaw, semantic, instance));
  for (float side : {-1.0f, 1.0f})
    out.push_back(box(local(xy, yaw, 0.25f, side * 0.24f), yaw, 0.42f, 0.08f, 1.05f, 1.3f * s, semantic, instance));
  const Eigen::Vector2f h = local(xy, yaw, 0.15f, 0.0f);
  out.push_back(ellipsoid({h.x(), h.y(), 1.62f * s}, {0.11f * s, 0.1f * s, 0.11f * s}, yaw, semantic, instance));
}

void add_tree(std::vector<Primitive>& out, Eigen::Vector2f xy, float trunk_radius, float trunk_height,
              float crown_radius, float crown_half_height, uint16_t instance) {
  out.push_back(cylinder(xy, trunk_radius, 0.0f, trunk_height + 0.5f * crown_half_height, sk::kTrunk, instance));
  out.push_back(ellipsoid({xy.x(), xy.y(), trunk_height + crown_half_height}, {crown_radius, crown_radius * 0.92f,
                          crown_half_height}, 0.0f, sk::kVegetation, instance));
}

void add_lamp_post(std::vector<Primitive>& out, Eigen::Vector2f xy, float height, float yaw, uint16_t instance) {
  out.push_back(cylinder(xy, 0.09f, 0.0f, height, sk::kPole, instance));
  out.push_back(box(local(xy, yaw, 0.35f, 0.0f), yaw, 0.8f, 0.28f, height - 0.15f, height + 0.05f, sk::kPole,
                    instance));
}

void add_sign(std::vector<Primitive>& out, Eigen::Vector2f xy, float height, float yaw, uint16_t instance) {
  out.push_back(cylinder(xy, 0.035f, 0.0f, height, sk::kPole, instance));
  out.push_back(box(local(xy, yaw, 0.05f, 0.0f), yaw + 1.5707963f, 0.6f, 0.04f, height - 0.62f, height,
                    sk::kTrafficSign, instance));
}

}  // namespace roctomap::sim
