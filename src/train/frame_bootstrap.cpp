#include "train/frame_bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/classes.hpp"
#include "nn/rng.hpp"

namespace roctomap {
namespace {

// The central `level` of `v` (sorted here): the order statistics at
// (1 - level) / 2 and (1 + level) / 2, linearly interpolated.
ScoreInterval central(std::vector<double>& v, double level) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const double pos = q * static_cast<double>(v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
  };
  return {at((1 - level) / 2), at((1 + level) / 2)};
}

}  // namespace

FrameBootstrap bootstrap_by_frame(const std::vector<int64_t>& frame, const std::vector<int>& truth,
                                  const std::vector<int>& predicted, int num_classes, int resamples, double level,
                                  uint64_t seed) {
  if (frame.size() != truth.size() || truth.size() != predicted.size())
    throw std::invalid_argument("bootstrap_by_frame: " + std::to_string(frame.size()) + " frames, " +
                                std::to_string(truth.size()) + " labels and " + std::to_string(predicted.size()) +
                                " predictions");
  if (frame.empty()) throw std::invalid_argument("bootstrap_by_frame: no cluster");
  if (resamples < 1) throw std::invalid_argument("bootstrap_by_frame: resamples must be at least 1");
  if (!(level > 0 && level < 1)) throw std::invalid_argument("bootstrap_by_frame: level must be in (0, 1)");
  const size_t k = static_cast<size_t>(num_classes);
  // Each frame's confusion, [frame][truth * k + predicted].
  std::map<int64_t, size_t> index;
  std::vector<std::vector<int64_t>> per_frame;
  for (size_t i = 0; i < frame.size(); ++i) {
    if (truth[i] < 0 || truth[i] >= num_classes || predicted[i] < 0 || predicted[i] >= num_classes)
      throw std::invalid_argument("bootstrap_by_frame: cluster " + std::to_string(i) + " has a class out of range");
    auto [it, fresh] = index.emplace(frame[i], per_frame.size());
    if (fresh) per_frame.emplace_back(k * k, 0);
    ++per_frame[it->second][static_cast<size_t>(truth[i]) * k + static_cast<size_t>(predicted[i])];
  }
  const size_t frames = per_frame.size();
  FrameBootstrap b;
  b.resamples = resamples;
  b.level = level;
  std::vector<double> overall, mean;
  std::vector<std::vector<double>> recall(k);
  std::vector<int64_t> pooled(k * k);
  nn::Rng rng(seed);
  for (int r = 0; r < resamples; ++r) {
    std::fill(pooled.begin(), pooled.end(), 0);
    for (size_t f = 0; f < frames; ++f) {
      const std::vector<int64_t>& c = per_frame[rng.below(frames)];
      for (size_t j = 0; j < pooled.size(); ++j) pooled[j] += c[j];
    }
    int64_t correct = 0, total = 0;
    double recall_sum = 0;
    int present = 0;
    for (size_t t = 0; t < k; ++t) {
      int64_t row = 0;
      for (size_t p = 0; p < k; ++p) row += pooled[t * k + p];
      correct += pooled[t * k + t];
      total += row;
      if (row == 0) continue;
      const double rec = static_cast<double>(pooled[t * k + t]) / static_cast<double>(row);
      recall[t].push_back(rec);
      recall_sum += rec;
      ++present;
    }
    overall.push_back(static_cast<double>(correct) / static_cast<double>(total));
    mean.push_back(recall_sum / present);
  }
  b.overall_accuracy = central(overall, level);
  b.mean_accuracy = central(mean, level);
  for (size_t t = 0; t < k; ++t) b.recall.push_back(central(recall[t], level));
  return b;
}

nlohmann::json frame_bootstrap_json(const FrameBootstrap& b) {
  nlohmann::json recall = nlohmann::json::object();
  for (size_t c = 0; c < b.recall.size(); ++c) {
    const std::string name = c < class_names().size() ? class_names()[c] : "class " + std::to_string(c);
    recall[name] = {b.recall[c].low, b.recall[c].high};
  }
  return {{"resamples", b.resamples},
          {"level", b.level},
          {"overall_accuracy", {b.overall_accuracy.low, b.overall_accuracy.high}},
          {"mean_accuracy", {b.mean_accuracy.low, b.mean_accuracy.high}},
          {"recall", recall}};
}

}  // namespace roctomap
