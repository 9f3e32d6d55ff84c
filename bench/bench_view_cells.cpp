// Writes an infer output folder with one day of N cells (a lot-like map: a
// floor, parked cars in rows, pedestrians) for bench/view_page.py.
//   bench_view_cells OUT N
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/classes.hpp"
#include "mapping/map_export.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: bench_view_cells OUT N\n");
    return 2;
  }
  namespace fs = std::filesystem;
  using roctomap::mapping::CellView;
  const double res = 0.4;
  const long n = std::atol(argv[2]);
  // A square floor of 70 % of the cells, the rest as 5 x 11 x 4 cars and 2 x 2 x 5 pedestrians on it.
  const int side = static_cast<int>(std::sqrt(0.7 * static_cast<double>(n)));
  std::vector<CellView> cells;
  cells.reserve(static_cast<size_t>(n));
  auto add = [&](int label, int x, int y, int z) {
    CellView c;
    c.key = octomap::OcTreeKey(static_cast<uint16_t>(32768 + x), static_cast<uint16_t>(32768 + y),
                               static_cast<uint16_t>(32768 + z));
    c.centre = Eigen::Vector3d((x + 0.5) * res, (y + 0.5) * res, (z + 0.5) * res);
    c.label = label;
    c.probs.fill(0.1f);
    c.probs[label] = 0.7f;
    c.occupancy = 0.8f;
    c.last_time = 1000.0 + static_cast<double>(cells.size()) * 1e-3;
    c.last_frame = static_cast<int64_t>(cells.size() / 1000);
    c.observations = 1 + static_cast<int64_t>(cells.size() % 17);
    cells.push_back(c);
  };
  for (int x = 0; x < side; ++x)
    for (int y = 0; y < side; ++y) add(roctomap::kBackground, x, y, 0);
  for (int row = 0; static_cast<long>(cells.size()) < n && row * 14 + 12 < side; ++row)
    for (int slot = 0; slot * 7 + 5 < side && static_cast<long>(cells.size()) < n; ++slot) {
      const int x0 = slot * 7, y0 = row * 14;
      const bool car = (slot + row) % 5 != 0;
      for (int x = x0; x < x0 + (car ? 5 : 2); ++x)
        for (int y = y0; y < y0 + (car ? 11 : 2); ++y)
          for (int z = 1; z <= (car ? 4 : 5); ++z)
            if (static_cast<long>(cells.size()) < n) add(car ? roctomap::kCar : roctomap::kPedestrian, x, y, z);
    }
  fs::create_directories(fs::path(argv[1]) / "days" / "01");
  roctomap::mapping::write_cells_ply((fs::path(argv[1]) / "days" / "01" / "cells.ply").string(), cells, res);
  std::printf("%zu cells\n", cells.size());
  return 0;
}
