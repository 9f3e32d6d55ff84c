// roctomap eval ...: scores of predicted maps against the ground truth (Sec.
// IV-C, Table I), and (eval detector) of the single-scan classifier.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "data/class_map.hpp"
#include "data/day_list.hpp"
#include "data/point_cloud_io.hpp"
#include "data/semantickitti.hpp"
#include "infer/commands.hpp"
#include "mapping/ground_truth.hpp"
#include "mapping/map_eval.hpp"
#include "mapping/map_export.hpp"
#include "core/atomic_file.hpp"
#include "core/image.hpp"

namespace roctomap::cli {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  std::string pred, data, gt, days = "all", json, markdown, name, class_map, bev;
  std::vector<std::string> compare;  // NAME=FILE
  mapping::GroundTruthConfig gt_config;
};

std::vector<std::string> subfolders(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// The day's ground truth, first found of: --gt DIR/SS.ply, the cache
// DATA/groundtruth/SS.ply (what `roctomap groundtruth` writes), the day's
// annotated map (sequences/SS/annotation.ply|pcd), its labelled scans.
mapping::GroundTruthMap day_ground_truth(const EvalOptions& o, const std::string& day, double resolution) {
  if (!o.gt.empty()) {
    const std::string path = (fs::path(o.gt) / (day + ".ply")).string();
    spdlog::info("day {}: ground truth {}", day, path);
    return mapping::load_ground_truth(path, resolution);
  }
  const std::string cached = (fs::path(o.data) / "groundtruth" / (day + ".ply")).string();
  if (fs::exists(cached)) {
    spdlog::info("day {}: ground truth {}", day, cached);
    return mapping::load_ground_truth(cached, resolution);
  }
  mapping::GroundTruthConfig config = o.gt_config;
  config.resolution = resolution;
  const data::ClassMap cm =
      o.class_map.empty() ? data::default_semantickitti_class_map() : data::load_class_map(o.class_map);
  const auto seq = data::SemanticKittiSequence::open(o.data, day, cm);
  const std::string annotation = mapping::find_annotation(seq.dir());
  if (!annotation.empty()) {
    spdlog::info("day {}: ground truth from the annotated map {}", day, annotation);
    return mapping::ground_truth_from_annotation(data::read_point_cloud(annotation), config);
  }
  spdlog::info("day {}: ground truth from {} labelled scans (cache it with `roctomap groundtruth --out {}`)", day,
               seq.size(), cached);
  return mapping::build_ground_truth(seq, config);
}

void write_text(const std::string& path, const std::string& text) {
  core::check_output_dir(path);
  core::AtomicWrite out(path);
  {
    std::ofstream f(out.temp());
    f << text;
    f.close();
    if (!f) throw std::runtime_error(path + ": write failed");
  }
  out.commit();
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

void run_eval(const EvalOptions& o) {
  if (o.pred.empty()) throw std::invalid_argument("eval: --pred is required (or use `roctomap eval detector`)");
  if (o.data.empty() && o.gt.empty()) throw std::invalid_argument("eval: --data or --gt is required");
  const fs::path days_dir = fs::path(o.pred) / "days";
  const std::vector<std::string> days = data::parse_day_list(o.days, subfolders(days_dir));
  const std::string name = o.name.empty() ? fs::path(o.pred).lexically_normal().filename().string() : o.name;

  std::vector<std::pair<std::string, mapping::DayEval>> results;
  for (const std::string& day : days) {
    double resolution = 0;
    const std::vector<mapping::CellView> pred = mapping::read_cells_ply((days_dir / day / "cells.ply").string(), &resolution);
    const mapping::GroundTruthMap gt = day_ground_truth(o, day, resolution);
    const mapping::DayEval d = mapping::evaluate_day(pred, gt);
    spdlog::info("day {}: {} cells scored; excluded: {} do not care, {} missing from the map; {} predicted cells "
                 "without ground truth",
                 day, d.cells.evaluated, d.cells.do_not_care, d.cells.missing, d.cells.unscored);
    if (!o.bev.empty()) {
      fs::create_directories(o.bev);
      const std::string png = (fs::path(o.bev) / ("day" + day + ".png")).string();
      write_png(mapping::render_prediction_vs_truth(pred, gt, {}, name + ", day " + day), png);
      spdlog::info("wrote {}", png);
    }
    results.emplace_back(day, d);
  }

  nlohmann::json j = mapping::evaluation_json(results);
  j["method"] = name;
  std::vector<std::pair<std::string, nlohmann::json>> methods{{name, j}};
  for (const std::string& c : o.compare) {
    const size_t eq = c.find('=');
    if (eq == std::string::npos || eq == 0) throw std::invalid_argument("eval: --compare wants NAME=FILE, got '" + c + "'");
    methods.emplace_back(c.substr(0, eq), read_json(c.substr(eq + 1)));
  }
  const std::string table = mapping::table_markdown(methods);
  std::cout << table << std::flush;
  if (!o.json.empty()) {
    write_text(o.json, j.dump(2) + "\n");
    spdlog::info("wrote {}", o.json);
  }
  if (!o.markdown.empty()) {
    write_text(o.markdown, table);
    spdlog::info("wrote {}", o.markdown);
  }
}

}  // namespace

void add_eval(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "Evaluate predicted maps against the ground truth (Sec. IV-C): overall accuracy, mean accuracy\n"
      "and mean IoU per day over the cells of PRED/days/SS/cells.ply (written by `roctomap infer`),\n"
      "printed as Table I. Classes absent from a day's ground truth are left out of its means;\n"
      "'do not care' cells and ground-truth cells the map lacks are excluded and counted.\n"
      "Or `roctomap eval detector` for the single-scan classifier.");
  eval->require_subcommand(0, 1);
  add_eval_detector(*eval);
  eval->add_option("--pred", o->pred, "Output folder of `roctomap infer` (holds days/SS/cells.ply)");
  eval->add_option("--data", o->data,
                   "Dataset root (ROOT/sequences/SS): ground truth from ROOT/groundtruth/SS.ply when present,\n"
                   "else from the day's annotation.ply|pcd, else built from its labelled scans");
  eval->add_option("--gt", o->gt, "Folder of ground-truth maps SS.ply (from `roctomap groundtruth`); overrides --data");
  eval->add_option("--days", o->days, "Days to score, e.g. 08-14 (default: every day in PRED/days)")->capture_default_str();
  eval->add_option("--name", o->name, "Method name in the table (default: the name of the --pred folder)");
  eval->add_option("--compare", o->compare,
                   "NAME=FILE: the --json of another method, shown in the same table (repeatable)");
  eval->add_option("--json", o->json, "Write the scores (per day, per class, cell counts, confusion) as JSON");
  eval->add_option("--markdown", o->markdown, "Write the table as Markdown");
  eval->add_option("--bev", o->bev, "Write a bird's-eye view per day (prediction, ground truth, errors) to this folder");
  eval->add_option("--class-map", o->class_map, "YAML class map for building ground truth from scans");
  eval->add_option("--majority", o->gt_config.majority, "Ground truth built from scans: majority fraction")
      ->capture_default_str();
  eval->add_option("--max-range", o->gt_config.max_range, "Ground truth built from scans: max range (m)")
      ->capture_default_str();
  eval->callback([o, eval] {
    if (!eval->get_subcommands().empty()) return;  // `eval detector` ran
    run_eval(*o);
  });
}

}  // namespace roctomap::cli
