#pragma once
// The maximum napping time duration of the Nap-LSTM (Sec. III-D): how long a
// cell that is not observed keeps its state. Written as frames ("100f"),
// seconds ("30s"), minutes ("5m"), hours ("2h"), days ("1d") or "inf".
//
// The rule, for a cell observed now (frame f, time t) whose last observation
// was at frame f0, time t0:
//   frames:  it napped through f - f0 - 1 frames; the state is kept when that
//            is <= MNTD (Fig. 2: t1's state reaches t4 when MNTD >= 2);
//   time:    it napped for t - t0 seconds; kept when that is <= MNTD;
//   inf:     always kept.
// Otherwise the state is reset to zeros before the observation is fused.
// Frames are counted over the whole run (all days in order); times are the
// scans' timestamps plus each day's start offset (see semantic_map.hpp).
#include <cstdint>
#include <string>

namespace roctomap::mapping {

struct Mntd {
  enum class Unit { kFrames, kSeconds, kInfinite };
  Unit unit = Unit::kInfinite;
  double value = 0;  // frames or seconds

  // std::invalid_argument with the text for anything else (negative, NaN,
  // unknown unit, empty).
  static Mntd parse(const std::string& text);
  static Mntd frames(int64_t n) { return {Unit::kFrames, static_cast<double>(n)}; }
  static Mntd seconds(double s) { return {Unit::kSeconds, s}; }
  static Mntd infinite() { return {}; }
  std::string str() const;  // "100f", "30s", "1d", "inf" (round trip with parse)

  // Whether a cell last observed at (f0, t0) keeps its state when observed at (f, t).
  bool keeps(int64_t f0, double t0, int64_t f, double t) const;
};

}  // namespace roctomap::mapping
