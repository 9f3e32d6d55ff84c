// Weight files and checkpoints (src/nn/weights_io.hpp), structure-aware: the
// file follows docs/weights-format.md for a small two-layer model, with every
// attribute and dataset mutated (see hdf5_builder.hpp). The loader's checks do
// not depend on the model's size.
#include <random>
#include <sstream>

#include "fuzz_common.hpp"
#include "hdf5_builder.hpp"
#include "nn/modules.hpp"
#include "nn/optim.hpp"
#include "nn/weights_io.hpp"

namespace {

using roctomap::fuzz::H5Item;

std::vector<H5Item> schema(const roctomap::nn::ParamStore& store) {
  std::vector<H5Item> s;
  std::vector<std::string> names;
  for (const auto& e : store.entries()) {
    names.push_back(e.name);
    s.push_back({"/params/" + e.name, "", H5Item::kDataset, 0, 0, {}, e.shape.vec()});
  }
  std::ostringstream rng;
  rng << std::mt19937_64(7);
  s.push_back({"/", "format_version", H5Item::kInt, roctomap::nn::kWeightsFormatVersion});
  s.push_back({"/", "architecture", H5Item::kString, 0, 0, {"mlp/3-4-2"}});
  s.push_back({"/", "class_names", H5Item::kStrings, 0, 0, {"a", "b"}});
  s.push_back({"/meta", "model", H5Item::kString, 0, 0, {"detector"}});
  s.push_back({"/params", "names", H5Item::kStrings, 0, 0, names});
  s.push_back({"/", "checksum", H5Item::kChecksum, 0, 0, {}, {}, "/params", "names"});
  // Checkpoint
  for (const char* n : {"exp_avg", "exp_avg_sq"})
    s.push_back({std::string("/optimizer/") + n, "", H5Item::kDataset, 0, 0, {}, {store.numel()}});
  s.push_back({"/optimizer", "names", H5Item::kStrings, 0, 0, {"exp_avg", "exp_avg_sq"}});
  s.push_back({"/", "optimizer_checksum", H5Item::kChecksum, 0, 0, {}, {}, "/optimizer", "names"});
  s.push_back({"/", "epoch", H5Item::kInt, 3});
  s.push_back({"/", "optimizer_steps", H5Item::kInt, 30});
  s.push_back({"/", "lr", H5Item::kFloat, 0, 0.001});
  s.push_back({"/", "rng_state", H5Item::kString, 0, 0, {rng.str()}});
  s.push_back({"/extra", "history", H5Item::kString, 0, 0, {"[]"}});
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  static const std::string path = fuzz::temp_file(".h5");
  nn::ParamStore store;
  nn::Mlp mlp(store, "mlp", {3, 4, 2}, false);
  (void)mlp;
  static const std::vector<H5Item> items = schema(store);
  FuzzedDataProvider fdp(data, size);
  fuzz::build_hdf5(path, items, fdp);
  fuzz::expect_refusal_only<nn::WeightsError>([&] { (void)nn::load_weights(path, store, ""); });
  fuzz::expect_refusal_only<nn::WeightsError>([&] { (void)nn::load_weights(path, store, "mlp/3-4-2"); });
  fuzz::expect_refusal_only<nn::WeightsError>([&] { (void)nn::read_weights_meta(path); });
  nn::Adam adam(store, nn::AdamOptions{});
  fuzz::expect_refusal_only<nn::WeightsError>([&] { (void)nn::load_checkpoint(path, store, adam, ""); });
  return 0;
}
