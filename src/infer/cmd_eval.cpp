// roctomap eval ...: scores of predicted maps against the ground truth, and
// (eval detector) of the single-scan classifier.
#include "infer/commands.hpp"

namespace roctomap::cli {

void add_eval(CLI::App& app) {
  CLI::App* eval = app.add_subcommand("eval", "Evaluate predicted maps against the ground truth, or the detector");
  eval->require_subcommand(0, 1);
  add_eval_detector(*eval);
}

}  // namespace roctomap::cli
