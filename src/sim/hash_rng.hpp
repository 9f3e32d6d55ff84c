#pragma once
// Counter-based random numbers: a value is a pure function of a key and a
// counter, so a ray's noise does not depend on which thread casts it or in
// which order (splitmix64 finaliser).
#include <cmath>
#include <cstdint>

namespace roctomap::sim {

inline uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A key for a tuple of integers (seed, day, scan, ...).
inline uint64_t hash_key(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0) {
  return mix64(mix64(mix64(mix64(a) ^ b) ^ c) ^ d);
}

// Uniform in [0, 1) with 24 random bits.
inline float hash_uniform(uint64_t key, uint64_t counter) {
  return static_cast<float>(mix64(key ^ mix64(counter)) >> 40) * (1.0f / 16777216.0f);
}

// Standard normal (Box-Muller) from two hashed uniforms.
inline float hash_normal(uint64_t key, uint64_t counter) {
  const uint64_t h1 = mix64(key ^ mix64(2 * counter + 0x5151)), h2 = mix64(key ^ mix64(2 * counter + 0x5152));
  const double u1 = (static_cast<double>(h1 >> 11) + 1.0) * (1.0 / 9007199254740993.0);
  const double u2 = static_cast<double>(h2 >> 11) * (1.0 / 9007199254740992.0);
  return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2));
}

}  // namespace roctomap::sim
