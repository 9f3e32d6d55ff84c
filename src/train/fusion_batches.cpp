#include "train/fusion_batches.hpp"

#include <algorithm>
#include <numeric>

#include "nn/rng.hpp"

namespace roctomap {

int64_t FusionBatch::rows_at(int64_t t) const {
  // remaining is non-increasing: the rows with remaining > t come first.
  return std::partition_point(remaining.begin(), remaining.end(), [t](int64_t r) { return r > t; }) -
         remaining.begin();
}

std::vector<FusionBatch> plan_fusion_batches(const ObservationSet& set, const FusionBatchPlan& plan, int epoch) {
  nn::Rng rng(plan.seed * 1000003ull + static_cast<uint64_t>(epoch));
  std::vector<size_t> order(set.size());
  std::iota(order.begin(), order.end(), size_t{0});
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  std::vector<int64_t> start_of(set.size(), 0);
  if (plan.random_start)
    for (size_t s : order) start_of[s] = static_cast<int64_t>(rng.below(static_cast<uint64_t>(set.length(s))));
  auto remaining = [&](size_t s) { return set.length(s) - start_of[s]; };

  // Length buckets: sort each pool of the shuffled order by remaining length.
  const size_t batch = static_cast<size_t>(std::max(1, plan.batch));
  if (plan.pool > 0) {
    const size_t pool = batch * static_cast<size_t>(plan.pool);
    for (size_t first = 0; first < order.size(); first += pool) {
      const auto lo = order.begin() + static_cast<std::ptrdiff_t>(first);
      const auto hi = order.begin() + static_cast<std::ptrdiff_t>(std::min(order.size(), first + pool));
      std::stable_sort(lo, hi, [&](size_t a, size_t b) { return remaining(a) > remaining(b); });
    }
  }
  std::vector<FusionBatch> batches;
  for (size_t first = 0; first < order.size(); first += batch) {
    FusionBatch b;
    const size_t last = std::min(order.size(), first + batch);
    b.seqs.assign(order.begin() + static_cast<std::ptrdiff_t>(first), order.begin() + static_cast<std::ptrdiff_t>(last));
    // Rows longest first within the batch (a no-op for sorted pools).
    std::stable_sort(b.seqs.begin(), b.seqs.end(), [&](size_t a, size_t c) { return remaining(a) > remaining(c); });
    for (size_t s : b.seqs) {
      b.starts.push_back(start_of[s]);
      b.remaining.push_back(remaining(s));
    }
    batches.push_back(std::move(b));
  }
  // Sorted pools give batches in order of length: shuffle them.
  if (plan.pool > 0)
    for (size_t i = batches.size(); i > 1; --i) std::swap(batches[i - 1], batches[rng.below(i)]);
  return batches;
}

}  // namespace roctomap
