#pragma once
// The single-scan classifier of Fig. 3: a point MLP over every clustered point
// of a scan, objectness max-pooling per cluster, an object MLP and a linear
// classifier (softmax over the classes).
//   points [N, 3] --point_mlp 3-64-64-64-128-1024 (ReLU)--> [N, 1024]
//   --segment_max by cluster--> [S, 1024] --object_mlp 1024-512-256 (ReLU)-->
//   features [S, 256] --classifier 256-4--> logits [S, 4]
#include <span>
#include <string>
#include <vector>

#include "nn/modules.hpp"

namespace roctomap::nn {

struct PointNetConfig {
  std::vector<int64_t> point_mlp{3, 64, 64, 64, 128, 1024};
  std::vector<int64_t> object_mlp{1024, 512, 256};
  int64_t num_classes = 4;
};

class PointNet {
 public:
  PointNet(ParamStore& store, const PointNetConfig& config = {});
  void init(Rng& rng);
  // "pointnet/3-64-64-64-128-1024/1024-512-256/4": stored in weight files and
  // checked on load.
  std::string architecture() const;
  const PointNetConfig& config() const { return config_; }
  ParamStore& store() { return store_; }

  struct Output {
    Var features;  // [S, 256]: the object feature propagated to the cluster's points
    Var logits;    // [S, num_classes]
  };
  // points [N, 3] (already centred per cluster), segment [N] in [0, S).
  // With a dropout rng (training), inverted dropout with probability
  // `dropout` on the object feature before the classifier, as PointNet's
  // classification head does (its keep ratio 0.7); `features` stays undropped.
  Output forward(Tape* tape, const Tensor& points, std::span<const int32_t> segment, int64_t S,
                 float dropout = 0.0f, Rng* dropout_rng = nullptr) const;

  // Inference without a tape: the point MLP and the pooling run block by block,
  // so the [N, 1024] activations never exist at once. Writes features [S, 256]
  // and probabilities [S, num_classes] (softmax).
  void infer(const Tensor& points, std::span<const int32_t> segment, int64_t S, Tensor* features,
             Tensor* probs) const;

 private:
  ParamStore& store_;
  PointNetConfig config_;
  Mlp point_mlp_, object_mlp_;
  Linear classifier_;
};

}  // namespace roctomap::nn
