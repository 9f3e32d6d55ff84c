#pragma once
// The simulated world and ray casting into it: a gently sloped ground plane
// with labelled surface regions, and primitives standing on it (yawed boxes,
// vertical capped cylinders, yawed ellipsoids).
//
// Heights are measured above the ground. A ray is carried into
// ground-relative coordinates (x, y, z - g(x, y)); g is affine, so the ray
// stays a line with the same parameter t (the range along the unit world
// direction), the ground becomes z = 0 and every primitive is axis-aligned in
// z. Walls stay vertical; a flat roof follows the slope (a 0.5 % shear).
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace roctomap::sim {

enum class Shape : uint8_t { kBox, kCylinder, kEllipsoid };

struct Primitive {
  Shape shape = Shape::kBox;
  Eigen::Vector3f centre{0.0f, 0.0f, 0.5f};  // x, y in the world; z above the ground
  // Box: half extents along its own x, y, z; cylinder: (radius, radius, half
  // height); ellipsoid: semi-axes along its own x, y, z.
  Eigen::Vector3f half{0.5f, 0.5f, 0.5f};
  float yaw = 0.0f;         // rad about z (boxes and ellipsoids)
  float mesh_pitch = 0.0f;  // > 0: a chain-link mesh; only rays meeting its wires return
  uint16_t semantic = 0;    // SemanticKITTI id
  uint16_t instance = 0;
};

struct GroundRegion {  // an axis-aligned rectangle of one surface class
  float x0, y0, x1, y1;
  uint16_t semantic;
};

struct Ground {
  float z0 = 0.0f, slope_x = 0.0f, slope_y = 0.0f;  // g(x, y) = z0 + slope_x x + slope_y y
  std::vector<GroundRegion> regions;                // first match wins
  uint16_t default_semantic = 72;                   // terrain

  float height(float x, float y) const { return z0 + slope_x * x + slope_y * y; }
  uint16_t semantic_at(float x, float y) const;
};

// A primitive prepared for ray tests: yaw as cosine and sine, a bounding
// circle for culling.
struct Solid {
  Shape shape;
  float cx, cy, cz, hx, hy, hz;
  float cos_yaw, sin_yaw;
  float mesh_pitch;
  float radius_xy;  // bounding circle about (cx, cy)
  uint16_t semantic, instance;
};
Solid make_solid(const Primitive& p);

// A ray in ground-relative coordinates; d is the world unit direction with its
// z reduced by the slope.
struct Ray {
  Eigen::Vector3f o, d;
};

// Entry parameter t > t_min of the ray into the solid, if below t_max. A ray
// starting inside a solid does not hit it.
bool intersect(const Solid& s, const Ray& ray, float t_max, float& t);

struct Hit {
  float t = std::numeric_limits<float>::infinity();
  uint16_t semantic = 0, instance = 0;
  bool valid() const { return t < std::numeric_limits<float>::infinity(); }
};

class Scene {
 public:
  // Bins the primitives into a uniform 2D grid of `cell` metres.
  Scene(Ground ground, const std::vector<Primitive>& primitives, float cell = 2.0f);

  // Nearest hit within max_range from a world origin along a unit world
  // direction: the ground, the grid's solids and, in addition, `extra` (this
  // instant's movers, culled by the caller).
  Hit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_range,
           std::span<const Solid* const> extra = {}) const;

  Ray to_ground_frame(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir) const;
  const Ground& ground() const { return ground_; }
  const std::vector<Solid>& solids() const { return solids_; }

 private:
  Ground ground_;
  std::vector<Solid> solids_;
  float top_ = 0.0f;  // highest point of any solid above the ground
  // Grid: nx x ny cells from (x0, y0); cell c holds solids
  // cell_items_[cell_start_[c] .. cell_start_[c + 1]).
  float x0_ = 0.0f, y0_ = 0.0f, cell_ = 2.0f;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_, cell_items_;
};

}  // namespace roctomap::sim
