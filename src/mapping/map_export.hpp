#pragma once
// Exports of a predicted map (the cells of a day, CellView):
//   - cells.ply: a binary little-endian PLY of the cell centres with the
//     label, the four class probabilities and the payload (occupancy, time,
//     frame, observations), plus a JSON side file FILE.json with the
//     resolution; read back losslessly by read_cells_ply (what `roctomap eval`
//     scores);
//   - a ColorOcTree .ot file (octovis) with each cell coloured by its class;
//   - bird's-eye views (PNG) of a prediction and of it beside the ground truth.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mapping/ground_truth.hpp"
#include "mapping/semantic_map.hpp"
#include "core/image.hpp"

namespace roctomap::mapping {

// The one palette of the paper's classes (and of "do not care") used by every
// export: background grey, car blue, pedestrian red, cyclist magenta (the
// simulator's object colours), "do not care" yellow.
Rgb class_colour(int label);

// PLY properties, in order: float x y z (cell centre), int label, float
// p_background p_car p_pedestrian p_cyclist, float occupancy, double
// last_time, int last_frame, uint observations. Atomic (both files).
void write_cells_ply(const std::string& path, const std::vector<CellView>& cells, double resolution);
// Needs x y z label p_background..p_cyclist; the payload properties are
// optional (0 when absent), unknown scalar properties are skipped. Keys come
// from the centres at the side file's resolution; `centre` is restored as the
// key's exact (double) cell centre. data::DataError naming the
// file for a missing side file, a truncated or foreign file (not binary
// little-endian PLY, list properties, other elements), a centre off the cell
// grid, a label outside the classes or a cell listed twice.
std::vector<CellView> read_cells_ply(const std::string& path, double* resolution);

// An octomap::ColorOcTree: every given cell is an occupied leaf (log-odds of
// its occupancy, or of OctoMap's upper clamp 0.971 when the cell's occupancy
// is not above 0.5) coloured by class_colour(label); inner nodes carry
// OctoMap's usual max occupancy and average colour. Atomic.
void write_color_octree(const std::string& path, const std::vector<CellView>& cells, double resolution);

struct MapBevView {
  Eigen::AlignedBox2d extent;  // world x, y shown (m); empty: fitted to the cells with a margin
  double pixels_per_metre = 8.0;
  double margin = 2.0;  // m, around the fitted extent
};

// Top view: one square per cell (resolution wide), the highest cell of a
// column on top and objects over the background; a title, a legend and a
// 10 m scale bar.
Image render_cells_bev(const std::vector<CellView>& cells, double resolution, const MapBevView& view,
                       const std::string& title);
// Three panels on one extent: the prediction, the ground truth (do-not-care
// cells in their own colour) and the errors (scored cells green when right,
// red when wrong; unscored and missing cells grey).
Image render_prediction_vs_truth(const std::vector<CellView>& pred, const GroundTruthMap& gt,
                                 const MapBevView& view, const std::string& title);

}  // namespace roctomap::mapping
