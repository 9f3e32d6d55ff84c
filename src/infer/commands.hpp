#pragma once
// Subcommands of the roctomap tool. Each registers its options on the app and
// runs a library function; nothing here computes.
#include <CLI/CLI.hpp>

namespace roctomap::cli {

void add_train(CLI::App& app);
void add_simulate(CLI::App& app);
void add_groundtruth(CLI::App& app);

}  // namespace roctomap::cli
