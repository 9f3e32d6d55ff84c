#include "pipeline/view_job.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/atomic_file.hpp"
#include "data/class_map.hpp"
#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "mapping/map_export.hpp"
#include "mapping/semantic_map_cells.hpp"
#include "pipeline/map_page_cells.hpp"
#include "view/map_page.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
namespace {

// The days of an infer output folder: OUT/days/SS with a cells.ply, sorted.
std::vector<std::string> infer_days(const fs::path& dir) {
  std::vector<std::string> days;
  std::error_code ec;
  if (!fs::is_directory(dir / "days", ec)) return days;
  for (const fs::directory_entry& e : fs::directory_iterator(dir / "days"))
    if (fs::exists(e.path() / "cells.ply")) days.push_back(e.path().filename().string());
  std::sort(days.begin(), days.end());
  return days;
}

// The days listed in the progress.json beside a map.h5, if any.
std::vector<std::string> progress_days(const fs::path& map) {
  const fs::path p = map.parent_path() / "progress.json";
  if (!fs::exists(p)) return {};
  try {
    std::ifstream in(p);
    return nlohmann::json::parse(in).at("days_done").get<std::vector<std::string>>();
  } catch (const std::exception&) {
    return {};  // not ours: the path is an extra
  }
}

std::vector<Eigen::Vector3f> day_path(const std::string& root, const std::string& day) {
  const data::SemanticKittiSequence seq =
      data::SemanticKittiSequence::open(root, day, data::default_semantickitti_class_map());
  std::vector<Eigen::Vector3f> path(seq.size());
  for (size_t i = 0; i < seq.size(); ++i) path[i] = seq.pose(i).translation().cast<float>();
  return path;
}

}  // namespace

ViewSummary run_view(const ViewJob& job) {
  const fs::path input(job.input);
  std::error_code ec;
  if (!fs::exists(input, ec)) throw std::invalid_argument(job.input + ": no such file or folder");
  view::MapPage page;
  page.classes = page_classes();
  view::MapPanel panel;
  const std::vector<std::string> folder_days = fs::is_directory(input) ? infer_days(input) : std::vector<std::string>{};
  std::string map_file;
  if (fs::is_directory(input) && folder_days.empty()) {
    if (!fs::exists(input / "map.h5"))
      throw std::invalid_argument(job.input + ": not an output folder of roctomap infer (no days/SS/cells.ply, no map.h5)");
    map_file = (input / "map.h5").string();
  } else if (!fs::is_directory(input)) {
    map_file = job.input;
  }
  if (map_file.empty()) {
    // An infer output folder: one page day per day map.
    const std::vector<std::string> days = job.days.empty() ? folder_days : data::parse_day_list(job.days, folder_days);
    double resolution = 0;
    for (const std::string& d : days) {
      double r = 0;
      view::PageDay day{d, page_cells(mapping::read_cells_ply((input / "days" / d / "cells.ply").string(), &r)), {}};
      if (resolution > 0 && r != resolution)
        throw data::DataError((input / "days" / d / "cells.ply").string(),
                              "resolution " + std::to_string(r) + " m, the other days have " + std::to_string(resolution));
      resolution = r;
      panel.days.push_back(std::move(day));
    }
    page.resolution = resolution;
  } else {
    // A saved map: one page day, with the path of its days.
    std::vector<mapping::CellView> cells = mapping::read_map_cells(map_file, &page.resolution);
    if (!job.all_cells) std::erase_if(cells, [](const mapping::CellView& c) { return c.occupancy <= 0.5f; });
    panel.days.push_back({"map", page_cells(cells), {}});
  }
  if (!job.data_root.empty()) {
    const std::vector<std::string> available = data::list_sequences(job.data_root);
    if (map_file.empty()) {
      for (view::PageDay& day : panel.days) {
        if (std::find(available.begin(), available.end(), day.name) == available.end())
          throw std::invalid_argument(job.data_root + ": no day " + day.name + " for the robot's path");
        day.path = day_path(job.data_root, day.name);
      }
    } else {
      const std::vector<std::string> days =
          job.days.empty() ? progress_days(map_file) : data::parse_day_list(job.days, available);
      for (const std::string& d : days) {
        const std::vector<Eigen::Vector3f> p = day_path(job.data_root, d);
        panel.days[0].path.insert(panel.days[0].path.end(), p.begin(), p.end());
      }
    }
  }
  fs::path named = fs::absolute(input).lexically_normal();
  if (named.filename().empty()) named = named.parent_path();  // "runs/nap/"
  const std::string name = named.filename().string();
  panel.title = map_file.empty() ? name : fs::path(map_file).filename().string();
  page.title = job.title.empty() ? "roctomap: " + (map_file.empty() ? name : map_file) : job.title;
  page.panels.push_back(std::move(panel));

  ViewSummary summary;
  for (const view::PageDay& d : page.panels[0].days) {
    ++summary.days;
    summary.cells += d.cells.size();
    summary.path_points += d.path.size();
  }
  const fs::path out(job.out);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  const std::string html = view::map_page_html(page);
  summary.bytes = html.size();
  core::write_text_atomic(job.out, html);
  return summary;
}

}  // namespace roctomap::pipeline
