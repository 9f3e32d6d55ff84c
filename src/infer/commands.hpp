#pragma once
// Subcommands of the roctomap tool. Each registers its options on the app and
// runs a library function; nothing here computes.
#include <CLI/CLI.hpp>

namespace roctomap::cli {

void add_train(CLI::App& app);            // cmd_train.cpp: train detector, train fusion
void add_train_fusion(CLI::App& train);   // cmd_train_fusion.cpp
void add_simulate(CLI::App& app);
void add_groundtruth(CLI::App& app);
void add_eval(CLI::App& app);             // cmd_eval.cpp: eval (maps), eval detector
void add_eval_detector(CLI::App& eval);   // cmd_eval_detector.cpp
void add_infer(CLI::App& app);            // cmd_infer.cpp
void add_export(CLI::App& app);           // cmd_export.cpp
void add_experiment(CLI::App& app);       // cmd_experiment.cpp
void add_odometry(CLI::App& app);         // cmd_odometry.cpp
void add_view(CLI::App& app);             // cmd_view.cpp
void add_import(CLI::App& app);           // cmd_import.cpp: import kitti-raw, bag, folder

}  // namespace roctomap::cli
