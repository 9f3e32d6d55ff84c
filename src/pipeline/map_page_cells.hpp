#pragma once
// The map page's cells and classes (src/view) from the mapping library's
// cells, ground truths and palette.
#include <vector>

#include "mapping/ground_truth.hpp"
#include "mapping/semantic_map.hpp"
#include "view/map_page.hpp"

namespace roctomap::pipeline {

std::vector<view::PageCell> page_cells(const std::vector<mapping::CellView>& cells);
// A ground truth: its label ("do not care" kept), the label's probability 1,
// occupancy 1, the labelled points as the observation count, no time.
std::vector<view::PageCell> page_cells(const mapping::GroundTruthMap& gt);
// The classes and "do not care" in the palette of every export (mapping::class_colour).
std::vector<view::PageClass> page_classes();

}  // namespace roctomap::pipeline
