#pragma once
// How many threads the next unit of a long run (a scan, a training step)
// should use, from the times of the units already run. On a computer that
// also runs other work (a robot's drivers and planner), a parallel loop
// waits at every barrier for a thread the scheduler has put aside, and two
// threads can be much slower than one; the governor measures that instead of
// guessing it. It tries each candidate count (all threads, then halving down
// to one; it starts on one, where a wrong start costs least), keeps a running
// mean of the time per unit for each, runs the
// fastest, and probes the others again from time to time: after an interval
// that doubles each time a probe confirms the choice, or at once when the
// chosen count becomes clearly slower or faster than when it was chosen. A
// probe measures its count anew (its old mean may be from another load).
// Short units are measured in windows of at least min_window_s; the
// intervals and probes below count windows (a long unit is a window alone).
// The first window is not measured: a run's first scan or step touches fresh
// memory and takes twice as long as the next.
//
// It only decides; the caller applies the count (omp_set_num_threads). Every
// parallel loop of the project gives the same bits for every thread count,
// so the choice changes the time of a run, never its results.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace roctomap::core {

struct ThreadGovernorConfig {
  int max_threads = 1;        // the largest count (what the user allowed)
  int probe_units = 2;        // units run at a probed count (one if its first is slower by `slowdown`)
  int first_interval = 16;    // units between probes, at first and after a switch
  int max_interval = 256;     // the interval doubles up to this on confirmation
  double smoothing = 0.3;     // weight of a new time in a count's running mean
  double slowdown = 1.3;      // probe at once when the chosen count's mean moves from its mean at choice by this factor
  // Units shorter than this are measured together: consecutive units at one
  // count form a window until they last min_window_s, and the window's time
  // per work is what the means take. A 1 ms training segment's time says
  // little (a time slice lost to another process is several of them);
  // windows of 30 ms do (a paper-preset scan is a window of its own).
  double min_window_s = 0.03;
};

class ThreadGovernor {
 public:
  explicit ThreadGovernor(const ThreadGovernorConfig& config);

  // The count to run the next unit with.
  int threads() const { return candidates_[current_]; }
  // The time of the unit just run with threads(), and its work (the time
  // compared is seconds per work, over a window of units; see min_window_s).
  void record(double seconds, double work = 1.0);

  const std::vector<int>& candidates() const { return candidates_; }
  // Running mean of the seconds per unit at `threads`, or a negative number
  // when no unit ran with that count yet.
  double mean_seconds(int threads) const;
  // Windows measured at each candidate (same order as candidates()); a
  // window is one unit when units last min_window_s or more.
  const std::vector<int64_t>& units() const { return units_; }

 private:
  size_t best() const;
  size_t next_probe() const;

  ThreadGovernorConfig config_;
  std::vector<int> candidates_;
  std::vector<double> mean_;
  std::vector<int64_t> units_;
  size_t current_ = 0;
  size_t chosen_ = 0;        // the count in use between probes
  double chosen_mean_ = -1;  // its mean when it was chosen
  int probe_left_ = 0;       // units left in the current probe (0: not probing)
  int since_probe_ = 0;
  int interval_;
  double window_s_ = 0, window_work_ = 0;  // the window being measured
  bool warming_up_ = true;                 // the first window is not measured
};

// A run of units under a governor: each Unit sets OpenMP's thread count
// for its scope and, at its end, records its time divided by its work (a
// scan: 1; a training step: its points or row-steps). Off (or one thread
// allowed): nothing is set or timed. The caller's count is restored when the
// GovernedThreads goes away.
class GovernedThreads {
 public:
  explicit GovernedThreads(bool adaptive);
  ~GovernedThreads();
  GovernedThreads(const GovernedThreads&) = delete;
  GovernedThreads& operator=(const GovernedThreads&) = delete;
  const ThreadGovernor* governor() const { return governor_.get(); }

  class Unit {
   public:
    Unit(GovernedThreads& run, double work = 1.0);
    ~Unit();
    Unit(const Unit&) = delete;
    Unit& operator=(const Unit&) = delete;

   private:
    ThreadGovernor* governor_;
    double work_;
    std::chrono::steady_clock::time_point t0_;
  };

 private:
  int caller_threads_;
  std::unique_ptr<ThreadGovernor> governor_;
};

// Whether long runs choose their thread count with a ThreadGovernor: yes
// unless the user fixed the count (--threads N, roctomap.set_threads(n)).
void set_adaptive_threads(bool on);
bool adaptive_threads();

}  // namespace roctomap::core
