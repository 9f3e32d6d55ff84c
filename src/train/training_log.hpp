#pragma once
// The epoch bookkeeping of every training loop (detector, Nap-LSTM), once:
// the history of per-epoch metrics, DIR/metrics.csv (one row per epoch),
// the learning curves DIR/loss.png and DIR/accuracy.png, DIR/checkpoint.h5
// after every epoch (parameters, Adam's state, the history and the loop's own
// state as JSON text) and the exact resume from it.
//
// An epoch record (DetectorEpoch, FusionEpoch) lists its fields, in order, with
//   template <class Self, class F> static void fields(Self& e, F&& f) { f("epoch", e.epoch); ... }
// they are the CSV's columns and the keys of the checkpoint's history.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/classes.hpp"
#include "nn/ops.hpp"
#include "nn/optim.hpp"
#include "train/metrics_csv.hpp"
#include "nn/weights_io.hpp"

namespace roctomap {

// One image of learning curves: each series is a column of the epochs
// against the epoch; colour indexes default_palette().
struct CurveSeries {
  std::string label, column;
  int colour = 0;
};
struct CurvePlot {
  std::string file;  // under the output folder
  std::string title, y_label;
  bool unit_range = false;  // y from 0 to 1
  std::vector<CurveSeries> series;
};

// The untyped work: epochs as rows of numbers under `columns`.
void write_curves(const std::string& dir, const std::vector<CurvePlot>& plots, const std::vector<std::string>& columns,
                  const std::vector<std::vector<double>>& rows);

// The meta of a trained model's weight file: its architecture, the class
// names, `model` (detector or fusion) and what its input is.
inline nn::WeightsMeta trained_model_meta(const std::string& architecture, const std::string& model,
                                          const std::string& input_key, const std::string& input) {
  nn::WeightsMeta meta;
  meta.architecture = architecture;
  meta.class_names = class_names();
  meta.attributes["model"] = model;
  meta.attributes[input_key] = input;
  return meta;
}

// The training loss of both loops: NLL that skips "do not care" targets,
// weighted per class when weights are given (empty: all ones).
inline nn::NllOptions training_loss(std::vector<float> class_weights) {
  nn::NllOptions opt;
  opt.ignore_index = kIgnoreLabel;
  opt.class_weights = std::move(class_weights);
  return opt;
}

// An epoch's validation columns from an evaluation of the held-out set (both
// loops' evaluations report loss, accuracy and mean accuracy).
template <class Epoch, class Eval>
void record_validation(Epoch& e, const Eval& ev) {
  e.val_loss = ev.loss;
  e.val_accuracy = ev.accuracy;
  e.val_mean_accuracy = ev.mean_accuracy;
}

template <class Epoch>
class TrainingLog {
 public:
  TrainingLog(const std::string& out_dir, std::vector<CurvePlot> plots);

  // Restores the parameters, the optimizer and the history from the
  // checkpoint (when `resume` and it exists; `what` names the model in the
  // log). Returns whether it did; info() then holds the checkpoint's fields.
  bool resume(bool resume, nn::ParamStore& store, nn::Optimizer& opt, const std::string& architecture,
              const char* what);
  int start_epoch() const { return static_cast<int>(info_.epoch); }
  const nn::CheckpointInfo& info() const { return info_; }
  const std::vector<Epoch>& history() const { return history_; }

  // After an epoch: appends it, writes the checkpoint (info.extra gains
  // "history"; the other extras are the loop's own state), metrics.csv and
  // the curves.
  void end_epoch(const Epoch& e, nn::CheckpointInfo info, nn::ParamStore& store, nn::Optimizer& opt);

 private:
  static std::vector<std::string> columns();
  static std::vector<double> row(const Epoch& e);
  std::string dir_, checkpoint_;
  std::vector<CurvePlot> plots_;
  nn::CheckpointInfo info_;
  std::vector<Epoch> history_;
};

// Defined in training_log.cpp; instantiated there for the records of the loops.
std::string checkpoint_path(const std::string& out_dir);
void log_resume(const char* what, const std::string& checkpoint, int64_t epoch);

template <class Epoch>
TrainingLog<Epoch>::TrainingLog(const std::string& out_dir, std::vector<CurvePlot> plots)
    : dir_(out_dir), checkpoint_(checkpoint_path(out_dir)), plots_(std::move(plots)) {}

template <class Epoch>
std::vector<std::string> TrainingLog<Epoch>::columns() {
  std::vector<std::string> c;
  Epoch e;
  Epoch::fields(e, [&](const char* name, const auto&) { c.push_back(name); });
  return c;
}

template <class Epoch>
std::vector<double> TrainingLog<Epoch>::row(const Epoch& e) {
  std::vector<double> r;
  Epoch::fields(e, [&](const char*, const auto& v) { r.push_back(static_cast<double>(v)); });
  return r;
}

template <class Epoch>
bool TrainingLog<Epoch>::resume(bool resume, nn::ParamStore& store, nn::Optimizer& opt,
                                const std::string& architecture, const char* what) {
  if (!resume || !std::filesystem::exists(checkpoint_)) return false;
  info_ = nn::load_checkpoint(checkpoint_, store, opt, architecture);
  for (const auto& j : nlohmann::json::parse(info_.extra.at("history"))) {
    Epoch e;
    Epoch::fields(e, [&](const char* name, auto& v) { v = j.at(name).template get<std::decay_t<decltype(v)>>(); });
    history_.push_back(e);
  }
  log_resume(what, checkpoint_, info_.epoch);
  return true;
}

template <class Epoch>
void TrainingLog<Epoch>::end_epoch(const Epoch& e, nn::CheckpointInfo info, nn::ParamStore& store,
                                   nn::Optimizer& opt) {
  history_.push_back(e);
  nlohmann::json hist = nlohmann::json::array();
  for (const Epoch& h : history_) {
    nlohmann::json j;
    Epoch::fields(h, [&](const char* name, const auto& v) { j[name] = v; });
    hist.push_back(j);
  }
  info.extra["history"] = hist.dump();
  nn::save_checkpoint(checkpoint_, store, opt, info);
  std::vector<std::vector<double>> rows;
  for (const Epoch& h : history_) rows.push_back(row(h));
  write_metrics_csv((std::filesystem::path(dir_) / "metrics.csv").string(), columns(), rows);
  write_curves(dir_, plots_, columns(), rows);
}

}  // namespace roctomap
