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

 private:
  ParamStore& store_;
  FusionLstmConfig config_;
  Lstm lstm_;
  Linear decoder_;
};

}  // namespace roctomap::nn
