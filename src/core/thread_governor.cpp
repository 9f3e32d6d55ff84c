#include "core/thread_governor.hpp"

#include <omp.h>

#include <algorithm>
#include <stdexcept>

namespace roctomap::core {

ThreadGovernor::ThreadGovernor(const ThreadGovernorConfig& config) : config_(config) {
  if (config.max_threads < 1) throw std::invalid_argument("ThreadGovernor: max_threads must be at least 1");
  if (config.probe_units < 1 || config.first_interval < 1 || config.max_interval < config.first_interval ||
      !(config.min_window_s >= 0))
    throw std::invalid_argument(
        "ThreadGovernor: probe_units, first_interval >= 1, max_interval >= first_interval, min_window_s >= 0");
  for (int t = config.max_threads; t >= 1; t /= 2) candidates_.push_back(t);
  if (candidates_.back() != 1) candidates_.push_back(1);
  mean_.assign(candidates_.size(), -1.0);
  units_.assign(candidates_.size(), 0);
  // The run starts on one thread: a wrong start costs less there (an idle
  // machine loses T1 - T2 on the first windows; a loaded one would lose
  // T2 - T1, two to three times T1) and the first probe tries all threads.
  current_ = chosen_ = candidates_.size() - 1;
  interval_ = config.probe_units;  // the first probe comes as soon as the first count has a mean
}

double ThreadGovernor::mean_seconds(int threads) const {
  for (size_t i = 0; i < candidates_.size(); ++i)
    if (candidates_[i] == threads) return mean_[i];
  return -1.0;
}

size_t ThreadGovernor::best() const {
  size_t b = chosen_;
  for (size_t i = 0; i < candidates_.size(); ++i)
    if (mean_[i] >= 0 && (mean_[b] < 0 || mean_[i] < mean_[b])) b = i;
  return b;
}

// The candidate to probe: one never run, else the one run least.
size_t ThreadGovernor::next_probe() const {
  size_t p = chosen_ == 0 ? 1 : 0;
  for (size_t i = 0; i < candidates_.size(); ++i) {
    if (i == chosen_) continue;
    if (mean_[i] < 0) return i;
    if (units_[i] < units_[p]) p = i;
  }
  return p;
}

void ThreadGovernor::record(double unit_seconds, double work) {
  window_s_ += unit_seconds;
  window_work_ += work;
  if (window_s_ < config_.min_window_s) return;
  if (warming_up_) {  // the run's first window touches fresh memory: not a time to compare
    warming_up_ = false;
    window_s_ = window_work_ = 0;
    return;
  }
  const double seconds = window_s_ / std::max(window_work_, 1e-12);
  window_s_ = window_work_ = 0;
  const size_t i = current_;
  mean_[i] = mean_[i] < 0 ? seconds : (1 - config_.smoothing) * mean_[i] + config_.smoothing * seconds;
  ++units_[i];
  if (candidates_.size() == 1) return;

  if (probe_left_ > 0) {
    // A probe that is clearly slower than the chosen count ends after its
    // first unit: under load a second slow unit only costs time.
    const bool clearly_slower = mean_[chosen_] >= 0 && seconds > config_.slowdown * mean_[chosen_];
    if (--probe_left_ > 0 && !clearly_slower) return;
    probe_left_ = 0;
    const size_t b = best();
    const bool confirmed = b == chosen_;
    interval_ = confirmed ? std::min(std::max(2 * interval_, config_.first_interval), config_.max_interval)
                          : config_.first_interval;
    chosen_ = current_ = b;
    chosen_mean_ = mean_[b];
    since_probe_ = 0;
    return;
  }
  if (chosen_mean_ < 0) chosen_mean_ = mean_[i];
  ++since_probe_;
  // A change of the chosen count's time either way means the machine changed.
  const bool changed = since_probe_ >= config_.probe_units &&
                       (mean_[i] > config_.slowdown * chosen_mean_ || mean_[i] * config_.slowdown < chosen_mean_);
  if (since_probe_ >= interval_ || changed) {
    if (changed) interval_ = config_.first_interval;
    current_ = next_probe();
    probe_left_ = config_.probe_units;
    mean_[current_] = -1;  // a probe measures anew: the count's old mean may be from another load
  }
}

GovernedThreads::GovernedThreads(bool adaptive) : caller_threads_(omp_get_max_threads()) {
  if (adaptive && caller_threads_ > 1) governor_ = std::make_unique<ThreadGovernor>(ThreadGovernorConfig{.max_threads = caller_threads_});
}

GovernedThreads::~GovernedThreads() {
  if (governor_) omp_set_num_threads(caller_threads_);
}

GovernedThreads::Unit::Unit(GovernedThreads& run, double work) : governor_(run.governor_.get()), work_(work) {
  if (!governor_) return;
  omp_set_num_threads(governor_->threads());
  t0_ = std::chrono::steady_clock::now();
}

GovernedThreads::Unit::~Unit() {
  if (!governor_) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  governor_->record(s, work_);
}

namespace {
bool g_adaptive = true;
}

void set_adaptive_threads(bool on) { g_adaptive = on; }
bool adaptive_threads() { return g_adaptive; }

}  // namespace roctomap::core
