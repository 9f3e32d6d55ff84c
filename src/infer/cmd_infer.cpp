// Placeholder registration until the command lands; it adds nothing.
#include "infer/commands.hpp"

namespace roctomap::cli {

void add_infer(CLI::App& app) { (void)app; }

}  // namespace roctomap::cli
