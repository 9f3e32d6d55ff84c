#include "fusion_epoch_row.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <vector>

#include "nn/models/fusion_lstm.hpp"
#include "nn/optim.hpp"
#include "train/fusion_training.hpp"

namespace fusion_bench {

namespace nn = roctomap::nn;
using roctomap::FusionBatch;
using roctomap::ObservationSet;

struct Row {
  ObservationSet set;
  std::vector<FusionBatch> batches;
  roctomap::FusionTrainConfig cfg;
  nn::ParamStore store;
  std::unique_ptr<nn::FusionLstm> model;
  std::unique_ptr<nn::Adam> adam;
  // The thread choice across the row's epochs, as train_fusion keeps it
  // across a run's (made after cfg, on the first epoch).
  std::optional<roctomap::core::GovernedThreads> threads;
};
void RowDeleter::operator()(Row* r) const { delete r; }

namespace {

// The small preset's cell sequence lengths (42,204 cells of the seven
// training days, 524,708 observations; median 5, p90 36, max 151): a share of the cells per length band,
// lengths uniform within a band.
struct Band {
  int lo, hi;     // lengths [lo, hi]
  double share;   // of the cells
};
constexpr Band kBands[] = {{1, 1, 0.290}, {2, 2, 0.090}, {3, 4, 0.101}, {5, 7, 0.104}, {8, 12, 0.111},
                           {13, 20, 0.096}, {21, 30, 0.072}, {31, 50, 0.091}, {51, 80, 0.036},
                           {81, 120, 0.007}, {121, 151, 0.002}};

ObservationSet synthetic_set(int64_t sequences, int64_t dim, nn::Rng& rng) {
  ObservationSet set;
  set.feature_dim = dim;
  double total = 0;
  for (const Band& b : kBands) total += b.share;
  std::vector<float> f;
  std::vector<double> t;
  std::vector<int64_t> fr;
  std::vector<int32_t> y;
  for (int64_t s = 0; s < sequences; ++s) {
    double u = rng.uniform() * total;
    const Band* band = &kBands[0];
    for (const Band& b : kBands) {
      band = &b;
      if ((u -= b.share) < 0) break;
    }
    const int64_t len = band->lo + static_cast<int64_t>(rng.below(static_cast<uint64_t>(band->hi - band->lo + 1)));
    f.resize(len * dim);
    for (float& v : f) v = rng.uniform(0.0f, 1.0f);  // the detector's features are ReLU outputs
    t.resize(len);
    fr.resize(len);
    y.resize(len);
    for (int64_t i = 0; i < len; ++i) {
      t[i] = 0.1 * static_cast<double>(i);
      fr[i] = i;
      y[i] = static_cast<int32_t>(rng.below(4));
    }
    set.add_sequence({static_cast<uint16_t>(s & 0xffff), static_cast<uint16_t>(s >> 16), 0}, f.data(), t.data(),
                     fr.data(), y.data(), len);
  }
  return set;
}

template <class T>
void put(std::ofstream& out, const T* p, size_t n) {
  out.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n * sizeof(T)));
}
void put64(std::ofstream& out, int64_t v) { put(out, &v, 1); }

// Little-endian binary, read by torch_bench.py (read_sequences):
//   "RFSEQ001", int64 S, D, batch, segment, number of batches NB; float32 clip;
//   int64 offsets[S + 1]; float32 features[N * D]; int32 targets[N];
//   per batch: int64 B, int64 seqs[B], int64 starts[B] (rows longest first).
void write_sequences(const std::string& path, const Row& r) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error("bench_engine: cannot write " + path);
  out.write("RFSEQ001", 8);
  for (int64_t v : {static_cast<int64_t>(r.set.size()), r.set.feature_dim, static_cast<int64_t>(r.cfg.batch),
                    static_cast<int64_t>(r.cfg.segment), static_cast<int64_t>(r.batches.size())})
    put64(out, v);
  put(out, &r.cfg.clip_grad_norm, 1);
  put(out, r.set.offsets.data(), r.set.offsets.size());
  put(out, r.set.features.data(), r.set.features.size());
  put(out, r.set.target.data(), r.set.target.size());
  for (const FusionBatch& b : r.batches) {
    put64(out, static_cast<int64_t>(b.seqs.size()));
    for (size_t s : b.seqs) put64(out, static_cast<int64_t>(s));
    put(out, b.starts.data(), b.starts.size());
  }
  if (!out.flush()) throw std::runtime_error("bench_engine: cannot write " + path);
}

}  // namespace

std::unique_ptr<Row, RowDeleter> make_row(const std::string& observations, const std::string& sequences_out,
                                          int pool, bool packed) {
  std::unique_ptr<Row, RowDeleter> r(new Row);
  nn::Rng rng(2024);
  r->model = std::make_unique<nn::FusionLstm>(r->store);
  r->model->init(rng);
  if (observations.empty()) {
    r->set = synthetic_set(kSequences, r->model->config().input, rng);
  } else {
    auto set = roctomap::load_observations(observations, roctomap::read_observations_inputs(observations));
    if (!set) throw std::runtime_error("bench_engine: cannot read " + observations);
    r->set = std::move(*set);
  }
  r->cfg.batch = kBatch;
  r->cfg.segment = kSegment;
  r->cfg.clip_grad_norm = kClip;
  r->cfg.progress = false;
  r->cfg.packed = packed;
  if (pool >= 0) r->cfg.bucket_pool = pool;  // else the training's default plan
  r->batches = roctomap::plan_fusion_batches(r->set, roctomap::batch_plan(r->cfg), 0);
  r->adam = std::make_unique<nn::Adam>(r->store, nn::AdamOptions{.lr = r->cfg.lr});
  if (!sequences_out.empty()) write_sequences(sequences_out, *r);
  return r;
}

int64_t run_epoch(Row& r) {
  if (!r.threads) r.threads.emplace(r.cfg.adaptive_threads);
  return roctomap::train_fusion_epoch(*r.model, *r.adam, r.set, r.batches, r.cfg, nullptr, &*r.threads).observed;
}

std::string describe(const Row& r) {
  int64_t observed = 0, padded = 0, segments = 0, steps = 0;
  for (const FusionBatch& b : r.batches) {
    for (int64_t t0 = 0; t0 < b.steps(); t0 += r.cfg.segment) {
      padded += b.rows_at(t0) * (std::min(b.steps(), t0 + r.cfg.segment) - t0);
      ++segments;
    }
    steps += b.steps();
    for (int64_t rem : b.remaining) observed += rem;
  }
  std::vector<int64_t> len(r.set.size());
  for (size_t s = 0; s < len.size(); ++s) len[s] = r.set.length(s);
  std::sort(len.begin(), len.end());
  auto q = [&](double f) { return len.empty() ? 0L : static_cast<long>(len[static_cast<size_t>(f * (len.size() - 1))]); };
  std::string bands;
  for (const Band& b : kBands) {
    const auto n = std::upper_bound(len.begin(), len.end(), b.hi) - std::lower_bound(len.begin(), len.end(), b.lo);
    char band[48];
    std::snprintf(band, sizeof band, " %d-%d: %.3f", b.lo, b.hi, static_cast<double>(n) / static_cast<double>(len.size()));
    bands += band;
  }
  char line[1024];
  std::snprintf(line, sizeof line,
                "fusion_train_epoch: %zu sequences, %ld observations (lengths: median %ld, p90 %ld, p99 %ld, "
                "max %ld; shares%s), %zu batches, %ld segments, %ld recurrent steps; %ld row-steps trained, "
                "%s (padded segments would run %ld, %.1f%% padding)",
                r.set.size(), static_cast<long>(r.set.observations()), q(0.5), q(0.9), q(0.99), q(1.0),
                bands.c_str(), r.batches.size(), static_cast<long>(segments), static_cast<long>(steps),
                static_cast<long>(observed), r.cfg.packed ? "packed" : "padded", static_cast<long>(padded),
                padded ? 100.0 * static_cast<double>(padded - observed) / static_cast<double>(padded) : 0.0);
  return line;
}

}  // namespace fusion_bench
