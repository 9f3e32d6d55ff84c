#include "nn/models/pointnet.hpp"

#include <limits>

#include "nn/parallel.hpp"
#include "nn/segment.hpp"

namespace roctomap::nn {
namespace {

std::string join(const std::vector<int64_t>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i > 0) s += '-';
    s += std::to_string(v[i]);
  }
  return s;
}

constexpr int64_t kInferBlock = 512;  // points per block of the chunked point MLP

}  // namespace

PointNet::PointNet(ParamStore& store, const PointNetConfig& config)
    : store_(store),
      config_(config),
      point_mlp_(store, "point_mlp", config.point_mlp, true),
      object_mlp_(store, "object_mlp", config.object_mlp, true),
      classifier_(store, "classifier", config.object_mlp.back(), config.num_classes) {
  if (config.point_mlp.back() != config.object_mlp.front())
    shape_error("PointNet", "point MLP ends at " + std::to_string(config.point_mlp.back()) +
                                " but the object MLP starts at " + std::to_string(config.object_mlp.front()));
}

void PointNet::init(Rng& rng) {
  // He initialisation for the seven ReLU layers: with PyTorch's default the
  // activations (and the gradients back to the point MLP) shrink about
  // 0.4x a layer, and without batch normalisation the net barely moves from
  // its prior on a few hundred clusters.
  point_mlp_.init_relu(store_, rng);
  object_mlp_.init_relu(store_, rng);
  classifier_.init(store_, rng);
}

std::string PointNet::architecture() const {
  return "pointnet/" + join(config_.point_mlp) + "/" + join(config_.object_mlp) + "/" +
         std::to_string(config_.num_classes);
}

PointNet::Output PointNet::forward(Tape* tape, const Tensor& points, std::span<const int32_t> segment,
                                   int64_t S, float dropout_p, Rng* dropout_rng) const {
  const Binder p{&store_, tape};
  Var point_features = point_mlp_(p, Var(points));               // [N, 1024]
  Var pooled = segment_max(point_features, segment, S);          // [S, 1024] objectness pooling
  Var features = object_mlp_(p, pooled);                         // [S, 256]
  Var head = dropout_rng ? dropout(features, dropout_p, true, *dropout_rng) : features;
  Var logits = classifier_(p, head);                             // [S, classes]
  return {features, logits};
}

void PointNet::infer(const Tensor& points, std::span<const int32_t> segment, int64_t S,
                     Tensor* features, Tensor* probs) const {
  NoGrad no_grad;
  const Binder p{&store_, nullptr};
  const int64_t N = points.rows(), C = config_.point_mlp.back();
  if (static_cast<int64_t>(segment.size()) != N)
    shape_error("PointNet::infer", std::to_string(segment.size()) + " segment ids for " + std::to_string(N) + " points");
  Tensor pooled = Tensor::full(Shape{S, C}, -std::numeric_limits<float>::infinity());
  const int64_t nblocks = (N + kInferBlock - 1) / kInferBlock;
  // Each thread pools its blocks into its own buffer; the buffers are merged
  // with max, which is exact, so the result does not depend on the threads.
  const int threads = std::max<int64_t>(1, std::min<int64_t>(num_threads(), nblocks));
  std::vector<Tensor> partial(threads);
  partial[0] = pooled;
  for (int t = 1; t < threads; ++t) partial[t] = Tensor::full(Shape{S, C}, -std::numeric_limits<float>::infinity());
  for (int64_t r = 0; r < N; ++r)
    if (segment[r] >= S) shape_error("PointNet::infer", "segment id " + std::to_string(segment[r]) + " >= " + std::to_string(S));
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
  for (int64_t b = 0; b < nblocks; ++b) {
    const int64_t r0 = b * kInferBlock, r1 = std::min(N, r0 + kInferBlock);
    Var h = point_mlp_(p, Var(points.rows_view(r0, r1)));
    segment_max_update(partial[omp_get_thread_num()].data(), nullptr, h.value.data(), segment.data() + r0,
                       r1 - r0, C, S, r0);
  }
  float* out = pooled.data();
  for (int t = 1; t < threads; ++t)
    for (int64_t i = 0; i < S * C; ++i) out[i] = std::max(out[i], partial[t].data()[i]);
  for (int64_t i = 0; i < S * C; ++i)
    if (out[i] == -std::numeric_limits<float>::infinity()) out[i] = 0.0f;  // empty clusters
  Var f = object_mlp_(p, Var(pooled));
  *features = f.value;
  *probs = softmax(classifier_(p, f)).value;
}

}  // namespace roctomap::nn
