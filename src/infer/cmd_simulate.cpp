// roctomap simulate ...: the simulated long-term parking-lot dataset.
#include <spdlog/spdlog.h>

#include <memory>
#include <sstream>

#include "infer/commands.hpp"
#include "sim/simulate.hpp"

namespace roctomap::cli {
namespace {

struct SimulateOptions {
  std::string preset = "small";
  std::string out;
  std::string bev_days = "1";
  int days = 14;
  uint64_t seed = 1;
  int scans_per_day = 0, azimuth_steps = 0, turn_stride = 0, bev_scans = 30;
  float range_noise = 0.02f, dropout = 0.05f;
  bool force = false;
  CLI::Option *scans_opt = nullptr, *azimuth_opt = nullptr, *stride_opt = nullptr, *noise_opt = nullptr,
              *dropout_opt = nullptr;
};

// "all", or a comma-separated list of days.
std::vector<int> parse_days(const std::string& text, int days) {
  std::vector<int> out;
  if (text == "all") {
    for (int d = 1; d <= days; ++d) out.push_back(d);
    return out;
  }
  if (text.empty() || text == "none") return out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      out.push_back(std::stoi(item));
    } catch (const std::exception&) {
      throw CLI::ValidationError("--bev-days", "expected 'all', 'none' or a list such as 1,8 (got '" + text + "')");
    }
  }
  return out;
}

void run_simulate(const SimulateOptions& o) {
  sim::SimConfig cfg = sim::preset(o.preset);
  cfg.days = o.days;
  cfg.seed = o.seed;
  if (o.scans_opt->count()) cfg.scans_per_day = o.scans_per_day;
  if (o.azimuth_opt->count()) cfg.sensor.azimuth_steps = o.azimuth_steps;
  if (o.stride_opt->count()) cfg.turn_stride = o.turn_stride;
  if (o.noise_opt->count()) cfg.sensor.range_sigma = o.range_noise;
  if (o.dropout_opt->count()) cfg.sensor.dropout = o.dropout;
  cfg.bev_days = parse_days(o.bev_days, o.days);
  cfg.bev_scans = o.bev_scans;
  cfg.force = o.force;

  spdlog::info("simulating {} days of the parking lot (preset {}, seed {}): {} scans per day, {} azimuth steps",
               cfg.days, cfg.preset, cfg.seed, cfg.scans_per_day, cfg.sensor.azimuth_steps);
  const sim::SimSummary s = sim::simulate_dataset(cfg, o.out, [](const sim::DayStats& d) {
    spdlog::info("day {:2d}: {} scans, {:.0f} points per scan, {:.1f} s", d.day, d.scans, d.mean_points, d.seconds);
  });
  spdlog::info("{} scans, {:.0f} points per scan; car {}, pedestrian {}, cyclist {}, background {} points; {:.1f} s",
               s.scans, s.mean_points_per_scan, s.points_per_class[kCar], s.points_per_class[kPedestrian],
               s.points_per_class[kCyclist], s.points_per_class[kBackground], s.wall_seconds);
  spdlog::info("wrote {}/sequences/01..{:02d}, summary.json", o.out, cfg.days);
}

}  // namespace

void add_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate the long-term parking-lot dataset: an HDL-32E on a robot driving a loop through a\n"
      "parking lot once a day, with parked cars that change from day to day, moving cars, pedestrians\n"
      "and cyclists; written as SemanticKITTI sequences (one per day, one world frame)");
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--preset", o->preset, "small (quick: 80 scans per day, 512 azimuth steps) or paper (400, 2170)")
      ->capture_default_str()
      ->check(CLI::IsMember({"small", "paper"}));
  cmd->add_option("--days", o->days, "Days (sequences 01..)")->capture_default_str()->check(CLI::Range(1, 99));
  cmd->add_option("--seed", o->seed, "Random seed (the dataset is a function of it)")->capture_default_str();
  o->scans_opt = cmd->add_option("--scans-per-day", o->scans_per_day, "Scans written per day (default: the preset's)")
                     ->check(CLI::PositiveNumber);
  o->azimuth_opt = cmd->add_option("--azimuth-steps", o->azimuth_steps, "Lidar firings per turn (default: the preset's)")
                       ->check(CLI::Range(8, 100000));
  o->stride_opt = cmd->add_option("--turn-stride", o->turn_stride,
                                  "Sensor turns (0.1 s) between written scans; 0: spread over the day's loop")
                      ->check(CLI::NonNegativeNumber);
  o->noise_opt = cmd->add_option("--range-noise", o->range_noise, "Range noise sigma, m (default 0.02)")
                     ->check(CLI::NonNegativeNumber);
  o->dropout_opt = cmd->add_option("--dropout", o->dropout, "Probability of a lost return (default 0.05)")
                       ->check(CLI::Range(0.0f, 0.99f));
  cmd->add_option("--bev-days", o->bev_days, "Days drawn as bev_dayNN.png: 'all', 'none' or a list like 1,8")
      ->capture_default_str();
  cmd->add_option("--bev-scans", o->bev_scans, "Scans per bird's-eye view at most")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--force", o->force, "Replace a dataset already in the output folder");
  cmd->callback([o] { run_simulate(*o); });
}

}  // namespace roctomap::cli
