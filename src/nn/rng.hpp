#pragma once
// Seeded random numbers: the same seed gives the same stream on every machine
// (std::mt19937_64 is specified bit for bit; the distributions are ours, since
// the standard's are not).
#include <cmath>
#include <cstdint>
#include <random>

namespace roctomap::nn {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : gen_(seed) {}
  uint64_t next() { return gen_(); }
  // Uniform in [0, 1) with 24 random bits.
  float uniform() { return static_cast<float>(gen_() >> 40) * (1.0f / 16777216.0f); }
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Box-Muller).
  float normal() {
    const double u1 = (static_cast<double>(gen_() >> 11) + 1.0) * (1.0 / 9007199254740993.0);
    const double u2 = static_cast<double>(gen_() >> 11) * (1.0 / 9007199254740992.0);
    return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2));
  }
  // Uniform integer in [0, n).
  uint64_t below(uint64_t n) { return n == 0 ? 0 : gen_() % n; }
  std::mt19937_64& engine() { return gen_; }

 private:
  std::mt19937_64 gen_;
};

}  // namespace roctomap::nn
