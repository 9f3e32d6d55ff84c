#pragma once
// Class-balanced sampling of training clusters. A real set is dominated by
// background (KITTI: 559 background, 58 car, 18 pedestrian, 6 cyclist
// clusters in 30 frames); weighting the loss by inverse frequency puts a
// weight of about 27 on each cyclist and makes the gradient swing from batch
// to batch. Instead the batches are drawn so that each class appears with
//   p(c) ∝ n_c^(1 - balance)
// (balance 0: the natural mix, 1: every class equally often), each class's
// clusters in a reshuffled cycle so that none is drawn twice before all of
// its class have been drawn once. Augmentation makes the repeats differ.
#include <cstdint>
#include <vector>

#include "nn/rng.hpp"

namespace roctomap {

// `draws` indices into `labels` (labels in [0, num_classes); negative ones are
// never drawn). Deterministic for the state of `rng`.
std::vector<size_t> balanced_draws(const std::vector<int>& labels, int num_classes, float balance, size_t draws,
                                   nn::Rng& rng);

// p(c) of balanced_draws for the class counts `count` (0 where a class is absent).
std::vector<double> class_draw_probabilities(const std::vector<int64_t>& count, float balance);

}  // namespace roctomap
