// Writes the output folder of `roctomap infer` that the browser test opens:
// OUT/days/01 and OUT/days/02 with cells.ply of known cells (a floor of
// background, a car block, a pedestrian column, a cyclist), and OUT/fixture.json listing, per day and class, the centres
// of cells on top (seen from above) where the screenshot must show the
// class's colour.
//   make_view_fixture OUT
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/classes.hpp"
#include "mapping/map_export.hpp"

namespace {

using roctomap::mapping::CellView;
constexpr double kRes = 0.4;

struct Block {
  int label, x0, y0, nx, ny, nz;  // cells: [x0, x0 + nx) x [y0, y0 + ny) x [1, 1 + nz), floor at z index 0
};

CellView cell(int label, int ix, int iy, int iz, int64_t frame) {
  CellView c;
  c.key = octomap::OcTreeKey(static_cast<uint16_t>(32768 + ix), static_cast<uint16_t>(32768 + iy),
                             static_cast<uint16_t>(32768 + iz));
  c.centre = Eigen::Vector3d((ix + 0.5) * kRes, (iy + 0.5) * kRes, (iz + 0.5) * kRes);
  c.label = label;
  c.probs.fill(0.05f);
  c.probs[label] = 0.85f;
  c.occupancy = 0.9f;
  c.last_time = 100.0 + frame * 0.1;
  c.last_frame = frame;
  c.observations = 3 + ix % 5;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_view_fixture OUT\n");
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path out(argv[1]);
  nlohmann::json fixture = {{"resolution", kRes}, {"days", nlohmann::json::object()}};
  // The car moves between the days; the rest stays.
  const std::vector<std::vector<Block>> days = {
      {{roctomap::kCar, 10, 8, 11, 5, 4}, {roctomap::kPedestrian, 30, 30, 3, 3, 5}, {roctomap::kCyclist, 5, 28, 5, 3, 4}},
      {{roctomap::kCar, 22, 22, 11, 5, 4}, {roctomap::kPedestrian, 30, 30, 3, 3, 5}, {roctomap::kCyclist, 5, 28, 5, 3, 4}}};
  for (size_t d = 0; d < days.size(); ++d) {
    char name[32];
    std::snprintf(name, sizeof name, "%02zu", d + 1);
    std::vector<CellView> cells;
    nlohmann::json top = {{"background", nlohmann::json::array()}, {"car", nlohmann::json::array()},
                          {"pedestrian", nlohmann::json::array()}, {"cyclist", nlohmann::json::array()}};
    int64_t frame = 0;
    // The floor, 40 x 40 cells.
    for (int x = 0; x < 40; ++x)
      for (int y = 0; y < 40; ++y) cells.push_back(cell(roctomap::kBackground, x, y, 0, frame++));
    for (const Block& b : days[d])
      for (int x = b.x0; x < b.x0 + b.nx; ++x)
        for (int y = b.y0; y < b.y0 + b.ny; ++y)
          for (int z = 1; z <= b.nz; ++z) cells.push_back(cell(b.label, x, y, z, frame++));
    // Centres of cells on top, away from the edges of their block.
    for (const Block& b : days[d])
      for (int x = b.x0 + 1; x < b.x0 + b.nx - 1; ++x)
        for (int y = b.y0 + 1; y < b.y0 + b.ny - 1; ++y)
          top[roctomap::class_names()[b.label]].push_back({(x + 0.5) * kRes, (y + 0.5) * kRes, (b.nz + 0.5) * kRes});
    for (int x = 2; x < 38; x += 6)
      for (int y = 14; y < 26; y += 5)
        if (!(x >= 9 && x <= 21 && y >= 7 && y <= 13)) top["background"].push_back({(x + 0.5) * kRes, (y + 0.5) * kRes, 0.5 * kRes});
    // Remove floor samples under day 2's car.
    nlohmann::json& bg = top["background"];
    for (size_t i = bg.size(); i-- > 0;) {
      const double x = bg[i][0].get<double>() / kRes, y = bg[i][1].get<double>() / kRes;
      for (const Block& b : days[d])
        if (x >= b.x0 - 2 && x < b.x0 + b.nx + 2 && y >= b.y0 - 2 && y < b.y0 + b.ny + 2) {
          bg.erase(i);
          break;
        }
    }
    fs::create_directories(out / "days" / name);
    roctomap::mapping::write_cells_ply((out / "days" / name / "cells.ply").string(), cells, kRes);
    fixture["days"][name] = {{"cells", cells.size()}, {"top", top}};
  }
  std::ofstream(out / "fixture.json") << fixture.dump(1) << "\n";
  return 0;
}
