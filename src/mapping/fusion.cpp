#include "mapping/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace roctomap::mapping {
namespace {

constexpr double kMinObservationProb = 1e-30;

// A flat buffer of at least n floats (grown by half again, never shrunk).
void ensure(nn::Tensor& t, int64_t n) {
  const int64_t have = t.data() ? t.numel() : 0;  // a default Tensor has no storage
  if (have >= n) return;
  t = nn::Tensor::empty(nn::Shape{std::max<int64_t>(n, have + have / 2)});
}

nn::Tensor front_view(const nn::Tensor& flat, const nn::Shape& shape) {
  return flat.rows_view(0, shape.numel()).reshape(shape);
}

}  // namespace

FusionType parse_fusion_type(const std::string& s) {
  if (s == "nap") return FusionType::kNap;
  if (s == "lstm") return FusionType::kLstm;
  if (s == "bayes") return FusionType::kBayes;
  throw std::invalid_argument("fusion type '" + s + "': expected nap, lstm or bayes");
}

std::string fusion_type_name(FusionType t) {
  switch (t) {
    case FusionType::kNap: return "nap";
    case FusionType::kLstm: return "lstm";
    case FusionType::kBayes: return "bayes";
  }
  return "nap";
}

// ---------------------------------------------------------------- Bayesian update

void bayes_update(float* posterior, const float* observation, int64_t classes, float min_prob, bool first) {
  constexpr int64_t kMaxClasses = 64;
  if (classes <= 0 || classes > kMaxClasses) throw std::invalid_argument("bayes_update: bad class count");
  double p[kMaxClasses];
  bool fixed[kMaxClasses] = {};
  // Eq. 1: log P(c | o_0^t) = log P(c | o_t) + log P(c | o_0^{t-1}) - log Z'.
  double mx = -INFINITY;
  for (int64_t k = 0; k < classes; ++k) {
    const double prior = first ? 0.0 : std::log(static_cast<double>(posterior[k]));
    p[k] = prior + std::log(std::max(static_cast<double>(observation[k]), kMinObservationProb));
    mx = std::max(mx, p[k]);
  }
  double z = 0;
  for (int64_t k = 0; k < classes; ++k) z += (p[k] = std::exp(p[k] - mx));
  for (int64_t k = 0; k < classes; ++k) p[k] /= z;
  // The clamp: fix the classes below min_prob at min_prob, rescale the rest to
  // the remaining mass; rescaling can push another class below, so repeat.
  for (bool changed = true; changed;) {
    changed = false;
    double free_mass = 1.0, free_sum = 0.0;
    for (int64_t k = 0; k < classes; ++k) {
      if (fixed[k]) free_mass -= min_prob;
      else free_sum += p[k];
    }
    for (int64_t k = 0; k < classes; ++k) {
      if (fixed[k]) continue;
      p[k] *= free_mass / free_sum;
      if (p[k] < min_prob) {
        p[k] = min_prob;
        fixed[k] = changed = true;
      }
    }
  }
  for (int64_t k = 0; k < classes; ++k) posterior[k] = static_cast<float>(p[k]);
}

// ---------------------------------------------------------------- Fusion

Fusion::Fusion(FusionType type, const Mntd& mntd, float bayes_min_prob, const nn::FusionLstm* lstm)
    : type_(type),
      rule_(type == FusionType::kLstm ? Mntd::frames(0) : mntd),
      bayes_min_prob_(bayes_min_prob),
      lstm_(lstm) {
  if (type != FusionType::kBayes && !lstm)
    throw std::invalid_argument("fusion '" + fusion_type_name(type) + "' needs a fusion LSTM");
  if (!(bayes_min_prob >= 0.0f && bayes_min_prob < 1.0f))
    throw std::invalid_argument("bayes_min_prob must lie in [0, 1 / classes)");
}

void Fusion::fuse(const ScanObservations& obs, std::span<const uint32_t> slots, CellStore& store) {
  if (slots.size() != obs.keys.size()) throw std::invalid_argument("Fusion::fuse: one slot per observation");
  if (obs.probs.numel() != static_cast<int64_t>(slots.size()) * store.classes())
    throw std::invalid_argument("Fusion::fuse: observation probabilities are not [M, classes]");
  if (type_ == FusionType::kBayes) fuse_bayes(obs, slots, store);
  else fuse_lstm(obs, slots, store);
  const auto M = static_cast<int64_t>(slots.size());
  for (int64_t m = 0; m < M; ++m) {
    store.last_time(slots[m]) = obs.time;
    store.last_frame(slots[m]) = obs.frame;
    ++store.observations(slots[m]);
  }
}

void Fusion::fuse_lstm(const ScanObservations& obs, std::span<const uint32_t> slots, CellStore& store) {
  const auto N = static_cast<int64_t>(slots.size());
  const int64_t L = store.layers(), H = store.hidden(), K = store.classes();
  const auto& cfg = lstm_->config();
  if (!store.with_state() || cfg.num_layers != L || cfg.hidden != H || cfg.num_classes != K)
    throw std::invalid_argument("Fusion: the cell store's state does not match the fusion LSTM " +
                                lstm_->architecture());
  if (N == 0) return;
  ensure(h_, L * N * H);
  ensure(c_, L * N * H);
  ensure(probs_, N * K);
  nn::Tensor h = front_view(h_, nn::Shape{L, N, H}), c = front_view(c_, nn::Shape{L, N, H});
  nn::Tensor probs = front_view(probs_, nn::Shape{N, K});
  const size_t row = static_cast<size_t>(H) * sizeof(float);

  // Gather: the cell's state, or zeros for a new cell and a cell whose nap
  // exceeded the MNTD (Sec. III-D: "the state is reinitialized to zeros").
#pragma omp parallel for schedule(static) if (N >= 1024)
  for (int64_t m = 0; m < N; ++m) {
    const uint32_t s = slots[m];
    const bool keep = store.observations(s) > 0 &&
                      rule_.keeps(store.last_frame(s), store.last_time(s), obs.frame, obs.time);
    for (int64_t l = 0; l < L; ++l) {
      float* hd = h.data() + (l * N + m) * H;
      float* cd = c.data() + (l * N + m) * H;
      if (keep) {  // widened from the store's precision
        store.read_row(s, l, hd);
        store.read_row(s, L + l, cd);
      } else {
        std::memset(hd, 0, row);
        std::memset(cd, 0, row);
      }
    }
  }

  // One LSTM step for every observed cell of the scan (parallel inside).
  // The first layer's input product as mixtures of its detector rows' when
  // integrate gave them for this LSTM, else the product of the features.
  if (obs.input_gates_of == lstm_ && obs.mix_count.size() == static_cast<size_t>(N)) {
    const nn::InputMixture mix{&obs.row_gates, obs.mix_begin.data(), obs.mix_count.data(), obs.mix_row.data(),
                               obs.mix_weight.data()};
    lstm_->step_from_mixture(N, mix, h, c, probs);
  } else {
    lstm_->step(obs.features, h, c, probs);
  }

  // Scatter the new states (rounded to the store's precision) and
  // probabilities back into the cells' slots.
#pragma omp parallel for schedule(static) if (N >= 1024)
  for (int64_t m = 0; m < N; ++m) {
    const uint32_t s = slots[m];
    for (int64_t l = 0; l < L; ++l) {
      store.write_row(s, l, h.data() + (l * N + m) * H);
      store.write_row(s, L + l, c.data() + (l * N + m) * H);
    }
    std::memcpy(store.probs(s), probs.data() + m * K, static_cast<size_t>(K) * sizeof(float));
  }
}

void Fusion::fuse_bayes(const ScanObservations& obs, std::span<const uint32_t> slots, CellStore& store) const {
  const auto M = static_cast<int64_t>(slots.size());
  const int64_t K = store.classes();
  if (!(bayes_min_prob_ * static_cast<float>(K) < 1.0f))
    throw std::invalid_argument("bayes_min_prob must lie in [0, 1 / classes)");
#pragma omp parallel for schedule(static) if (M >= 4096)
  for (int64_t m = 0; m < M; ++m) {
    const uint32_t s = slots[m];
    bayes_update(store.probs(s), obs.probs.data() + m * K, K, bayes_min_prob_, store.observations(s) == 0);
  }
}

size_t Fusion::memory_bytes() const {
  size_t n = 0;
  for (const nn::Tensor* t : {&h_, &c_, &probs_})
    if (t->data()) n += static_cast<size_t>(t->numel()) * sizeof(float);
  return n;
}

}  // namespace roctomap::mapping
