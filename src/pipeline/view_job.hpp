#pragma once
// `roctomap view` as a library: the 3D map page (src/view) of a saved map or
// of the output folder of `roctomap infer`.
//   MAP.h5       the map's occupied cells (all cells with a payload with
//                all_cells), as map.ply and map.ot hold them
//   INFER_OUT    one page day per OUT/days/SS/cells.ply (the day's predicted
//                map, the cells `roctomap eval` scores), with a day slider
// With data_root, the robot's path of each day from ROOT/sequences/SS/poses.txt
// (for MAP.h5, of the days named in `days`, or of the days in the
// progress.json beside it).
#include <cstddef>
#include <string>
#include <vector>

namespace roctomap::pipeline {

struct ViewJob {
  std::string input;                 // MAP.h5 or an infer output folder
  std::string out;                   // the HTML page
  std::string data_root;             // "" = no robot path
  std::string days;                  // a day list ("08-14", "03,05"); "" = every day there is
  std::string title;                 // "" = from the input's name
  bool all_cells = false;            // MAP.h5: also the cells no longer occupied
};

struct ViewSummary {
  size_t days = 0, cells = 0, path_points = 0;
  size_t bytes = 0;  // of the page
};

// data::DataError naming the file for unreadable input; std::invalid_argument
// for an input that is neither a map nor an infer output folder, or days it lacks.
ViewSummary run_view(const ViewJob& job);

}  // namespace roctomap::pipeline
