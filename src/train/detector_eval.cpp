#include "train/detector_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "data/semantickitti.hpp"
#include "train/kitti_raw_samples.hpp"
#include "core/classes.hpp"

namespace roctomap {
namespace {

int64_t row_sum(const ClusterEval& ev, int truth) {
  int64_t s = 0;
  for (int64_t v : ev.confusion[truth]) s += v;
  return s;
}

int64_t column_sum(const ClusterEval& ev, int predicted) {
  int64_t s = 0;
  for (const auto& row : ev.confusion) s += row[predicted];
  return s;
}

double fraction(int64_t a, int64_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0; }

}  // namespace

void finish_cluster_eval(ClusterEval& ev, double nll_sum, int64_t counted) {
  int64_t correct = 0, present = 0;
  double mean_acc = 0;
  for (int c = 0; c < kNumClasses; ++c) {
    const int64_t row = row_sum(ev, c);
    correct += ev.confusion[c][c];
    if (row > 0) {
      mean_acc += fraction(ev.confusion[c][c], row);
      ++present;
    }
  }
  ev.loss = counted ? nll_sum / static_cast<double>(counted) : 0;
  ev.accuracy = fraction(correct, counted);
  ev.mean_accuracy = present ? mean_acc / static_cast<double>(present) : 0;
}

ClusterEval evaluate_detector_on_days(const mapping::Detector& detector, const std::string& root,
                                      const std::vector<std::string>& days, const MappingSampleConfig& config,
                                      MappingSampleStats* stats) {
  MappingSampleStats local;
  MappingSampleStats& st = stats ? *stats : local;
  ClusterEval ev;
  ev.confusion.assign(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
  double nll = 0;
  int64_t counted = 0;
  const size_t stride = static_cast<size_t>(std::max(1, config.scan_stride));
  for (const std::string& day : days) {
    const data::SemanticKittiSequence seq = data::SemanticKittiSequence::open(root, day, config.class_map);
    if (!seq.has_labels())
      throw data::DataError(seq.dir() + "/labels", "missing: detector evaluation needs labelled scans");
    for (size_t i = 0; i < seq.size(); i += stride) {
      const data::Scan scan = seq.scan(i);
      const mapping::ScanDetection d = detector.detect(scan);
      for (int64_t s = 0; s < d.num_clusters(); ++s) {
        ++st.clusters;
        const std::vector<int32_t>& idx = d.clusters[s].indices;
        const int y = majority_label(scan.label, idx);
        if (y == kIgnoreLabel) {
          const bool any_vote = std::any_of(idx.begin(), idx.end(), [&](int32_t k) { return scan.label[k] >= 0; });
          ++(any_vote ? st.skipped_no_majority : st.skipped_unlabelled);
          continue;
        }
        const float* p = d.probs.data() + s * kNumClasses;
        const int pred = static_cast<int>(std::max_element(p, p + kNumClasses) - p);
        ++ev.confusion[y][pred];
        ++st.samples_per_class[y];
        nll -= std::log(std::max(p[y], 1e-12f));
        ++counted;
      }
      ++st.scans;
      st.points += static_cast<double>(scan.size());
      st.timings.ground_ms += d.timings.ground_ms;
      st.timings.cluster_ms += d.timings.cluster_ms;
      st.timings.network_ms += d.timings.network_ms;
      st.timings.total_ms += d.timings.total_ms;
    }
  }
  finish_cluster_eval(ev, nll, counted);
  return ev;
}

KittiSampleConfig kitti_eval_config(const mapping::Detector& detector) {
  KittiSampleConfig kc;
  kc.ground = detector.config().ground;
  kc.clusters = detector.config().cluster;
  const int max_points = detector.config().max_points_per_cluster;
  kc.max_points = max_points > 0 ? max_points : kc.clusters.max_cluster_size;
  return kc;
}

ClusterEval evaluate_detector_on_kitti(const mapping::Detector& detector, const std::string& training_dir,
                                       int max_frames, KittiSampleStats* stats) {
  const KittiSampleConfig kc = kitti_eval_config(detector);
  const std::vector<ObjectSample> samples = kitti_object_samples(training_dir, kc, /*seed=*/1, max_frames, stats);
  return evaluate_clusters(detector.model(), samples, 32, detector.config().z_from_ground);
}

ClusterEval evaluate_detector_on_kitti_raw(const mapping::Detector& detector, const std::string& drive_dir,
                                           int scan_stride, KittiSampleStats* stats) {
  const std::vector<ObjectSample> samples = kitti_raw_samples(drive_dir, kitti_eval_config(detector), scan_stride,
                                                              /*seed=*/1, stats, kRawDriveBootstrapBlock);
  return evaluate_clusters(detector.model(), samples, 32, detector.config().z_from_ground);
}

ClusterEval pool_cluster_evals(const std::vector<const ClusterEval*>& evals) {
  ClusterEval pooled;
  pooled.confusion.assign(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
  double nll = 0;
  int64_t counted = 0;
  for (const ClusterEval* ev : evals) {
    int64_t n = 0;
    for (int t = 0; t < kNumClasses; ++t)
      for (int p = 0; p < kNumClasses; ++p) {
        pooled.confusion[t][p] += ev->confusion[t][p];
        n += ev->confusion[t][p];
      }
    nll += ev->loss * static_cast<double>(n);
    counted += n;
    pooled.labels.insert(pooled.labels.end(), ev->labels.begin(), ev->labels.end());
    pooled.probs.insert(pooled.probs.end(), ev->probs.begin(), ev->probs.end());
    pooled.sources.insert(pooled.sources.end(), ev->sources.begin(), ev->sources.end());
  }
  finish_cluster_eval(pooled, nll, counted);
  return pooled;
}

FrameBootstrap bootstrap_cluster_evals(const std::vector<const ClusterEval*>& evals, int resamples, uint64_t seed) {
  std::vector<int64_t> frame;
  std::vector<int> truth, predicted;
  int64_t unsourced = 0;
  for (const ClusterEval* ev : evals) {
    if (ev->sources.size() != ev->labels.size() || ev->probs.size() != ev->labels.size() * kNumClasses)
      throw std::invalid_argument("bootstrap_cluster_evals: an evaluation without per-cluster sources and probabilities");
    for (size_t i = 0; i < ev->labels.size(); ++i) {
      const float* p = ev->probs.data() + i * kNumClasses;
      // Frames are >= 0; each cluster without one gets a distinct negative id.
      frame.push_back(ev->sources[i] >= 0 ? ev->sources[i] : -1 - unsourced++);
      truth.push_back(ev->labels[i]);
      predicted.push_back(static_cast<int>(std::max_element(p, p + kNumClasses) - p));
    }
  }
  return bootstrap_by_frame(frame, truth, predicted, kNumClasses, resamples, 0.95, seed);
}

nlohmann::json detector_eval_json(const ClusterEval& ev) {
  nlohmann::json per_class = nlohmann::json::object();
  int64_t total = 0;
  for (int c = 0; c < kNumClasses; ++c) {
    const int64_t support = row_sum(ev, c);
    total += support;
    per_class[class_names()[c]] = {{"precision", fraction(ev.confusion[c][c], column_sum(ev, c))},
                                   {"recall", fraction(ev.confusion[c][c], support)},
                                   {"support", support}};
  }
  return {{"overall_accuracy", ev.accuracy}, {"mean_accuracy", ev.mean_accuracy}, {"loss", ev.loss},
          {"clusters", total},           {"classes", class_names()},       {"confusion", ev.confusion},
          {"per_class", per_class}};
}

std::string detector_eval_table(const ClusterEval& ev) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %9s %9s %9s\n", "class", "precision", "recall", "support");
  out += line;
  for (int c = 0; c < kNumClasses; ++c) {
    std::snprintf(line, sizeof line, "%-12s %9.3f %9.3f %9lld\n", class_names()[c].c_str(),
                  fraction(ev.confusion[c][c], column_sum(ev, c)), fraction(ev.confusion[c][c], row_sum(ev, c)),
                  static_cast<long long>(row_sum(ev, c)));
    out += line;
  }
  out += "\nconfusion (rows: truth, columns: predicted)\n";
  std::snprintf(line, sizeof line, "%-12s", "");
  out += line;
  for (int c = 0; c < kNumClasses; ++c) {
    std::snprintf(line, sizeof line, " %10s", class_names()[c].c_str());
    out += line;
  }
  out += '\n';
  for (int t = 0; t < kNumClasses; ++t) {
    std::snprintf(line, sizeof line, "%-12s", class_names()[t].c_str());
    out += line;
    for (int p = 0; p < kNumClasses; ++p) {
      std::snprintf(line, sizeof line, " %10lld", static_cast<long long>(ev.confusion[t][p]));
      out += line;
    }
    out += '\n';
  }
  std::snprintf(line, sizeof line, "\noverall accuracy %.3f, mean accuracy %.3f, loss %.4f\n", ev.accuracy,
                ev.mean_accuracy, ev.loss);
  out += line;
  return out;
}

}  // namespace roctomap
