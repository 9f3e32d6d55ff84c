#pragma once
// The Recurrent-OctoMap fusion network (Sec. III-D): a two-layer LSTM whose
// weights are shared by every map cell, and a decoder from the top hidden
// state to the class scores:
//   state_t = LSTM(state_{t-1}, o_t),  prob = softmax(decoder(h_t))
#include <span>
#include <string>

#include "nn/modules.hpp"

namespace roctomap::nn {

struct FusionLstmConfig {
  int64_t input = 256;
  int64_t hidden = 128;
  int64_t num_layers = 2;
  int64_t num_classes = 4;
};

// The first layer's input products of N rows as mixtures of the rows of a
// table (FusionLstm::input_gates of R observations): row m's product is the
// sum of weight[k] * table[index[k]] over k in [begin[m], begin[m] + count[m]).
struct InputMixture {
  const Tensor* table = nullptr;  // [R, 4H]
  const int32_t* begin = nullptr;  // [N]
  const int32_t* count = nullptr;  // [N]
  const int32_t* index = nullptr;  // rows of table, each in [0, R)
  const float* weight = nullptr;
};

class FusionLstm {
 public:
  FusionLstm(ParamStore& store, const FusionLstmConfig& config = {});
  void init(Rng& rng);
  // "lstm/256-128x2/4"
  std::string architecture() const;
  const FusionLstmConfig& config() const { return config_; }
  const Lstm& lstm() const { return lstm_; }
  ParamStore& store() { return store_; }

  // Training: observations x [T, B, In] -> logits [T*B, classes]. `state` is
  // the carried state (truncated BPTT), replaced by the final one. Masks as in
  // lstm_layer (step: 0 = nap; reset: 1 = zero before the step).
  Var forward(Tape* tape, const Tensor& x, Lstm::State& state, std::span<const uint8_t> step = {},
              std::span<const uint8_t> reset = {}) const;
  // Training on a packed batch (Lstm::packed): x [P, In] -> logits [P, classes].
  Var forward_packed(Tape* tape, const Tensor& x, std::span<const int64_t> batch_sizes, Lstm::State& state,
                     std::span<const uint8_t> reset = {}) const;

  // Inference: one step for N cells at once. x [N, In] observations; h, c
  // [layers, N, H] states updated in place; probs [N, classes] written.
  // Runs in blocks of cells so the gate buffers stay in cache.
  void step(const Tensor& x, Tensor& h, Tensor& c, Tensor& probs) const;

  // The first layer's input product of R observations without its bias:
  // out [R, 4H] = x W_ih0^T, x [R, In]. It is linear in x, so the mean of
  // such rows is the product of the mean observation (up to rounding): the
  // map computes it once per detector row (cluster) and mixes the rows per
  // cell, instead of one product per cell.
  void input_gates(const Tensor& x, Tensor& out) const;
  // step() for N rows whose first input product is given as mixtures of
  // input_gates() rows, in place of the product of x.
  void step_from_mixture(int64_t N, const InputMixture& mix, Tensor& h, Tensor& c, Tensor& probs) const;

 private:
  // One of x [N, In] or mix (the other null).
  void step_rows(int64_t N, const float* x, const InputMixture* mix, Tensor& h, Tensor& c, Tensor& probs) const;

  ParamStore& store_;
  FusionLstmConfig config_;
  Lstm lstm_;
  Linear decoder_;
};

}  // namespace roctomap::nn
