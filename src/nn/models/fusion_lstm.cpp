#include "nn/models/fusion_lstm.hpp"

#include <cmath>
#include <stdexcept>

#include "nn/gemm.hpp"
#include "nn/lstm_kernels.hpp"
#include "nn/parallel.hpp"

namespace roctomap::nn {
namespace {
constexpr int64_t kCellBlock = 256;  // cells per block of the batched inference step
}

FusionLstm::FusionLstm(ParamStore& store, const FusionLstmConfig& config)
    : store_(store),
      config_(config),
      lstm_(store, "lstm", config.input, config.hidden, config.num_layers),
      decoder_(store, "decoder", config.hidden, config.num_classes) {}

void FusionLstm::init(Rng& rng) {
  lstm_.init(store_, rng);
  decoder_.init(store_, rng);
}

std::string FusionLstm::architecture() const {
  return "lstm/" + std::to_string(config_.input) + "-" + std::to_string(config_.hidden) + "x" +
         std::to_string(config_.num_layers) + "/" + std::to_string(config_.num_classes);
}

Var FusionLstm::forward(Tape* tape, const Tensor& x, Lstm::State& state, std::span<const uint8_t> step,
                        std::span<const uint8_t> reset) const {
  const Binder p{&store_, tape};
  Var h = lstm_(p, Var(x), state, step, reset);  // [T, B, H]
  return decoder_(p, reshape(h, Shape{h.value.rows(), config_.hidden}));
}

Var FusionLstm::forward_packed(Tape* tape, const Tensor& x, std::span<const int64_t> batch_sizes,
                               Lstm::State& state, std::span<const uint8_t> reset) const {
  const Binder p{&store_, tape};
  return decoder_(p, lstm_.packed(p, Var(x), batch_sizes, state, reset));  // [P, classes]
}

void FusionLstm::step(const Tensor& x, Tensor& h, Tensor& c, Tensor& probs) const {
  check_shape("FusionLstm::step (x)", x, Shape{x.rows(), config_.input});
  step_rows(x.rows(), x.data(), nullptr, h, c, probs);
}

void FusionLstm::step_from_mixture(int64_t N, const InputMixture& mix, Tensor& h, Tensor& c, Tensor& probs) const {
  if (!mix.table || (N > 0 && (!mix.begin || !mix.count || !mix.index || !mix.weight)))
    throw std::invalid_argument("FusionLstm::step_from_mixture: incomplete mixture");
  check_shape("FusionLstm::step_from_mixture (table)", *mix.table, Shape{mix.table->rows(), 4 * config_.hidden});
  const int64_t R = mix.table->rows();
  for (int64_t m = 0; m < N; ++m)
    for (int32_t k = mix.begin[m]; k < mix.begin[m] + mix.count[m]; ++k)
      if (mix.index[k] < 0 || mix.index[k] >= R)
        throw std::invalid_argument("FusionLstm::step_from_mixture: row " + std::to_string(mix.index[k]) +
                                    " of a table of " + std::to_string(R));
  step_rows(N, nullptr, &mix, h, c, probs);
}

void FusionLstm::input_gates(const Tensor& x, Tensor& out) const {
  const int64_t R = x.rows(), In = config_.input, H4 = 4 * config_.hidden;
  check_shape("FusionLstm::input_gates (x)", x, Shape{R, In});
  check_shape("FusionLstm::input_gates (out)", out, Shape{R, H4});
  if (R == 0) return;
  gemm(false, true, R, H4, In, 1.0f, x.data(), In, store_.value(lstm_.w_ih[0]).data(), In, 0.0f, out.data(), H4);
}

void FusionLstm::step_rows(int64_t N, const float* x, const InputMixture* mix, Tensor& h, Tensor& c,
                           Tensor& probs) const {
  const int64_t In = config_.input, H = config_.hidden, L = config_.num_layers, K = config_.num_classes, H4 = 4 * H;
  check_shape("FusionLstm::step (h)", h, Shape{L, N, H});
  check_shape("FusionLstm::step (c)", c, Shape{L, N, H});
  check_shape("FusionLstm::step (probs)", probs, Shape{N, K});
  ParamStore& s = store_;
  std::vector<const float*> wih(L), whh(L), bias(L);
  std::vector<Tensor> bsum(L);
  for (int64_t l = 0; l < L; ++l) {
    wih[l] = s.value(lstm_.w_ih[l]).data();
    whh[l] = s.value(lstm_.w_hh[l]).data();
    bsum[l] = Tensor::empty(Shape{H4});
    bsum[l].vec() = s.value(lstm_.b_ih[l]).vec() + s.value(lstm_.b_hh[l]).vec();
    bias[l] = bsum[l].data();
  }
  const float* wd = s.value(decoder_.weight).data();
  const float* bd = s.value(decoder_.bias).data();
  const int64_t nblocks = (N + kCellBlock - 1) / kCellBlock;
  const int threads = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(num_threads(), nblocks)));
  // One gate buffer per thread, reused for every block.
  std::vector<Tensor> gates(threads);
  for (auto& g : gates) g = Tensor::empty(Shape{kCellBlock, H4});
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
  for (int64_t b = 0; b < nblocks; ++b) {
    const int64_t r0 = b * kCellBlock, n = std::min(N, r0 + kCellBlock) - r0;
    float* g = gates[omp_get_thread_num()].data();
    const float* in = x ? x + r0 * In : nullptr;
    int64_t in_cols = In;
    for (int64_t l = 0; l < L; ++l) {
      float* hl = h.data() + (l * N + r0) * H;
      float* cl = c.data() + (l * N + r0) * H;
      if (l == 0 && mix) {  // the input product as a mixture of table rows, plus the bias
        const float* table = mix->table->data();
        for (int64_t r = 0; r < n; ++r) {
          float* gr = g + r * H4;
          std::copy(bias[0], bias[0] + H4, gr);
          const int32_t k0 = mix->begin[r0 + r], k1 = k0 + mix->count[r0 + r];
          for (int32_t k = k0; k < k1; ++k) {
            const float w = mix->weight[k];
            const float* t = table + static_cast<int64_t>(mix->index[k]) * H4;
            for (int64_t j = 0; j < H4; ++j) gr[j] += w * t[j];
          }
        }
      } else {
        for (int64_t r = 0; r < n; ++r) std::copy(bias[l], bias[l] + H4, g + r * H4);
        gemm(false, true, n, H4, in_cols, 1.0f, in, in_cols, wih[l], in_cols, 1.0f, g, H4);
      }
      gemm(false, true, n, H4, H, 1.0f, hl, H, whh[l], H, 1.0f, g, H4);
      lstm_cell_forward(hl, cl, nullptr, g, cl, n, H);
      in = hl;
      in_cols = H;
    }
    // Decoder and softmax over the top layer's h.
    float* pr = probs.data() + r0 * K;
    for (int64_t r = 0; r < n; ++r) std::copy(bd, bd + K, pr + r * K);
    gemm(false, true, n, K, H, 1.0f, in, H, wd, H, 1.0f, pr, K);
    for (int64_t r = 0; r < n; ++r) {
      float* row = pr + r * K;
      float mx = row[0];
      for (int64_t k = 1; k < K; ++k) mx = std::max(mx, row[k]);
      float z = 0;
      for (int64_t k = 0; k < K; ++k) z += (row[k] = std::exp(row[k] - mx));
      for (int64_t k = 0; k < K; ++k) row[k] /= z;
    }
  }
}

}  // namespace roctomap::nn
