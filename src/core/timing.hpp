#pragma once
// Wall-clock timing of a step, for the per-stage times of a scan.
#include <chrono>

namespace roctomap::core {

using Clock = std::chrono::steady_clock;

// Milliseconds from t0 to now.
inline double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace roctomap::core
