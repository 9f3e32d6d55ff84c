#pragma once
// Bird's-eye view of a day: world-frame points coloured by their SemanticKITTI
// label, the robot's path, a legend and a scale bar.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.hpp"

namespace roctomap::sim {

// Cars blue, pedestrians red, cyclists magenta (moving ones lighter), the
// background in greys and greens.
Rgb semantic_colour(uint16_t semantic);

struct BevView {
  Eigen::AlignedBox2f extent;    // world x, y shown, metres
  float pixels_per_metre = 6.0f;
  std::string title;
};

// points: [n, 3] world frame; labels: [n] semantic | instance << 16.
// Objects are drawn over the ground and background structure.
Image render_bev(const std::vector<float>& points, const std::vector<uint32_t>& labels,
                 const std::vector<Eigen::Vector2d>& path, const BevView& view);

}  // namespace roctomap::sim
