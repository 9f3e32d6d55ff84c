// Placeholder registration until the command lands; it adds nothing.
#include "infer/commands.hpp"

namespace roctomap::cli {

void add_train_fusion(CLI::App& train) { (void)train; }

}  // namespace roctomap::cli
