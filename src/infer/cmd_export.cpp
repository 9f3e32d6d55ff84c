// Placeholder registration until the command lands; it adds nothing.
#include "infer/commands.hpp"

namespace roctomap::cli {

void add_export(CLI::App& app) { (void)app; }

}  // namespace roctomap::cli
