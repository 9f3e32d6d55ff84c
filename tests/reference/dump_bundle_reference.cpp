// dump_bundle_reference: writes a deployment bundle of randomly initialised
// models and the runtime's outputs on it, for
// tests/python/test_bundle_reference.py to replay with tools/load_bundle.py.
//
//   dump_bundle_reference --out DIR
//
//   DIR/bundle.h5  write_bundle of PointNet and FusionLstm (fixed seed)
//   DIR/io.h5      a weight file (save_weights) holding, as /params/...:
//     fusion/x0, fusion/x1   [N, 256] observations of two consecutive scans
//     fusion/h, fusion/c     [2, N, 128] the cells' states before the first
//     fusion/probs0, probs1  [N, 4] FusionLstm::step's probabilities after each
//     fusion/h1, fusion/c1   [2, N, 128] the states after the second step
//     detector/points [P, 3], detector/segment [P] (float), detector/features
//     [S, 256], detector/probs [S, 4]: PointNet::infer
//   N = 300 spans two of the step's blocks of 256 cells.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "mapping/bundle.hpp"
#include "nn/rng.hpp"
#include "nn/weights_io.hpp"

namespace nn = roctomap::nn;
namespace mapping = roctomap::mapping;

namespace {

constexpr uint64_t kSeed = 20261213;
constexpr int64_t kCells = 300, kPoints = 240, kClusters = 3;

nn::Tensor uniform(const nn::Shape& shape, float lo, float hi, nn::Rng& rng) {
  nn::Tensor t = nn::Tensor::empty(shape);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = rng.uniform(lo, hi);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || std::strcmp(argv[1], "--out") != 0) {
    std::fprintf(stderr, "usage: %s --out DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path out(argv[2]);
  std::filesystem::create_directories(out);
  try {
    nn::Rng rng(kSeed);
    mapping::BundleContents b = mapping::BundleContents::with_default_models(true);
    b.detector->init(rng);
    b.fusion->init(rng);
    b.class_map_yaml = "learning_map:\n  10: car\ndefault: background\n";
    mapping::write_bundle((out / "bundle.h5").string(), b);

    std::vector<std::pair<std::string, nn::Tensor>> items;
    // Fusion: two steps of N cells. The observations are object features
    // (after a ReLU, so non-negative), the states those of cells mid-run.
    const nn::Tensor x0 = uniform({kCells, 256}, 0.0f, 1.5f, rng), x1 = uniform({kCells, 256}, 0.0f, 1.5f, rng);
    nn::Tensor h = uniform({2, kCells, 128}, -0.8f, 0.8f, rng), c = uniform({2, kCells, 128}, -2.0f, 2.0f, rng);
    items.emplace_back("fusion/x0", x0);
    items.emplace_back("fusion/x1", x1);
    items.emplace_back("fusion/h", h.clone());
    items.emplace_back("fusion/c", c.clone());
    nn::Tensor p0 = nn::Tensor::empty({kCells, 4}), p1 = nn::Tensor::empty({kCells, 4});
    b.fusion->step(x0, h, c, p0);
    b.fusion->step(x1, h, c, p1);
    items.emplace_back("fusion/probs0", p0);
    items.emplace_back("fusion/probs1", p1);
    items.emplace_back("fusion/h1", h);
    items.emplace_back("fusion/c1", c);

    // Detector: three clusters of centred points, in mixed order.
    const nn::Tensor points = uniform({kPoints, 3}, -1.0f, 1.0f, rng);
    std::vector<int32_t> segment(kPoints);
    std::vector<float> segment_f(kPoints);
    for (int64_t i = 0; i < kPoints; ++i) segment_f[i] = static_cast<float>(segment[i] = static_cast<int32_t>((i * 7) % kClusters));
    nn::Tensor features, probs;
    b.detector->infer(points, segment, kClusters, &features, &probs);
    items.emplace_back("detector/points", points);
    items.emplace_back("detector/segment", nn::Tensor::from(segment_f, {kPoints}));
    items.emplace_back("detector/features", features);
    items.emplace_back("detector/probs", probs);

    nn::ParamStore store;
    for (const auto& [name, t] : items) store.add(name, t.shape());
    for (size_t i = 0; i < items.size(); ++i) store.value(static_cast<int>(i)).copy_from(items[i].second);
    nn::WeightsMeta meta;
    meta.architecture = "bundle reference";
    meta.attributes = {{"seed", std::to_string(kSeed)}};
    nn::save_weights((out / "io.h5").string(), store, meta);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dump_bundle_reference: %s\n", e.what());
    return 1;
  }
  return 0;
}
