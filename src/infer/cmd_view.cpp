// roctomap view: options into pipeline::ViewJob (the 3D map page).
#include <spdlog/spdlog.h>

#include <memory>

#include "infer/commands.hpp"
#include "pipeline/view_job.hpp"

namespace roctomap::cli {

void add_view(CLI::App& app) {
  auto o = std::make_shared<pipeline::ViewJob>();
  CLI::App* cmd = app.add_subcommand(
      "view",
      "Write one self-contained HTML page that draws a semantic map in 3D (three.js, embedded; opens\n"
      "from disk, no server, no network): a saved map (MAP.h5, its occupied cells) or the output folder\n"
      "of `roctomap infer` (each day's predicted map, with a slider over the days). Colour by class or\n"
      "by one class's probability, a toggle per class, the robot's path (--data), and a click on a cell\n"
      "shows its label, probabilities, occupancy, observation count and last time seen");
  cmd->add_option("input", o->input, "MAP.h5 or the output folder of `roctomap infer`")->required();
  cmd->add_option("--out", o->out, "The HTML page to write")->required();
  cmd->add_option("--data", o->data_root, "Dataset root (ROOT/sequences/SS/poses.txt): draw the robot's path of each day")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--days", o->days,
                  "Days to show, e.g. 08-14 (default: every day in the folder; for MAP.h5 the days whose\n"
                  "path is drawn, default those in the progress.json beside it)");
  cmd->add_option("--title", o->title, "Page title (default: from the input's name)");
  cmd->add_flag("--all-cells", o->all_cells, "MAP.h5: also the cells that are no longer occupied");
  cmd->callback([o] {
    try {
      const pipeline::ViewSummary s = pipeline::run_view(*o);
      spdlog::info("{}: {} day(s), {} cells, {} path points, {:.1f} MB", o->out, s.days, s.cells, s.path_points,
                   s.bytes / 1e6);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError(e.what());
    }
  });
}

}  // namespace roctomap::cli
