// roctomap groundtruth: the annotated map of one day.
#include <spdlog/spdlog.h>

#include "infer/commands.hpp"
#include "pipeline/ground_truth_job.hpp"

namespace roctomap::cli {
namespace {

struct GroundTruthOptions {
  std::string data, day, out, class_map, annotation;
  mapping::GroundTruthConfig config;
};

void run_groundtruth(const GroundTruthOptions& o) {
  const pipeline::GroundTruthSource source{"", o.data, o.class_map, o.config, {}};
  const mapping::GroundTruthMap map = pipeline::build_day_ground_truth(source, o.day, o.config.resolution, o.annotation).map;
  mapping::save_ground_truth(o.out, map);
  const auto n = map.cells_per_label();
  spdlog::info("{} cells of {} m: background {}, car {}, pedestrian {}, cyclist {}, do not care {}", map.cells().size(),
               o.config.resolution, n[0], n[1], n[2], n[3], n[4]);
  spdlog::info("wrote {} and {}.json", o.out, o.out);
}

}  // namespace

void add_groundtruth(CLI::App& app) {
  auto o = std::make_shared<GroundTruthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "groundtruth",
      "Build the annotated map of one day from its labelled scans: each cell (at the map's\n"
      "resolution) takes the majority class of its points over the day; cells where dynamic\n"
      "classes overlap or no class has a clear majority are 'do not care'. Written as a\n"
      "labelled point cloud of cell centres (.ply or .pcd) with a .json side file; that file\n"
      "can be corrected in an annotation tool and given back as the day's --annotation.");
  cmd->add_option("--data", o->data, "Dataset root in the SemanticKITTI layout (ROOT/sequences/SS)")->required();
  cmd->add_option("--day", o->day, "Sequence (day) name, e.g. 08")->required();
  cmd->add_option("--out", o->out, "Output file (.ply or .pcd)")->required();
  cmd->add_option("--resolution", o->config.resolution, "Cell size (m)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--majority", o->config.majority, "Fraction of a cell's labelled points the top class must exceed")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--max-range", o->config.max_range, "Ignore points farther from the sensor (m)")->capture_default_str();
  cmd->add_option("--class-map", o->class_map, "YAML class map (default: SemanticKITTI ids)");
  cmd->add_option("--annotation", o->annotation,
                  "Labelled map of the day in the world frame (.ply/.pcd, label = class id) to use instead of\n"
                  "per-scan labels (default: sequences/SS/annotation.ply or .pcd when present)");
  cmd->callback([o] { run_groundtruth(*o); });
}

}  // namespace roctomap::cli
