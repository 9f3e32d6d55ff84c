#include "nn/modules.hpp"

#include <cmath>

namespace roctomap::nn {

Var Binder::operator()(int param) const {
  if (tape != nullptr && grad_enabled()) return tape->param(*store, param);
  return Var(store->value(param));
}

void init_uniform(ParamStore& store, int param, float bound, Rng& rng) {
  Tensor v = store.value(param);
  for (int64_t i = 0; i < v.numel(); ++i) v.at(i) = rng.uniform(-bound, bound);
}

Linear::Linear(ParamStore& store, const std::string& prefix, int64_t in_, int64_t out_, bool with_bias)
    : in(in_), out(out_) {
  weight = store.add(prefix + "/weight", Shape{out, in});
  if (with_bias) bias = store.add(prefix + "/bias", Shape{out});
}

void Linear::init(ParamStore& store, Rng& rng) const {
  const float bound = 1.0f / std::sqrt(static_cast<float>(in));
  init_uniform(store, weight, bound, rng);
  if (bias >= 0) init_uniform(store, bias, bound, rng);
}

void Linear::init_relu(ParamStore& store, Rng& rng) const {
  init_uniform(store, weight, std::sqrt(6.0f / static_cast<float>(in)), rng);
  if (bias >= 0) store.value(bias).fill(0.0f);
}

Var Linear::operator()(const Binder& p, const Var& x, Activation act) const {
  return linear(x, p(weight), bias >= 0 ? p(bias) : Var(), act);
}

Mlp::Mlp(ParamStore& store, const std::string& prefix, const std::vector<int64_t>& sizes, bool relu_last_)
    : relu_last(relu_last_) {
  for (size_t i = 0; i + 1 < sizes.size(); ++i)
    layers.emplace_back(store, prefix + "/" + std::to_string(i), sizes[i], sizes[i + 1]);
}

void Mlp::init(ParamStore& store, Rng& rng) const {
  for (const Linear& l : layers) l.init(store, rng);
}

void Mlp::init_relu(ParamStore& store, Rng& rng) const {
  for (size_t i = 0; i < layers.size(); ++i) {
    if (i + 1 < layers.size() || relu_last)
      layers[i].init_relu(store, rng);
    else
      layers[i].init(store, rng);
  }
}

Var Mlp::operator()(const Binder& p, const Var& x) const {
  Var h = x;
  for (size_t i = 0; i < layers.size(); ++i) {
    const bool relu = i + 1 < layers.size() || relu_last;
    h = layers[i](p, h, relu ? Activation::Relu : Activation::None);
  }
  return h;
}

Lstm::Lstm(ParamStore& store, const std::string& prefix, int64_t input_, int64_t hidden_, int64_t layers)
    : input(input_), hidden(hidden_), num_layers(layers) {
  for (int64_t k = 0; k < layers; ++k) {
    const std::string l = "_l" + std::to_string(k);
    const int64_t in = k == 0 ? input : hidden;
    w_ih.push_back(store.add(prefix + "/weight_ih" + l, Shape{4 * hidden, in}));
    w_hh.push_back(store.add(prefix + "/weight_hh" + l, Shape{4 * hidden, hidden}));
    b_ih.push_back(store.add(prefix + "/bias_ih" + l, Shape{4 * hidden}));
    b_hh.push_back(store.add(prefix + "/bias_hh" + l, Shape{4 * hidden}));
  }
}

void Lstm::init(ParamStore& store, Rng& rng) const {
  const float bound = 1.0f / std::sqrt(static_cast<float>(hidden));
  for (int64_t k = 0; k < num_layers; ++k)
    for (int id : {w_ih[k], w_hh[k], b_ih[k], b_hh[k]}) init_uniform(store, id, bound, rng);
}

Lstm::State Lstm::zero_state(int64_t batch) const {
  State s;
  for (int64_t k = 0; k < num_layers; ++k) {
    s.h.push_back(Tensor::zeros(Shape{batch, hidden}));
    s.c.push_back(Tensor::zeros(Shape{batch, hidden}));
  }
  return s;
}

void Lstm::check_layers(const State& state) const {
  if (static_cast<int64_t>(state.h.size()) != num_layers || static_cast<int64_t>(state.c.size()) != num_layers)
    shape_error("Lstm", "state has " + std::to_string(state.h.size()) + " layers, the model " +
                            std::to_string(num_layers));
}

Var Lstm::operator()(const Binder& p, const Var& x, State& state, std::span<const uint8_t> step,
                     std::span<const uint8_t> reset) const {
  check_layers(state);
  Var h = x;
  for (int64_t k = 0; k < num_layers; ++k) {
    LstmSequence s = lstm_layer(h, LstmState{Var(state.h[k]), Var(state.c[k])}, p(w_ih[k]), p(w_hh[k]),
                                p(b_ih[k]), p(b_hh[k]), step, reset);
    state.h[k] = s.h_last;
    state.c[k] = s.c_last;
    h = s.output;
  }
  return h;
}

Var Lstm::packed(const Binder& p, const Var& x, std::span<const int64_t> batch_sizes, State& state,
                 std::span<const uint8_t> reset) const {
  check_layers(state);
  Var h = x;
  for (int64_t k = 0; k < num_layers; ++k) {
    LstmSequence s = lstm_layer_packed(h, batch_sizes, LstmState{Var(state.h[k]), Var(state.c[k])}, p(w_ih[k]),
                                       p(w_hh[k]), p(b_ih[k]), p(b_hh[k]), reset);
    state.h[k] = s.h_last;
    state.c[k] = s.c_last;
    h = s.output;
  }
  return h;
}

}  // namespace roctomap::nn
