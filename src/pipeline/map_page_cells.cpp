#include "pipeline/map_page_cells.hpp"

#include "core/classes.hpp"
#include "mapping/map_export.hpp"

namespace roctomap::pipeline {

std::vector<view::PageCell> page_cells(const std::vector<mapping::CellView>& cells) {
  std::vector<view::PageCell> out(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    const mapping::CellView& c = cells[i];
    view::PageCell& p = out[i];
    p.key = {c.key[0], c.key[1], c.key[2]};
    p.label = c.label;
    p.probs = c.probs;
    p.occupancy = c.occupancy;
    p.last_time = c.last_time;
    p.last_frame = c.last_frame;
    p.observations = c.observations;
  }
  return out;
}

std::vector<view::PageCell> page_cells(const mapping::GroundTruthMap& gt) {
  std::vector<view::PageCell> out(gt.cells().size());
  for (size_t i = 0; i < out.size(); ++i) {
    const mapping::GroundTruthCell& g = gt.cells()[i];
    view::PageCell& p = out[i];
    p.key = {g.key[0], g.key[1], g.key[2]};
    p.label = g.label;
    if (g.label >= 0 && g.label < kNumClasses) p.probs[g.label] = 1.0f;
    p.occupancy = 1.0f;
    p.observations = g.points;
  }
  return out;
}

std::vector<view::PageClass> page_classes() {
  std::vector<view::PageClass> classes;
  auto add = [&](const std::string& name, int label) {
    const Rgb c = mapping::class_colour(label);
    classes.push_back({name, {c.r, c.g, c.b}});
  };
  for (int k = 0; k < kNumClasses; ++k) add(class_names()[k], k);
  add("do not care", kIgnoreLabel);
  return classes;
}

}  // namespace roctomap::pipeline
