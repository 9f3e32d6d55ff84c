// dump_reference: writes the models, inputs and results that
// tests/python/test_torch_reference.py replays in PyTorch.
//
//   dump_reference --out DIR
//
// With a fixed seed it builds PointNet and the fusion LSTM with their default
// configurations, runs forward, the cross-entropy loss, backward and one Adam
// step, and writes
//   DIR/pointnet.h5, DIR/lstm.h5       the initial weights (save_weights)
//   DIR/pointnet_io.h5, DIR/lstm_io.h5 everything else, in the same format:
//     inputs/...   the model inputs, targets and masks (integers stored as float)
//     outputs/...  activations, logits and the loss
//     grads/<p>    d loss / d p for every parameter p
//     adam/<p>     p after one Adam step on those gradients
//   with the scalar settings (ignore index, Adam's hyper-parameters) as /meta
//   attributes.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "nn/models/fusion_lstm.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/optim.hpp"
#include "nn/segment.hpp"
#include "nn/weights_io.hpp"

namespace nn = roctomap::nn;

namespace {

constexpr uint64_t kSeed = 20240607;
constexpr int32_t kIgnore = -1;  // the project's "do not care" label
const std::vector<float> kClassWeights{0.5f, 2.0f, 1.0f, 1.5f};
const std::vector<std::string> kClassNames{"background", "car", "pedestrian", "cyclist"};
constexpr float kAdamLr = 1e-3f;

// Named tensors written as one file through save_weights.
class Bundle {
 public:
  void put(const std::string& name, const nn::Tensor& t) { items_.emplace_back(name, t.clone()); }
  template <class T>
  void put_ints(const std::string& name, const std::vector<T>& v, const nn::Shape& shape) {
    std::vector<float> f(v.begin(), v.end());
    put(name, nn::Tensor::from(f, shape));
  }
  void put_params(const std::string& prefix, nn::ParamStore& store, bool grads) {
    for (int i = 0; i < store.size(); ++i)
      put(prefix + "/" + store.entry(i).name, grads ? store.grad(i) : store.value(i));
  }
  void save(const std::string& path, const nn::WeightsMeta& meta) const {
    nn::ParamStore store;
    for (const auto& [name, t] : items_) store.add(name, t.shape());
    for (size_t i = 0; i < items_.size(); ++i) store.value(static_cast<int>(i)).copy_from(items_[i].second);
    nn::save_weights(path, store, meta);
  }

 private:
  std::vector<std::pair<std::string, nn::Tensor>> items_;
};

nn::Tensor normal(const nn::Shape& shape, float sigma, nn::Rng& rng) {
  nn::Tensor t = nn::Tensor::empty(shape);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = sigma * rng.normal();
  return t;
}

nn::NllOptions loss_options() {
  nn::NllOptions opt;
  opt.ignore_index = kIgnore;
  opt.class_weights = kClassWeights;
  return opt;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

nn::WeightsMeta io_meta(const std::string& what) {
  nn::WeightsMeta meta;
  meta.architecture = what;
  meta.class_names = kClassNames;
  const nn::AdamOptions adam;
  meta.attributes = {{"ignore_index", std::to_string(kIgnore)},
                     {"adam_lr", num(kAdamLr)},
                     {"adam_beta1", num(adam.beta1)},
                     {"adam_beta2", num(adam.beta2)},
                     {"adam_eps", num(adam.eps)},
                     {"seed", std::to_string(kSeed)}};
  return meta;
}

void adam_step(Bundle& io, nn::ParamStore& store) {
  nn::AdamOptions opt;
  opt.lr = kAdamLr;
  nn::Adam adam(store, opt);
  adam.step();
  io.put_params("adam", store, false);
}

// The point MLP's activations [N, 1024] and, per (cluster, channel), the row
// that the objectness max-pool takes, computed with the engine's own kernel.
// Rows whose values agree to within float32 rounding are common among 600 x
// 1024 activations, and a reference run may order such a near-tie the other
// way; the reference pools at these rows and checks separately that they hold
// the maximum.
std::pair<nn::Tensor, std::vector<int32_t>> point_features_and_argmax(nn::ParamStore& store,
                                                                      const nn::PointNetConfig& cfg,
                                                                      const nn::Tensor& points,
                                                                      const std::vector<int32_t>& segment,
                                                                      int64_t S) {
  nn::NoGrad no_grad;
  nn::Var h(points);
  for (size_t i = 0; i + 1 < cfg.point_mlp.size(); ++i) {
    const std::string l = "point_mlp/" + std::to_string(i);
    h = nn::linear(h, nn::Var(store.value(store.find(l + "/weight"))),
                   nn::Var(store.value(store.find(l + "/bias"))), nn::Activation::Relu);
  }
  const int64_t N = h.value.rows(), C = h.value.cols();
  std::vector<float> pooled(S * C, -std::numeric_limits<float>::infinity());
  std::vector<int32_t> argmax(S * C, -1);
  nn::segment_max_update(pooled.data(), argmax.data(), h.value.data(), segment.data(), N, C, S, 0);
  return {h.value, argmax};
}

void dump_pointnet(const std::filesystem::path& out) {
  nn::Rng rng(kSeed);
  nn::ParamStore store;
  nn::PointNet net(store);
  net.init(rng);
  nn::WeightsMeta meta;
  meta.architecture = net.architecture();
  meta.class_names = kClassNames;
  nn::save_weights((out / "pointnet.h5").string(), store, meta);

  // 600 points in 6 clusters of different sizes and spreads, in shuffled order
  // so that a cluster's rows are not contiguous.
  const std::vector<int64_t> sizes{40, 180, 25, 150, 95, 110};
  const int64_t S = static_cast<int64_t>(sizes.size());
  std::vector<int32_t> segment;
  for (int64_t s = 0; s < S; ++s) segment.insert(segment.end(), sizes[s], static_cast<int32_t>(s));
  for (size_t i = segment.size(); i > 1; --i) std::swap(segment[i - 1], segment[rng.below(i)]);
  const int64_t N = static_cast<int64_t>(segment.size());
  nn::Tensor points = nn::Tensor::empty(nn::Shape{N, 3});
  for (int64_t r = 0; r < N; ++r) {
    const float spread = 0.3f + 0.4f * static_cast<float>(segment[r]);  // metres, centred per cluster
    for (int k = 0; k < 3; ++k) points.at(r * 3 + k) = spread * rng.normal();
  }
  std::vector<int32_t> targets(S);
  for (auto& t : targets) t = static_cast<int32_t>(rng.below(4));
  targets[2] = kIgnore;

  // Forward, loss (Eq. 5), backward.
  nn::Tape tape;
  store.zero_grad();
  const nn::PointNet::Output y = net.forward(&tape, points, segment, S);
  const nn::Var loss = nn::cross_entropy(y.logits, targets, loss_options());
  tape.backward(loss);

  auto [point_features, argmax] = point_features_and_argmax(store, net.config(), points, segment, S);

  Bundle io;
  io.put("inputs/points", points);
  io.put_ints("inputs/segment", segment, nn::Shape{N});
  io.put_ints("inputs/targets", targets, nn::Shape{S});
  io.put("inputs/class_weights", nn::Tensor::from(kClassWeights, nn::Shape{4}));
  io.put("outputs/point_features", point_features);
  io.put_ints("outputs/pool_argmax", argmax, nn::Shape{S, point_features.cols()});
  io.put("outputs/features", y.features.value);
  io.put("outputs/logits", y.logits.value);
  io.put("outputs/loss", loss.value);
  io.put_params("grads", store, true);
  adam_step(io, store);
  io.save((out / "pointnet_io.h5").string(), io_meta(net.architecture()));
  std::printf("pointnet: %lld points, %lld clusters, loss %.6f\n", static_cast<long long>(N),
              static_cast<long long>(S), loss.value.at(0));
}

void dump_lstm(const std::filesystem::path& out) {
  nn::Rng rng(kSeed + 1);
  nn::ParamStore store;
  nn::FusionLstm net(store);
  net.init(rng);
  nn::WeightsMeta meta;
  meta.architecture = net.architecture();
  meta.class_names = kClassNames;
  nn::save_weights((out / "lstm.h5").string(), store, meta);

  const nn::FusionLstmConfig& cfg = net.config();
  const int64_t T = 7, B = 5, L = cfg.num_layers, H = cfg.hidden;
  const nn::Tensor x = normal(nn::Shape{T, B, cfg.input}, 1.0f, rng);
  // A carried (non-zero) initial state, as in truncated BPTT.
  const nn::Tensor h0 = normal(nn::Shape{L, B, H}, 0.3f, rng);
  const nn::Tensor c0 = normal(nn::Shape{L, B, H}, 0.3f, rng);
  auto initial_state = [&] {
    nn::Lstm::State s;
    for (int64_t l = 0; l < L; ++l) {
      s.h.push_back(h0.rows_view(l, l + 1).reshape(nn::Shape{B, H}).clone());
      s.c.push_back(c0.rows_view(l, l + 1).reshape(nn::Shape{B, H}).clone());
    }
    return s;
  };

  // Masks [T*B], index t * B + b. Row 0 always steps; row 1 naps at t = 2, 3;
  // row 2 naps at the first and the last step (so its final state is carried);
  // row 3 is reset before t = 4; row 4 naps at t = 1 and is reset while napping
  // at t = 5 (its output there is the zero state).
  std::vector<uint8_t> step(T * B, 1), reset(T * B, 0);
  using TB = std::pair<int64_t, int64_t>;
  for (const TB& tb : {TB{2, 1}, TB{3, 1}, TB{0, 2}, TB{6, 2}, TB{1, 4}, TB{5, 4}}) step[tb.first * B + tb.second] = 0;
  for (const TB& tb : {TB{4, 3}, TB{5, 4}}) reset[tb.first * B + tb.second] = 1;
  std::vector<int32_t> targets(T * B);
  for (auto& t : targets) t = static_cast<int32_t>(rng.below(4));
  for (int64_t i : {3, 11, 12, 26}) targets[i] = kIgnore;

  nn::Tape tape;
  store.zero_grad();
  nn::Lstm::State state = initial_state();
  const nn::Var logits = net.forward(&tape, x, state, step, reset);  // [T*B, classes]
  const nn::Var loss = nn::cross_entropy(logits, targets, loss_options());
  tape.backward(loss);

  // The top layer's h for every step, from the same forward without a tape.
  nn::Lstm::State s2 = initial_state();
  const nn::Var hidden = net.lstm()(nn::Binder{&store, nullptr}, nn::Var(x), s2, step, reset);
  nn::Tensor h_last = nn::Tensor::empty(nn::Shape{L, B, H}), c_last = nn::Tensor::empty(nn::Shape{L, B, H});
  for (int64_t l = 0; l < L; ++l) {
    h_last.rows_view(l, l + 1).copy_from(state.h[l]);
    c_last.rows_view(l, l + 1).copy_from(state.c[l]);
  }

  Bundle io;
  io.put("inputs/x", x);
  io.put("inputs/h0", h0);
  io.put("inputs/c0", c0);
  io.put_ints("inputs/step", step, nn::Shape{T, B});
  io.put_ints("inputs/reset", reset, nn::Shape{T, B});
  io.put_ints("inputs/targets", targets, nn::Shape{T * B});
  io.put("inputs/class_weights", nn::Tensor::from(kClassWeights, nn::Shape{4}));
  io.put("outputs/hidden", hidden.value);
  io.put("outputs/h_last", h_last);
  io.put("outputs/c_last", c_last);
  io.put("outputs/logits", logits.value);
  io.put("outputs/loss", loss.value);
  io.put_params("grads", store, true);
  adam_step(io, store);
  io.save((out / "lstm_io.h5").string(), io_meta(net.architecture()));
  std::printf("lstm: T=%lld B=%lld, loss %.6f\n", static_cast<long long>(T), static_cast<long long>(B),
              loss.value.at(0));
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else {
      out.clear();
      break;
    }
  }
  if (out.empty()) {
    std::fprintf(stderr, "usage: %s --out DIR\n", argv[0]);
    return 2;
  }
  try {
    std::filesystem::create_directories(out);
    dump_pointnet(out);
    dump_lstm(out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dump_reference: %s\n", e.what());
    return 1;
  }
  return 0;
}
