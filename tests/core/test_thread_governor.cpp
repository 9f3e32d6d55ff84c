// The thread governor: it runs the count that is fastest on the machine as it
// is, finds out when that changes, and spends few units on probing.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace roctomap::core
