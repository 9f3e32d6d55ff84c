#pragma once
// A tiny simulated parking lot for the tests that need mapping days: the
// small preset cut to a few days of a few coarse scans, no bird's-eye views.
#include <string>

#include "sim/simulate.hpp"

namespace roctomap::testing {

inline void simulate_tiny_lot(const std::string& dir, int days, int scans_per_day, int azimuth_steps) {
  sim::SimConfig cfg = sim::preset("small");
  cfg.days = days;
  cfg.scans_per_day = scans_per_day;
  cfg.sensor.azimuth_steps = azimuth_steps;
  cfg.bev_days = {};
  sim::simulate_dataset(cfg, dir);
}

}  // namespace roctomap::testing
