#include "sim/bev.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/canvas.hpp"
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

  // Points, layer by layer; within a layer in input order. Objects are sparse,
  // so each is a 2 x 2 square.
  const size_t n = labels.size();
  for (int l = 0; l < 3; ++l)
    for (size_t i = 0; i < n; ++i) {
      const uint16_t sem = semantic_of(labels[i]);
      if (layer(sem) != l) continue;
      const Eigen::Vector2i p = px(points[3 * i], points[3 * i + 1]);
      const Rgb c = semantic_colour(sem);
      const int side = l == 2 ? 2 : 1;
      for (int dy = 0; dy < side; ++dy)
        for (int dx = 0; dx < side; ++dx) img.set(p.x() + dx, p.y() + dy, c);
    }

  Canvas cv(img);
  // Robot path, through the pixel centres, and a square at its start.
  std::vector<std::pair<double, double>> line;
  for (const Eigen::Vector2d& q : path) {
    const Eigen::Vector2i p = px(q.x(), q.y());
    line.emplace_back(p.x() + 0.5, p.y() + 0.5);
  }
  cv.polyline(line, kPathColour, 2);
  if (!path.empty()) cv.fill_rect(line.front().first - 4.5, line.front().second - 4.5, 9, 9, kPathColour);

  // Legend, title and a 10 m scale bar.
  constexpr double kText = 11, kTitle = 15;
  constexpr Rgb kInk{0, 0, 0};
  const TextSize font = cv.measure("", kText);
  const int row_h = static_cast<int>(std::ceil(font.ascent + font.descent)) + 1;
  double name_w = cv.measure("robot path", kText).width;
  for (const LegendEntry& e : kLegend) name_w = std::max(name_w, cv.measure(e.name, kText).width);
  const int rows = static_cast<int>(std::size(kLegend)) + 1, lw = 22 + static_cast<int>(std::ceil(name_w)) + 6;
  cv.fill_rect(4, 4, lw, rows * row_h + 8, {255, 255, 255});
  cv.stroke_rect(4, 4, lw, rows * row_h + 8, kInk);
  double y = 8;
  for (const LegendEntry& e : kLegend) {
    cv.fill_rect(9, y + (row_h - 8) / 2, 8, 8, semantic_colour(e.semantic));
    cv.text(22, y + font.ascent, e.name, kInk, kText);
    y += row_h;
  }
  cv.fill_rect(9, y + row_h / 2 - 1, 8, 2, kPathColour);
  cv.text(22, y + font.ascent, "robot path", kInk, kText);
  if (!view.title.empty()) {
    const TextSize t = cv.measure(view.title, kTitle, Weight::kBold);
    cv.text(w - t.width - 8, 8 + t.ascent, view.title, kInk, kTitle, Weight::kBold);
  }
  const int bar = static_cast<int>(std::lround(10.0f * ppm));
  cv.fill_rect(w - bar - 10, h - 14, bar, 3, kInk);
  cv.text(w - bar - 10, h - 18, "10 m", kInk, kText);
  cv.finish();
  return img;
}

}  // namespace roctomap::sim
