// The simulator's bird's-eye view: a point's pixel has its class colour
// (objects drawn over the ground), the legend and title are text, and the
// robot path is drawn where the poses are.
#include <gtest/gtest.h>

#include "sim/bev.hpp"
#include "sim/labels.hpp"

using namespace roctomap;
using namespace roctomap::sim;

namespace {

const Rgb kWhite{255, 255, 255};

BevView view_100m() {
  BevView v;
  v.extent = Eigen::AlignedBox2f(Eigen::Vector2f(0, 0), Eigen::Vector2f(100, 50));
  v.pixels_per_metre = 4;  // 400 x 200 pixels
  v.title = "day 03; 5 \u00b5s";
  return v;
}

}  // namespace

TEST(SimBev, PointPixelsHaveTheirClassColour) {
  // World (x, y) -> pixel (floor(4 x), 199 - floor(4 y)).
  const std::vector<float> pts{60.1f, 20.1f, 0.f,   // road at (240, 119)
                               60.1f, 20.1f, 1.f,   // a car on the same spot, drawn over the road
                               80.1f, 10.1f, 0.f};  // a building at (320, 159)
  const std::vector<uint32_t> labels{pack_label(sk::kRoad, 0), pack_label(sk::kCar, 7), pack_label(sk::kBuilding, 0)};
  const Image img = render_bev(pts, labels, {}, view_100m());
  ASSERT_EQ(img.width(), 400);
  ASSERT_EQ(img.height(), 200);
  EXPECT_EQ(img.get(240, 119), semantic_colour(sk::kCar));
  EXPECT_EQ(img.get(241, 120), semantic_colour(sk::kCar));  // objects are 2 x 2
  EXPECT_EQ(img.get(320, 159), semantic_colour(sk::kBuilding));
  EXPECT_EQ(img.get(321, 159), kWhite);
  // Without the points those pixels are background; the legend and title are drawn either way.
  const Image empty = render_bev({}, {}, {}, view_100m());
  EXPECT_EQ(empty.get(240, 119), kWhite);
  EXPECT_EQ(empty.get(320, 159), kWhite);
  size_t dark = 0, changed = 0;
  for (size_t i = 0; i < img.pixels().size(); ++i) {
    const Rgb c = empty.pixels()[i];
    dark += c.r < 100 && c.g < 100 && c.b < 100;
    changed += !(c == img.pixels()[i]);
  }
  EXPECT_GT(dark, 300u) << "legend, title and scale bar text";
  EXPECT_EQ(changed, 5u) << "the car's 2 x 2 and the building's pixel";
}

TEST(SimBev, RobotPathIsDrawnAlongThePoses) {
  const std::vector<Eigen::Vector2d> path{{50, 10}, {90, 10}};
  const Image img = render_bev({}, {}, path, view_100m());
  const Rgb path_colour = img.get(300, 159);  // on the path: 4 * 75, 199 - 40
  EXPECT_NE(path_colour, kWhite);
  EXPECT_GT(path_colour.r, 200);
  EXPECT_LT(path_colour.b, 100);
  for (int x = 210; x < 350; ++x) EXPECT_EQ(img.get(x, 159), path_colour) << "x = " << x;
  EXPECT_EQ(img.get(300, 150), kWhite);
  EXPECT_EQ(img.get(300, 170), kWhite);
}
