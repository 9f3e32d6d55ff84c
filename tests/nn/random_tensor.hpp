#pragma once
// Seeded random tensors for the engine's tests.
#include "nn/rng.hpp"
#include "nn/tensor.hpp"

namespace roctomap::nn::testing {

// Entries ~ N(0, sd^2), drawn in order from `rng`.
inline Tensor randn(const Shape& s, Rng& rng, float sd = 1.0f) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = sd * rng.normal();
  return t;
}

}  // namespace roctomap::nn::testing
