#pragma once
// One self-contained HTML page that draws semantic maps in 3D (three.js,
// embedded with its licence): panels side by side sharing one camera, each
// with one or more days; colour by class or by one class's probability, a
// toggle per class, a slider over the days, the robot's path, and the cell
// under a click (label, probabilities, occupancy, observations, last seen).
// It opens from disk with no server and no network.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "view/cell_encoding.hpp"

namespace roctomap::view {

struct PageDay {
  std::string name;                     // "08"
  std::vector<PageCell> cells;
  std::vector<Eigen::Vector3f> path;    // the robot's positions that day (world frame); may be empty
};

enum class PanelKind { kPrediction, kGroundTruth };

struct MapPanel {
  std::string title;
  PanelKind kind = PanelKind::kPrediction;
  std::vector<PageDay> days;  // at least one
};

// A class as the page draws it; MapPage::classes is indexed by class id, then
// "do not care".
struct PageClass {
  std::string name;
  std::array<uint8_t, 3> colour;  // sRGB
};

struct MapPage {
  std::string title;
  std::vector<PageClass> classes;  // kNumClasses + 1
  double resolution = 0.4;  // m
  std::vector<MapPanel> panels;  // at least one
  // HTML shown above the 3D view (a report's text, tables and images; the
  // caller's, inserted as it is). With it the page scrolls as a document and
  // the view is one screen high below it; without it the view fills the window.
  std::string header_html;
};

// The page's HTML. std::invalid_argument for a page without panels, a panel
// without days, a resolution that is not positive, a class table of another
// size, or a label outside the classes.
std::string map_page_html(const MapPage& page);
// map_page_html written atomically.
void write_map_page(const std::string& path, const MapPage& page);

}  // namespace roctomap::view
