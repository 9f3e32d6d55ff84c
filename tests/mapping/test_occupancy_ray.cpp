// detail::trace_ray (the insertion's ray traversal) against OctoMap's own
// computeRayKeys: the same cells in the same order, and the same refusals.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <random>
#include <vector>

#include "mapping/occupancy_ray.hpp"

namespace roctomap::mapping {
namespace {

using octomap::point3d;

// Both traversals of one ray; counts rays whose lists differ.
struct Compare {
  octomap::OcTree tree{0.4};
  octomap::KeyRay ray;
  std::vector<octomap::OcTreeKey> ours;
  int rays = 0, differ = 0, refused = 0;
  size_t cells = 0;

  void operator()(const point3d& origin, const point3d& end) {
    ours.clear();
    const bool a = detail::trace_ray(tree, origin, end, [&](const octomap::OcTreeKey& k) { ours.push_back(k); });
    const bool b = tree.computeRayKeys(origin, end, ray);
    ++rays;
    if (!b) ++refused;
    std::vector<octomap::OcTreeKey> theirs(ray.begin(), ray.end());
    if (!b) theirs.clear();
    if (a != b || ours != theirs) ++differ;
    cells += ours.size();
  }
};

TEST(OccupancyRay, SameCellsAsComputeRayKeysOnRandomRays) {
  Compare cmp;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> near(-5.0f, 5.0f), far(-70.0f, 70.0f), height(-3.0f, 6.0f);
  for (int i = 0; i < 100000; ++i) {
    const point3d origin(near(rng), near(rng), near(rng) * 0.3f + 1.5f);
    cmp(origin, point3d(far(rng), far(rng), height(rng)));
  }
  EXPECT_EQ(cmp.differ, 0);
  EXPECT_GT(cmp.cells, 100000u * 50u);  // long rays: the test walks millions of cells
}

// Ends and origins on the lattice of half cells (cell centres and faces,
// edges and corners at multiples of 0.2 m), along axes and diagonals: the
// rays where a tie between tMax values and its rounding decide the cell.
TEST(OccupancyRay, SameCellsOnAxesDiagonalsAndThroughCorners) {
  Compare cmp;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> lattice(-150, 150), small(-20, 20);
  const int dirs[][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {1, 1, 0}, {1, -1, 0},
                         {1, 1, 1}, {-1, 1, -1}, {2, 1, 0}, {3, 2, 1}, {1, 0, 1}, {0, -1, 1}};
  for (int i = 0; i < 20000; ++i) {
    const point3d origin(0.2f * small(rng), 0.2f * small(rng), 0.2f * small(rng));
    const auto& d = dirs[i % std::size(dirs)];
    const float t = 0.2f * static_cast<float>(std::abs(lattice(rng)) + 1);
    cmp(origin, origin + point3d(t * d[0], t * d[1], t * d[2]));
    cmp(origin, point3d(0.2f * lattice(rng), 0.2f * lattice(rng), 0.2f * small(rng)));
  }
  EXPECT_EQ(cmp.differ, 0);
  EXPECT_EQ(cmp.refused, 0);
}

TEST(OccupancyRay, SameCellForOriginAndEndVisitsNothing) {
  Compare cmp;
  cmp(point3d(0.1f, 0.1f, 0.1f), point3d(0.3f, 0.2f, 0.35f));
  EXPECT_EQ(cmp.differ, 0);
  EXPECT_TRUE(cmp.ours.empty());
}

TEST(OccupancyRay, EndsOutsideTheTreeAreRefusedAsOctoMapRefusesThem) {
  Compare cmp;
  const float outside = 0.4f * 32768.0f + 10.0f;  // beyond the tree's half extent
  cmp(point3d(0, 0, 0), point3d(outside, 0, 0));
  cmp(point3d(outside, 0, 0), point3d(0, 0, 0));
  EXPECT_EQ(cmp.refused, 2);
  EXPECT_EQ(cmp.differ, 0);
}

}  // namespace
}  // namespace roctomap::mapping
