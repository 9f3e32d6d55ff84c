#include "train/fusion_training.hpp"

#include <omp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>

#include "nn/optim.hpp"
#include "core/classes.hpp"
#include "core/thread_governor.hpp"
#include "train/progress.hpp"
#include "train/training_log.hpp"

namespace roctomap {
namespace {

// The MNTD rule of mntd.hpp: a cell last observed at (f0, t0) keeps its state
// when observed at (f, t) if it napped through at most MNTD frames / seconds.
bool keeps_state(const mapping::Mntd& m, int64_t f0, double t0, int64_t f, double t) {
  switch (m.unit) {
    case mapping::Mntd::Unit::kFrames: return static_cast<double>(f - f0 - 1) <= m.value;
    case mapping::Mntd::Unit::kSeconds: return t - t0 <= m.value;
    case mapping::Mntd::Unit::kInfinite: break;
  }
  return true;
}

// Counts of one pass: unweighted NLL, and a confusion matrix.
struct StepTally {
  double nll = 0;
  std::vector<std::vector<int64_t>> confusion =
      std::vector<std::vector<int64_t>>(kNumClasses, std::vector<int64_t>(kNumClasses, 0));
  int64_t steps = 0, correct = 0;

  // logits [rows, K]; rows with a negative target are skipped.
  void add(const float* logits, std::span<const int32_t> target) {
    for (size_t r = 0; r < target.size(); ++r) {
      const int y = target[r];
      if (y < 0) continue;
      const float* l = logits + r * kNumClasses;
      const float mx = *std::max_element(l, l + kNumClasses);
      double z = 0;
      for (int k = 0; k < kNumClasses; ++k) z += std::exp(static_cast<double>(l[k] - mx));
      nll += std::log(z) - (l[y] - mx);
      const int pred = static_cast<int>(std::max_element(l, l + kNumClasses) - l);
      ++confusion[y][pred];
      correct += pred == y;
      ++steps;
    }
  }
  double loss() const { return steps ? nll / steps : 0; }
  double accuracy() const { return steps ? static_cast<double>(correct) / steps : 0; }
  // Mean over the classes that occur of the per-class accuracy (recall).
  double mean_accuracy() const {
    double sum = 0;
    int present = 0;
    for (int c = 0; c < kNumClasses; ++c) {
      const int64_t row = std::accumulate(confusion[c].begin(), confusion[c].end(), int64_t{0});
      if (row == 0) continue;
      sum += static_cast<double>(confusion[c][c]) / row;
      ++present;
    }
    return present ? sum / present : 0;
  }
};

// loss.png and accuracy.png beside metrics.csv (the validation curves only with validation cells).
std::vector<CurvePlot> fusion_curves(bool with_val) {
  CurvePlot loss{"loss.png", "Nap-LSTM training: loss", "cross-entropy per step", false, {{"train", "train_loss", 0}}};
  CurvePlot acc{"accuracy.png", "Nap-LSTM training: accuracy per step", "accuracy", true,
                {{"train", "train_accuracy", 0}, {"train (mean acc.)", "train_mean_accuracy", 2}}};
  if (with_val) {
    loss.series.push_back({"validation", "val_loss", 1});
    acc.series.push_back({"validation", "val_accuracy", 1});
    acc.series.push_back({"validation (mean acc.)", "val_mean_accuracy", 3});
  }
  return {loss, acc};
}

}  // namespace

nn::WeightsMeta fusion_meta(const nn::FusionLstm& model) {
  return trained_model_meta(model.architecture(), "fusion", "input",
                            "cell observation f_cell (Eq. 7): mean of the points' detector features");
}

std::vector<float> target_class_weights(const ObservationSet& set) {
  std::vector<double> count(kNumClasses, 0.0);
  double total = 0;
  for (int32_t t : set.target)
    if (t >= 0 && t < kNumClasses) {
      count[t] += 1;
      total += 1;
    }
  std::vector<float> w(kNumClasses, 0.0f);
  for (int c = 0; c < kNumClasses; ++c)
    w[c] = count[c] > 0 ? static_cast<float>(total / (kNumClasses * count[c])) : 0.0f;
  return w;
}

SequenceBatch make_sequence_batch(const ObservationSet& set, std::span<const size_t> seqs,
                                  std::span<const int64_t> starts, int64_t t0, int64_t t1, const mapping::Mntd& mntd) {
  const int64_t B = static_cast<int64_t>(seqs.size()), T = t1 - t0, D = set.feature_dim;
  SequenceBatch b;
  b.x = nn::Tensor::zeros(nn::Shape{T, B, D});
  b.step.assign(T * B, 0);
  b.reset.assign(T * B, 0);
  b.target.assign(T * B, kIgnoreLabel);
  for (int64_t r = 0; r < B; ++r) {
    const size_t s = seqs[r];
    const int64_t first = set.offsets[s] + starts[r], end = set.offsets[s + 1];
    for (int64_t t = t0; t < t1; ++t) {
      const int64_t obs = first + t;
      if (obs >= end) break;  // padding from here on
      const int64_t row = (t - t0) * B + r;
      std::copy(set.feature(obs), set.feature(obs) + D, b.x.data() + row * D);
      b.step[row] = 1;
      b.target[row] = set.target[obs];
      if (obs > first && !keeps_state(mntd, set.frame[obs - 1], set.time[obs - 1], set.frame[obs], set.time[obs]))
        b.reset[row] = 1;
      ++b.observed;
    }
  }
  return b;
}

PackedSequenceBatch make_packed_batch(const ObservationSet& set, std::span<const size_t> seqs,
                                      std::span<const int64_t> starts, int64_t t0, int64_t t1,
                                      const mapping::Mntd& mntd) {
  const int64_t B = static_cast<int64_t>(seqs.size()), T = std::max<int64_t>(0, t1 - t0), D = set.feature_dim;
  PackedSequenceBatch b;
  b.batch_sizes.assign(T, 0);
  int64_t P = 0;
  for (int64_t r = 0; r < B; ++r) {
    const int64_t steps = std::clamp<int64_t>(set.length(seqs[r]) - starts[r] - t0, 0, T);
    if (r > 0 && steps > 0 && steps > std::min(T, set.length(seqs[r - 1]) - starts[r - 1] - t0))
      throw std::invalid_argument("make_packed_batch: rows must be in non-increasing order of remainder");
    for (int64_t t = 0; t < steps; ++t) ++b.batch_sizes[t];
    P += steps;
  }
  b.x = nn::Tensor::empty(nn::Shape{P, D});
  b.reset.assign(P, 0);
  b.target.resize(P);
  int64_t row = 0;
  for (int64_t t = 0; t < T; ++t)
    for (int64_t r = 0; r < b.batch_sizes[t]; ++r, ++row) {
      const int64_t first = set.offsets[seqs[r]] + starts[r], obs = first + t0 + t;
      std::copy(set.feature(obs), set.feature(obs) + D, b.x.data() + row * D);
      b.target[row] = set.target[obs];
      if (obs > first && !keeps_state(mntd, set.frame[obs - 1], set.time[obs - 1], set.frame[obs], set.time[obs]))
        b.reset[row] = 1;
    }
  return b;
}

SequenceEval evaluate_sequences(const nn::FusionLstm& model, const ObservationSet& set, int batch, int segment,
                                const mapping::Mntd& mntd) {
  nn::NoGrad no_grad;
  // Longest first, so that a batch's rows have similar lengths (less padding).
  std::vector<size_t> order(set.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return set.length(a) > set.length(b); });
  StepTally tally;
  for (size_t first = 0; first < order.size(); first += batch) {
    const size_t last = std::min(order.size(), first + static_cast<size_t>(batch));
    const std::span<const size_t> seqs(order.data() + first, last - first);
    const std::vector<int64_t> starts(seqs.size(), 0);
    const int64_t T = set.length(seqs[0]);
    nn::Lstm::State state = model.lstm().zero_state(static_cast<int64_t>(seqs.size()));
    for (int64_t t0 = 0; t0 < T; t0 += segment) {
      const PackedSequenceBatch b = make_packed_batch(set, seqs, starts, t0, std::min(T, t0 + segment), mntd);
      const nn::Var logits = model.forward_packed(nullptr, b.x, b.batch_sizes, state, b.reset);
      tally.add(logits.value.data(), b.target);
    }
  }
  SequenceEval ev;
  ev.loss = tally.loss();
  ev.accuracy = tally.accuracy();
  ev.mean_accuracy = tally.mean_accuracy();
  ev.steps = tally.steps;
  ev.confusion = tally.confusion;
  return ev;
}

FusionBatchPlan batch_plan(const FusionTrainConfig& cfg) {
  return FusionBatchPlan{.batch = cfg.batch, .random_start = cfg.random_start, .pool = cfg.bucket_pool, .seed = cfg.seed};
}

FusionEpochTrain train_fusion_epoch(nn::FusionLstm& model, nn::Adam& adam, const ObservationSet& train,
                                    std::span<const FusionBatch> batches, const FusionTrainConfig& cfg,
                                    ProgressBar* bar, core::GovernedThreads* run_threads) {
  nn::ParamStore& store = model.store();
  const nn::NllOptions loss_opt = training_loss(cfg.class_weights ? target_class_weights(train) : std::vector<float>{});
  nn::Tape tape;
  StepTally tally;
  FusionEpochTrain out;
  // Each segment's thread count chosen from the segments' times per row-step
  // (the weights are the same bits for every count; core/thread_governor.hpp).
  std::optional<core::GovernedThreads> own;
  if (!run_threads) own.emplace(cfg.adaptive_threads);
  core::GovernedThreads& threads = run_threads ? *run_threads : *own;
  for (size_t bi = 0; bi < batches.size(); ++bi) {
    const FusionBatch& fb = batches[bi];
    const int64_t T = fb.steps();  // the batch runs until its longest remainder ends
    // Truncated BPTT: one optimizer step per segment; the state carried
    // into the next segment is detached (Lstm::operator() returns it so).
    nn::Lstm::State state = model.lstm().zero_state(static_cast<int64_t>(fb.seqs.size()));
    for (int64_t t0 = 0; t0 < T; t0 += cfg.segment) {
      // Rows whose sequence has ended are dropped (they would only nap and
      // add no loss): the rows still running are the batch's first n.
      const int64_t n = fb.rows_at(t0);
      for (size_t k = 0; k < state.h.size(); ++k) {
        state.h[k] = state.h[k].rows_view(0, n);
        state.c[k] = state.c[k].rows_view(0, n);
      }
      const std::span<const size_t> seqs(fb.seqs.data(), static_cast<size_t>(n));
      const std::span<const int64_t> starts(fb.starts.data(), static_cast<size_t>(n));
      const int64_t t1 = std::min(T, t0 + cfg.segment);
      // Packed: only the rows still running at each step are computed;
      // padded: every row of the segment runs every step (rows past their
      // end nap), the same loss and gradients up to rounding.
      std::optional<PackedSequenceBatch> pb;
      std::optional<SequenceBatch> sb;
      if (cfg.packed) pb = make_packed_batch(train, seqs, starts, t0, t1, cfg.mntd);
      else sb = make_sequence_batch(train, seqs, starts, t0, t1, cfg.mntd);
      const std::vector<int32_t>& target = pb ? pb->target : sb->target;
      const int64_t run = pb ? pb->observed() : n * (t1 - t0);
      core::GovernedThreads::Unit unit(threads, static_cast<double>(run));
      out.observed += pb ? pb->observed() : sb->observed;
      out.processed += run;
      auto forward = [&](nn::Tape* tp) {
        return pb ? model.forward_packed(tp, pb->x, pb->batch_sizes, state, pb->reset)
                  : model.forward(tp, sb->x, state, sb->step, sb->reset);
      };
      const bool any_target = std::any_of(target.begin(), target.end(), [](int32_t t) { return t >= 0; });
      if (!any_target) {  // nothing to learn here: only carry the state on
        nn::NoGrad no_grad;
        forward(nullptr);
        continue;
      }
      store.zero_grad();
      const nn::Var logits = forward(&tape);
      const nn::Var loss = nn::cross_entropy(logits, target, loss_opt);
      tape.backward(loss);
      tape.clear();
      if (cfg.clip_grad_norm > 0) nn::clip_grad_norm(store, cfg.clip_grad_norm);
      adam.step();
      ++out.optimizer_steps;
      tally.add(logits.value.data(), target);
    }
    if (bar) {
      char status[96];
      std::snprintf(status, sizeof status, "loss %.4f acc %.3f", tally.loss(), tally.accuracy());
      bar->update(static_cast<int64_t>(bi + 1), status);
    }
  }
  out.loss = tally.loss();
  out.accuracy = tally.accuracy();
  out.mean_accuracy = tally.mean_accuracy();
  return out;
}

FusionTrainResult train_fusion(nn::FusionLstm& model, const ObservationSet& train, const ObservationSet& val,
                               const FusionTrainConfig& cfg) {
  namespace fs = std::filesystem;
  if (train.size() == 0) throw std::invalid_argument("train_fusion: no training sequences");
  if (train.feature_dim != model.config().input || (val.size() && val.feature_dim != model.config().input))
    throw std::invalid_argument("train_fusion: observations of width " + std::to_string(train.feature_dim) +
                                ", the model takes " + std::to_string(model.config().input));
  if (cfg.batch <= 0 || cfg.segment <= 0) throw std::invalid_argument("train_fusion: batch and segment must be > 0");
  fs::create_directories(cfg.out_dir);
  const std::string best_path = (fs::path(cfg.out_dir) / "fusion.h5").string();
  const bool with_val = val.size() > 0;

  nn::ParamStore& store = model.store();
  nn::Adam adam(store, nn::AdamOptions{.lr = cfg.lr});
  FusionTrainResult result;
  // Higher is better: the negated loss, or the mean accuracy. Finite, so
  // that the checkpoint's JSON holds a number (it writes infinity as null).
  double best_metric = std::numeric_limits<double>::lowest();
  int since_best = 0;
  const std::string metric_name = cfg.select_by_val_loss ? "val_loss" : "val_mean_accuracy";
  TrainingLog<FusionEpoch> log(cfg.out_dir, fusion_curves(with_val));
  if (log.resume(cfg.resume, store, adam, model.architecture(), "fusion")) {
    const nlohmann::json es = nlohmann::json::parse(log.info().extra.at("early_stopping"));
    // Checkpoints written before the choice selected by the mean accuracy.
    const std::string stored = es.value("metric", std::string("val_mean_accuracy"));
    if (stored != metric_name)
      throw std::invalid_argument(cfg.out_dir + "/checkpoint.h5: its best epoch was chosen by " + stored +
                                  ", this run chooses by " + metric_name + " (--select " +
                                  (stored == "val_loss" ? "loss" : "mean-accuracy") + " resumes it)");
    result.best_epoch = es.at("best_epoch");
    best_metric = es.at("best_metric");
    since_best = es.at("since_best");
    result.stopped_early = es.at("stopped");
  }
  const int start_epoch = log.start_epoch();

  // One thread choice for the whole run: what the first epoch's segments
  // measured holds for the next (core/thread_governor.hpp). Validation runs
  // on the caller's count, as before (its products at B = 256 gain from it).
  const int caller_threads = omp_get_max_threads();
  core::GovernedThreads threads(cfg.adaptive_threads);
  for (int epoch = start_epoch; epoch < cfg.epochs && !result.stopped_early; ++epoch) {
    // The epoch's batches depend on (seed, epoch) alone, so a resumed run
    // sees exactly the batches of an uninterrupted one.
    const std::vector<FusionBatch> batches = plan_fusion_batches(train, batch_plan(cfg), epoch);
    adam.set_lr(nn::exponential_lr(cfg.lr, cfg.lr_decay, epoch));
    ProgressBar bar("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(cfg.epochs),
                    static_cast<int64_t>(batches.size()), cfg.progress ? stderr : nullptr);
    const FusionEpochTrain tr =
        train_fusion_epoch(model, adam, train, batches, cfg, cfg.progress ? &bar : nullptr, &threads);
    const double train_seconds = bar.elapsed_seconds();
    FusionEpoch e;
    e.epoch = epoch + 1;
    e.lr = adam.lr();
    e.train_loss = tr.loss;
    e.train_accuracy = tr.accuracy;
    e.train_mean_accuracy = tr.mean_accuracy;
    e.steps_per_second = train_seconds > 0 ? tr.observed / train_seconds : 0;
    omp_set_num_threads(caller_threads);
    if (with_val) record_validation(e, evaluate_sequences(model, val, cfg.val_batch, cfg.segment, cfg.mntd));
    e.seconds = bar.elapsed_seconds();
    if (cfg.progress) {
      char status[160];
      std::snprintf(status, sizeof status, "loss %.4f acc %.3f | val loss %.4f acc %.3f mean acc %.3f",
                    e.train_loss, e.train_accuracy, e.val_loss, e.val_accuracy, e.val_mean_accuracy);
      bar.finish(status);
    }
    // Early stopping: fusion.h5 always holds the best epoch so far (the
    // latest one without validation).
    const double metric = cfg.select_by_val_loss ? -e.val_loss : e.val_mean_accuracy;
    if (!with_val || metric > best_metric) {
      best_metric = with_val ? metric : best_metric;
      result.best_epoch = e.epoch;
      since_best = 0;
      nn::save_weights(best_path, store, fusion_meta(model));
    } else {
      ++since_best;
      if (cfg.patience > 0 && since_best >= cfg.patience) result.stopped_early = true;
    }

    nn::CheckpointInfo info;
    info.meta = fusion_meta(model);
    info.epoch = epoch + 1;
    info.extra["early_stopping"] = nlohmann::json{{"metric", metric_name},
                                                  {"best_epoch", result.best_epoch},
                                                  {"best_metric", best_metric},
                                                  {"since_best", since_best},
                                                  {"stopped", result.stopped_early}}
                                       .dump();
    log.end_epoch(e, info, store, adam);
    if (result.stopped_early)
      spdlog::info("early stop after epoch {}: no better {} since epoch {}", e.epoch, metric_name, result.best_epoch);
  }
  result.history = log.history();
  // The model leaves with the best epoch's weights.
  if (result.best_epoch > 0) nn::load_weights(best_path, store, model.architecture());
  return result;
}

}  // namespace roctomap
