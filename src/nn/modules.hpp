#pragma once
// Modules: parameter layouts plus forward functions. A module registers its
// parameters in a ParamStore (by name) and keeps their indices; a forward call
// takes a Binder that turns a parameter into a Var, recorded on a tape when
// training and a plain constant under inference.
#include <string>
#include <vector>

#include "nn/ops.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"

namespace roctomap::nn {

struct Binder {
  ParamStore* store = nullptr;
  Tape* tape = nullptr;  // null: inference, nothing recorded
  Var operator()(int param) const;
};

// PyTorch's default initialisation: weight and bias ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
void init_uniform(ParamStore& store, int param, float bound, Rng& rng);

// y = x W^T + b, W [out, in] (PyTorch's layout).
struct Linear {
  int64_t in = 0, out = 0;
  int weight = -1, bias = -1;
  Linear() = default;
  Linear(ParamStore& store, const std::string& prefix, int64_t in, int64_t out, bool with_bias = true);
  void init(ParamStore& store, Rng& rng) const;
  // He (Kaiming) uniform for a layer followed by ReLU: W ~ U(-sqrt(6/in), sqrt(6/in)),
  // b = 0, so activations keep their scale through a deep ReLU stack (PyTorch's
  // default shrinks them by about sqrt(1/6) a layer).
  void init_relu(ParamStore& store, Rng& rng) const;
  Var operator()(const Binder& p, const Var& x, Activation act = Activation::None) const;
};

// Linear layers with ReLU between them (and after the last when relu_last).
struct Mlp {
  std::vector<Linear> layers;
  bool relu_last = true;
  Mlp() = default;
  Mlp(ParamStore& store, const std::string& prefix, const std::vector<int64_t>& sizes, bool relu_last);
  void init(ParamStore& store, Rng& rng) const;
  // init_relu for the layers followed by ReLU, init for a last layer without.
  void init_relu(ParamStore& store, Rng& rng) const;
  Var operator()(const Binder& p, const Var& x) const;
};

// A multi-layer LSTM over sequences, PyTorch's nn.LSTM layout and names
// (weight_ih_l{k} [4H, In], weight_hh_l{k} [4H, H], bias_ih_l{k}, bias_hh_l{k}).
struct Lstm {
  int64_t input = 0, hidden = 0, num_layers = 0;
  std::vector<int> w_ih, w_hh, b_ih, b_hh;
  Lstm() = default;
  Lstm(ParamStore& store, const std::string& prefix, int64_t input, int64_t hidden, int64_t num_layers);
  void init(ParamStore& store, Rng& rng) const;

  // State per layer, [B, H] each: the carried state of truncated BPTT.
  struct State {
    std::vector<Tensor> h, c;
  };
  State zero_state(int64_t batch) const;

  // x [T, B, In] -> top layer's h for every step [T, B, H]. `state` is read as
  // the initial state and replaced by the final one (detached). Masks as in
  // lstm_layer: step [T*B] (0 = nap), reset [T*B] (1 = zero before the step).
  Var operator()(const Binder& p, const Var& x, State& state, std::span<const uint8_t> step = {},
                 std::span<const uint8_t> reset = {}) const;
  // The same over a packed batch (lstm_layer_packed): x [P, In] -> top
  // layer's h [P, H]; state [B, H] per layer, row b replaced by its state
  // after its last step.
  Var packed(const Binder& p, const Var& x, std::span<const int64_t> batch_sizes, State& state,
             std::span<const uint8_t> reset = {}) const;

 private:
  // A shape error unless the state has one h and one c per layer.
  void check_layers(const State& state) const;
};

}  // namespace roctomap::nn
