// Placeholder registration until the command lands; it adds nothing.
#include "infer/commands.hpp"

namespace roctomap::cli {

void add_eval_detector(CLI::App& eval) { (void)eval; }

}  // namespace roctomap::cli
