// The thread governor: it runs the count that is fastest on the machine as it
// is, finds out when that changes, and spends few units on probing.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/thread_governor.hpp"

namespace roctomap::core {
namespace {

// Runs `units` units whose time at t threads is cost(unit, t); returns how
// many ran at each count of {max, ..., 1} (the candidates' order).
std::vector<int64_t> run(ThreadGovernor& g, int units, const std::function<double(int, int)>& cost,
                         int from = 0) {
  std::vector<int64_t> before = g.units();
  for (int u = from; u < from + units; ++u) g.record(cost(u, g.threads()));
  std::vector<int64_t> ran = g.units();
  for (size_t i = 0; i < ran.size(); ++i) ran[i] -= before[i];
  return ran;
}

TEST(ThreadGovernor, CandidatesHalveDownToOne) {
  EXPECT_EQ(ThreadGovernor({.max_threads = 1}).candidates(), std::vector<int>({1}));
  EXPECT_EQ(ThreadGovernor({.max_threads = 2}).candidates(), std::vector<int>({2, 1}));
  EXPECT_EQ(ThreadGovernor({.max_threads = 6}).candidates(), std::vector<int>({6, 3, 1}));
  EXPECT_EQ(ThreadGovernor({.max_threads = 8}).candidates(), std::vector<int>({8, 4, 2, 1}));
  EXPECT_THROW(ThreadGovernor({.max_threads = 0}), std::invalid_argument);
  EXPECT_THROW(ThreadGovernor({.max_threads = 2, .probe_units = 0}), std::invalid_argument);
}

TEST(ThreadGovernor, OneThreadOnlyNeverProbes) {
  ThreadGovernor g({.max_threads = 1});
  for (int u = 0; u < 100; ++u) {
    EXPECT_EQ(g.threads(), 1);
    g.record(0.05);
  }
}

// Idle machine: two threads take 70 ms, one 110 ms (the paper preset's scan).
TEST(ThreadGovernor, IdleMachineRunsAllThreadsAndProbesRarely) {
  ThreadGovernor g({.max_threads = 2});
  const auto ran = run(g, 1000, [](int, int t) { return t == 2 ? 0.070 : 0.110; });
  EXPECT_GE(ran[0], 970);  // probes of one thread: under 3 % of the units
  EXPECT_GE(ran[1], 2);    // but one thread was measured
  EXPECT_NEAR(g.mean_seconds(2), 0.070, 1e-9);
  EXPECT_NEAR(g.mean_seconds(1), 0.110, 1e-9);
}

// One core busy with another process: two threads 160 ms, one 103 ms.
TEST(ThreadGovernor, LoadedMachineRunsOneThread) {
  ThreadGovernor g({.max_threads = 2});
  const auto ran = run(g, 1000, [](int, int t) { return t == 2 ? 0.160 : 0.103; });
  EXPECT_GE(ran[1], 970);
  // The average time per unit stays within 2 % of always running one thread.
  double total = 0;
  ThreadGovernor h({.max_threads = 2});
  for (int u = 0; u < 1000; ++u) {
    const double s = h.threads() == 2 ? 0.160 : 0.103;
    total += s;
    h.record(s);
  }
  EXPECT_LT(total / 1000, 1.02 * 0.103);
}

// The run's first window (fresh memory, twice as slow) is not measured: it
// would make one thread look slow and the first probe's two threads fast.
TEST(ThreadGovernor, TheFirstWindowIsNotMeasured) {
  ThreadGovernor g({.max_threads = 2});
  EXPECT_EQ(g.threads(), 1) << "the run starts on one thread";
  g.record(0.150);
  EXPECT_LT(g.mean_seconds(1), 0);
  g.record(0.070);
  EXPECT_NEAR(g.mean_seconds(1), 0.070, 1e-12);
  // Loaded (two threads 150 ms, one 70 ms, the first scan 167 ms): the first
  // probe of two threads ends after one scan.
  ThreadGovernor h({.max_threads = 2});
  h.record(0.167);
  h.record(0.070);
  h.record(0.070);
  ASSERT_EQ(h.threads(), 2);
  h.record(0.150);
  EXPECT_EQ(h.threads(), 1);
}

// Under steady load a probe of two threads is clearly slower after its first
// unit and ends there: the run starts on one thread, probes two after two
// units, then every 16, 32, ..., 256 units, one unit each, so 1000 units cost
// within 0.5 % of one thread fixed.
TEST(ThreadGovernor, AClearlySlowerProbeEndsAfterOneUnit) {
  ThreadGovernor g({.max_threads = 2});
  double total = 0;
  const auto ran = run(g, 1000, [&total](int, int t) {
    const double s = t == 2 ? 0.160 : 0.103;
    total += s;
    return s;
  });
  EXPECT_EQ(ran[0], 7);  // seven one-unit probes
  EXPECT_LT(total / 1000, 1.005 * 0.103);
  // A probe that is slower by less than the factor runs both its units.
  ThreadGovernor h({.max_threads = 2});
  const auto close = run(h, 1000, [](int, int t) { return t == 2 ? 0.110 : 0.103; });
  EXPECT_EQ(close[0], 2 * 7);
}

// The load comes and goes: the governor follows within a few tens of units.
TEST(ThreadGovernor, FollowsALoadThatComesAndGoes) {
  ThreadGovernor g({.max_threads = 2});
  auto idle = [](int, int t) { return t == 2 ? 0.070 : 0.110; };
  auto loaded = [](int, int t) { return t == 2 ? 0.160 : 0.103; };
  run(g, 500, idle);
  EXPECT_EQ(g.threads(), 2);
  // The load starts: the chosen count's time jumps, which triggers a probe at once.
  auto ran = run(g, 40, loaded);
  EXPECT_EQ(g.threads(), 1);
  EXPECT_GE(ran[1], 30);
  ran = run(g, 500, loaded);
  EXPECT_GE(ran[1], 480);
  // The load ends: one thread gets faster (not slower), so only the periodic
  // probes find it; they come at most max_interval units apart.
  ran = run(g, 600, idle);
  EXPECT_EQ(g.threads(), 2);
  EXPECT_GE(ran[0], 600 - 256 - 2 * 8 - 16);
}

// Noisy times (scan sizes differ): the choice holds when one count is 20 %
// faster, and the running means stay close to the true means.
TEST(ThreadGovernor, NoisyTimesKeepTheFasterCount) {
  ThreadGovernor g({.max_threads = 2});
  uint64_t state = 12345;
  auto noise = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return 0.8 + 0.4 * static_cast<double>(state >> 11) / static_cast<double>(1ull << 53);  // [0.8, 1.2)
  };
  const auto ran = run(g, 2000, [&](int, int t) { return (t == 2 ? 0.080 : 0.100) * noise(); });
  EXPECT_GE(ran[0], 1800);
}

// Short units of unequal work (training segments of 1-50 rows, about 1 ms
// each, with a fixed cost per unit) whose times vary by +-30 %, and under
// load two threads lose a time slice in one unit of ten: measured per unit,
// their times per work say little; in 30 ms windows the governor keeps one
// thread under load and two when idle for nearly every unit.
TEST(ThreadGovernor, ShortNoisyUnitsAreMeasuredInWindows) {
  uint64_t state = 777;
  auto uniform = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / static_cast<double>(1ull << 53);
  };
  auto run_units = [&](ThreadGovernor& g, int units, bool loaded, int64_t* at_two) {
    double total = 0;
    for (int u = 0; u < units; ++u) {
      const double work = 1 + std::floor(50 * uniform());     // rows in the segment
      const double per = loaded ? (g.threads() == 2 ? 3.4e-5 : 2.0e-5) : (g.threads() == 2 ? 1.2e-5 : 2.0e-5);
      double s = (2e-4 + per * work) * (0.7 + 0.6 * uniform());  // a fixed cost per unit (the optimizer step)
      if (loaded && g.threads() == 2 && uniform() < 0.1) s += 4e-3;  // a time slice lost
      if (g.threads() == 2) ++*at_two;
      total += s;
      g.record(s, work);
    }
    return total;
  };
  ThreadGovernor loaded({.max_threads = 2});
  int64_t two = 0;
  run_units(loaded, 20000, true, &two);
  EXPECT_LT(two, 20000 / 50) << "under load: two threads for under 2 % of the units";
  ThreadGovernor idle({.max_threads = 2});
  two = 0;
  run_units(idle, 20000, false, &two);
  EXPECT_GT(two, 20000 - 20000 / 50) << "idle: two threads for over 98 % of the units";
  // Measured per unit (no window), the same loaded units probe far more often.
  ThreadGovernor unwindowed({.max_threads = 2, .min_window_s = 0});
  int64_t two_unwindowed = 0;
  run_units(unwindowed, 20000, true, &two_unwindowed);
  EXPECT_GT(two_unwindowed, 2 * (20000 / 50));
}

}  // namespace
}  // namespace roctomap::core
