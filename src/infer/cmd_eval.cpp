// roctomap eval: options into pipeline::EvalMapsJob (Sec. IV-C, Table I);
// `eval detector` is cmd_eval_detector.cpp.
#include <iostream>
#include <memory>

#include "infer/commands.hpp"
#include "pipeline/eval_maps_job.hpp"

namespace roctomap::cli {

void add_eval(CLI::App& app) {
  auto o = std::make_shared<pipeline::EvalMapsJob>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "Evaluate predicted maps against the ground truth (Sec. IV-C): overall accuracy, mean accuracy\n"
      "and mean IoU per day over the cells of PRED/days/SS/cells.ply (written by `roctomap infer`),\n"
      "printed as Table I. Classes absent from a day's ground truth are left out of its means;\n"
      "'do not care' cells and ground-truth cells the map lacks are excluded and counted.\n"
      "Or `roctomap eval detector` for the single-scan classifier.");
  eval->require_subcommand(0, 1);
  add_eval_detector(*eval);
  eval->add_option("--pred", o->pred_dir, "Output folder of `roctomap infer` (holds days/SS/cells.ply)");
  eval->add_option("--data", o->ground_truth.data_root,
                   "Dataset root (ROOT/sequences/SS): ground truth from ROOT/groundtruth/SS.ply when present,\n"
                   "else from the day's annotation.ply|pcd, else built from its labelled scans");
  eval->add_option("--gt", o->ground_truth.dir, "Folder of ground-truth maps SS.ply (from `roctomap groundtruth`), looked up before --data");
  eval->add_option("--days", o->days, "Days to score, e.g. 08-14 (default: every day in PRED/days)")->capture_default_str();
  eval->add_option("--name", o->name, "Method name in the table (default: the name of the --pred folder)");
  eval->add_option("--compare", o->compare,
                   "NAME=FILE: the --json of another method, shown in the same table (repeatable)");
  eval->add_option("--json", o->json_path, "Write the scores (per day, per class, cell counts, confusion) as JSON");
  eval->add_option("--markdown", o->markdown_path, "Write the table as Markdown");
  eval->add_option("--bev", o->bev_dir, "Write a bird's-eye view per day (prediction, ground truth, errors) to this folder");
  eval->add_option("--class-map", o->ground_truth.class_map, "YAML class map for building ground truth from scans");
  eval->add_option("--majority", o->ground_truth.build.majority, "Ground truth built from scans: majority fraction")
      ->capture_default_str();
  eval->add_option("--max-range", o->ground_truth.build.max_range, "Ground truth built from scans: max range (m)")
      ->capture_default_str();
  eval->callback([o, eval] {
    if (!eval->get_subcommands().empty()) return;  // `eval detector` ran
    std::cout << pipeline::run_eval_maps(*o).table << std::flush;
  });
}

}  // namespace roctomap::cli
