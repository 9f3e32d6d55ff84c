// roctomap: long-term semantic mapping with a 3D lidar (Recurrent-OctoMap).
#include <omp.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <exception>

#include "core/thread_governor.hpp"
#include "infer/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "roctomap: long-term semantic mapping with a single 3D lidar (Recurrent-OctoMap).\n"
      "Single-scan detection (PointNet with objectness pooling), an OctoMap whose cells\n"
      "fuse observations with a shared Nap-LSTM, and the engine that trains both.",
      "roctomap"};
  app.set_version_flag("--version", "roctomap 0.1.0");
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads,
                 "OpenMP threads, fixed (default: up to all cores, each scan of a mapping run on the count "
                 "measured fastest on this machine at the time)")->check(CLI::NonNegativeNumber);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Debug logging");
  app.parse_complete_callback([&] {
    if (threads > 0) {
      omp_set_num_threads(threads);
      roctomap::core::set_adaptive_threads(false);
    }
    spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
    spdlog::set_pattern("[%H:%M:%S] %^%l%$ %v");
  });
  roctomap::cli::add_train(app);
  roctomap::cli::add_simulate(app);
  roctomap::cli::add_groundtruth(app);
  roctomap::cli::add_infer(app);
  roctomap::cli::add_eval(app);
  roctomap::cli::add_export(app);
  roctomap::cli::add_experiment(app);
  roctomap::cli::add_odometry(app);
  roctomap::cli::add_view(app);
  roctomap::cli::add_import(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
