#include "sim/bev.hpp"

#include <algorithm>
#include <cmath>

#include "sim/labels.hpp"

namespace roctomap::sim {
namespace {

// Drawing order: ground first, then structure, then objects.
int layer(uint16_t semantic) {
  switch (semantic) {
    case sk::kRoad: case sk::kParking: case sk::kSidewalk: case sk::kTerrain: case sk::kUnlabeled: return 0;
    default: return class_of(semantic) == kBackground ? 1 : 2;
  }
}

struct LegendEntry {
  const char* name;
  uint16_t semantic;
};
constexpr LegendEntry kLegend[] = {
    {"car", sk::kCar}, {"moving car", sk::kMovingCar}, {"person", sk::kPerson},
    {"moving person", sk::kMovingPerson}, {"cyclist", sk::kMovingBicyclist}, {"road", sk::kRoad},
    {"parking", sk::kParking}, {"sidewalk", sk::kSidewalk}, {"terrain", sk::kTerrain},
    {"building", sk::kBuilding}, {"vegetation", sk::kVegetation}, {"trunk", sk::kTrunk},
    {"fence", sk::kFence}, {"pole, sign", sk::kPole}, {"other object", sk::kOtherObject},
};
constexpr Rgb kPathColour{255, 140, 0};

}  // namespace

Rgb semantic_colour(uint16_t semantic) {
  switch (semantic) {
    case sk::kCar: return {20, 70, 220};
    case sk::kMovingCar: return {40, 170, 255};
    case sk::kPerson: return {200, 0, 0};
    case sk::kMovingPerson: return {255, 70, 70};
    case sk::kBicyclist: return {190, 0, 190};
    case sk::kMovingBicyclist: return {240, 60, 240};
    case sk::kRoad: return {170, 170, 170};
    case sk::kParking: return {196, 196, 196};
    case sk::kSidewalk: return {222, 222, 222};
    case sk::kTerrain: return {180, 215, 160};
    case sk::kBuilding: return {80, 80, 80};
    case sk::kFence: return {125, 125, 110};
    case sk::kVegetation: return {50, 135, 50};
    case sk::kTrunk: return {95, 110, 70};
    case sk::kPole: case sk::kTrafficSign: return {30, 30, 30};
    case sk::kOtherObject: return {110, 150, 130};
    default: return {255, 255, 255};
  }
}

Image render_bev(const std::vector<float>& points, const std::vector<uint32_t>& labels,
                 const std::vector<Eigen::Vector2d>& path, const BevView& view) {
  const float ppm = view.pixels_per_metre;
  const Eigen::Vector2f size = view.extent.sizes();
  const int w = std::max(1, static_cast<int>(std::ceil(size.x() * ppm)));
  const int h = std::max(1, static_cast<int>(std::ceil(size.y() * ppm)));
  Image img(w, h, {255, 255, 255});
  auto px = [&](double x, double y) {
    return Eigen::Vector2i(static_cast<int>(std::floor((x - view.extent.min().x()) * ppm)),
                           h - 1 - static_cast<int>(std::floor((y - view.extent.min().y()) * ppm)));
  };

  // Points, layer by layer; within a layer in input order.
  const size_t n = labels.size();
  for (int l = 0; l < 3; ++l)
    for (size_t i = 0; i < n; ++i) {
      const uint16_t sem = semantic_of(labels[i]);
      if (layer(sem) != l) continue;
      const Eigen::Vector2i p = px(points[3 * i], points[3 * i + 1]);
      const Rgb c = semantic_colour(sem);
      if (l == 2) {
        fill_rect(img, p.x(), p.y(), 2, 2, c);  // objects are sparse; make them visible
      } else {
        img.set(p.x(), p.y(), c);
      }
    }

  // Robot path.
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2i a = px(path[i - 1].x(), path[i - 1].y()), b = px(path[i].x(), path[i].y());
    draw_line(img, a.x(), a.y(), b.x(), b.y(), kPathColour, 2);
  }
  if (!path.empty()) {
    const Eigen::Vector2i s = px(path.front().x(), path.front().y());
    fill_rect(img, s.x() - 4, s.y() - 4, 9, 9, kPathColour);
  }

  // Legend, title and a 10 m scale bar.
  const int rows = static_cast<int>(std::size(kLegend)) + 1, row_h = 11, lw = 112;
  fill_rect(img, 4, 4, lw, rows * row_h + 8, {255, 255, 255});
  draw_rect(img, 4, 4, lw, rows * row_h + 8, {0, 0, 0});
  int y = 9;
  for (const LegendEntry& e : kLegend) {
    fill_rect(img, 9, y, 8, 8, semantic_colour(e.semantic));
    draw_text(img, 22, y, e.name, {0, 0, 0});
    y += row_h;
  }
  fill_rect(img, 9, y + 3, 8, 2, kPathColour);
  draw_text(img, 22, y, "robot path", {0, 0, 0});
  if (!view.title.empty()) draw_text(img, w - text_width(view.title, 2) - 8, 8, view.title, {0, 0, 0}, 2);
  const int bar = static_cast<int>(std::lround(10.0f * ppm));
  fill_rect(img, w - bar - 10, h - 14, bar, 3, {0, 0, 0});
  draw_text(img, w - bar - 10, h - 26, "10 m", {0, 0, 0});
  return img;
}

}  // namespace roctomap::sim
