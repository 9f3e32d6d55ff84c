#include "train/class_sampler.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roctomap {
namespace {

void shuffle(std::vector<size_t>& v, nn::Rng& rng) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.below(i)]);
}

}  // namespace

std::vector<double> class_draw_probabilities(const std::vector<int64_t>& count, float balance) {
  std::vector<double> p(count.size(), 0.0);
  double total = 0;
  for (size_t c = 0; c < count.size(); ++c) {
    if (count[c] > 0) p[c] = std::pow(static_cast<double>(count[c]), 1.0 - balance);
    total += p[c];
  }
  if (total > 0)
    for (double& v : p) v /= total;
  return p;
}

std::vector<size_t> balanced_draws(const std::vector<int>& labels, int num_classes, float balance, size_t draws,
                                   nn::Rng& rng) {
  if (balance < 0 || balance > 1) throw std::invalid_argument("balanced_draws: balance must be in [0, 1]");
  std::vector<std::vector<size_t>> members(num_classes);
  for (size_t i = 0; i < labels.size(); ++i)
    if (labels[i] >= 0 && labels[i] < num_classes) members[labels[i]].push_back(i);
  std::vector<int64_t> count(num_classes);
  for (int c = 0; c < num_classes; ++c) count[c] = static_cast<int64_t>(members[c].size());
  const std::vector<double> p = class_draw_probabilities(count, balance);
  std::vector<size_t> out;
  if (std::all_of(count.begin(), count.end(), [](int64_t n) { return n == 0; })) return out;
  out.reserve(draws);
  std::vector<size_t> next(num_classes, 0);
  for (int c = 0; c < num_classes; ++c) shuffle(members[c], rng);
  for (size_t d = 0; d < draws; ++d) {
    // Class by inverse CDF; the last present class takes any rounding rest.
    const double u = rng.uniform();
    int c = -1;
    double acc = 0;
    for (int k = 0; k < num_classes; ++k) {
      if (count[k] == 0) continue;
      c = k;
      acc += p[k];
      if (u < acc) break;
    }
    if (next[c] == members[c].size()) {
      shuffle(members[c], rng);
      next[c] = 0;
    }
    out.push_back(members[c][next[c]++]);
  }
  return out;
}

}  // namespace roctomap
