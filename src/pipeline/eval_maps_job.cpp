#include "pipeline/eval_maps_job.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.hpp"
#include "core/image.hpp"
#include "data/day_list.hpp"
#include "data/types.hpp"
#include "mapping/map_eval.hpp"
#include "mapping/map_export.hpp"
#include "pipeline/stage.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> subfolders(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

void write_text(const std::string& path, const std::string& text) {
  core::check_output_dir(path);
  core::write_text_atomic(path, text);
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw data::DataError(path, "cannot open");
  try {
    return nlohmann::json::parse(f);
  } catch (const std::exception& e) {
    throw data::DataError(path, std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace

EvalMapsResult run_eval_maps(const EvalMapsJob& job) {
  if (job.pred_dir.empty()) throw std::invalid_argument("eval: --pred is required (or use `roctomap eval detector`)");
  if (job.ground_truth.data_root.empty() && job.ground_truth.dir.empty())
    throw std::invalid_argument("eval: --data or --gt is required");
  const fs::path days_dir = fs::path(job.pred_dir) / "days";
  const std::vector<std::string> days = data::parse_day_list(job.days, subfolders(days_dir));
  EvalMapsResult r;
  r.name = job.name.empty() ? fs::path(job.pred_dir).lexically_normal().filename().string() : job.name;

  std::vector<std::pair<std::string, mapping::DayEval>> results;
  for (const std::string& day : days) {
    double resolution = 0;
    const std::vector<mapping::CellView> pred =
        mapping::read_cells_ply((days_dir / day / "cells.ply").string(), &resolution);
    const mapping::GroundTruthMap gt = day_ground_truth(job.ground_truth, day, resolution).map;
    const mapping::DayEval d = mapping::evaluate_day(pred, gt);
    spdlog::info("day {}: {} cells scored; excluded: {} do not care, {} missing from the map; {} predicted cells "
                 "without ground truth",
                 day, d.cells.evaluated, d.cells.do_not_care, d.cells.missing, d.cells.unscored);
    if (!job.bev_dir.empty()) {
      fs::create_directories(job.bev_dir);
      const std::string png = (fs::path(job.bev_dir) / ("day" + day + ".png")).string();
      write_png(mapping::render_prediction_vs_truth(pred, gt, {}, r.name + ", day " + day), png);
      spdlog::info("wrote {}", png);
    }
    results.emplace_back(day, d);
  }
  r.scores = mapping::evaluation_json(results);

  nlohmann::json j = r.scores;
  j["method"] = r.name;
  std::vector<std::pair<std::string, nlohmann::json>> methods{{r.name, j}};
  for (const std::string& c : job.compare) {
    const size_t eq = c.find('=');
    if (eq == std::string::npos || eq == 0) throw std::invalid_argument("eval: --compare wants NAME=FILE, got '" + c + "'");
    methods.emplace_back(c.substr(0, eq), read_json(c.substr(eq + 1)));
  }
  r.table = mapping::table_markdown(methods);
  if (!job.json_path.empty()) {
    write_text(job.json_path, j.dump(2) + "\n");
    spdlog::info("wrote {}", job.json_path);
  }
  if (!job.markdown_path.empty()) {
    write_text(job.markdown_path, r.table);
    spdlog::info("wrote {}", job.markdown_path);
  }
  return r;
}

}  // namespace roctomap::pipeline
