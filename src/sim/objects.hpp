#pragma once
// Object models built from primitives: cars, people, cyclists, trees, lamp
// posts, signs. Each appends its parts to `out`, all with one semantic id and
// one instance id (a tree's trunk and crown differ in semantics only).
// Positions are (x, y) on the ground; yaw is the heading of the object's
// front (rad, counter-clockwise from the world's x axis).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "nn/rng.hpp"
#include "sim/scene.hpp"

namespace roctomap::sim {

struct CarShape {
  float length = 4.5f, width = 1.8f;
  float clearance = 0.2f;     // ground to the underside of the body
  float body_height = 0.75f;  // the lower box
  float cabin_height = 0.5f;  // the upper box (greenhouse)
  float cabin_length = 2.5f;
  float cabin_offset = -0.2f;  // cabin centre ahead of the body centre
  float height() const { return clearance + body_height + cabin_height; }
};

// A random car: compact, saloon/estate, SUV or van (30/40/20/10 %).
CarShape random_car(nn::Rng& rng);

struct PersonShape {
  float height = 1.75f;
  float shoulder = 0.42f;  // width across the shoulders
};
PersonShape random_person(nn::Rng& rng);

// Body, cabin and four wheels.
void add_car(std::vector<Primitive>& out, const CarShape& car, Eigen::Vector2f xy, float yaw, uint16_t semantic,
             uint16_t instance);
// Legs, torso, arms and head; `gait` is the walking phase (rad; the legs
// swing with sin(gait), standing people have 0).
void add_person(std::vector<Primitive>& out, const PersonShape& p, Eigen::Vector2f xy, float yaw, float gait,
                uint16_t semantic, uint16_t instance);
// A bicycle (wheels, frame, handlebar) and its rider, both `semantic`.
void add_cyclist(std::vector<Primitive>& out, const PersonShape& rider, Eigen::Vector2f xy, float yaw, float gait,
                 uint16_t semantic, uint16_t instance);
// Trunk (trunk id) and crown (vegetation id).
void add_tree(std::vector<Primitive>& out, Eigen::Vector2f xy, float trunk_radius, float trunk_height,
              float crown_radius, float crown_half_height, uint16_t instance);
// Pole with a lamp head (pole id).
void add_lamp_post(std::vector<Primitive>& out, Eigen::Vector2f xy, float height, float yaw, uint16_t instance);
// Thin pole (pole id) and plate (traffic-sign id).
void add_sign(std::vector<Primitive>& out, Eigen::Vector2f xy, float height, float yaw, uint16_t instance);

// Primitive helpers: an upright box / cylinder / ellipsoid standing on the
// ground from z0 to z1 (the ellipsoid: centred at zc).
Primitive box(Eigen::Vector2f xy, float yaw, float length, float width, float z0, float z1, uint16_t semantic,
              uint16_t instance);
Primitive cylinder(Eigen::Vector2f xy, float radius, float z0, float z1, uint16_t semantic, uint16_t instance);
Primitive ellipsoid(Eigen::Vector3f centre, Eigen::Vector3f semi_axes, float yaw, uint16_t semantic,
                    uint16_t instance);

}  // namespace roctomap::sim
