#pragma once
// Weight files and training checkpoints (HDF5). The layout is in
// docs/weights-format.md: one float32 dataset per parameter at /params/<name>,
// with the parameter's exact shape, so h5py + PyTorch read it directly.
//
// Saving is atomic (temp file, fsync, rename): path holds the old file or the
// complete new one. Loading checks everything before it writes anything: on a
// WeightsError the store and the optimizer are unchanged.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "nn/optim.hpp"
#include "nn/params.hpp"

namespace roctomap::nn {

// Bumped when the layout changes so that an older reader would misread a file.
inline constexpr int kWeightsFormatVersion = 1;

struct WeightsMeta {
  std::string architecture;  // e.g. "pointnet/3-64-64-64-128-1024/1024-512-256/4"
  int format_version = kWeightsFormatVersion;
  std::vector<std::string> class_names;
  std::map<std::string, std::string> attributes;  // free-form, stored under /meta
};

// Every failure to read or write a weight file; the message names the file.
class WeightsError : public std::runtime_error {
 public:
  using runtime_error::runtime_error;
};

// Writes every parameter of the store and meta (meta.format_version is ignored:
// a file is always written as kWeightsFormatVersion).
void save_weights(const std::string& path, ParamStore& params, const WeightsMeta& meta);

// Fills the store, whose entries (names, shapes) are already registered. The
// file must have this format version, the expected architecture (when given),
// exactly the store's parameters with the same shapes, and a valid checksum.
WeightsMeta load_weights(const std::string& path, ParamStore& params, const std::string& expected_architecture = "");

// Reads the meta only (no parameter data, no checks beyond readability).
WeightsMeta read_weights_meta(const std::string& path);

// Training resume.
struct CheckpointInfo {
  WeightsMeta meta;
  int64_t epoch = 0;  // epochs completed
  int64_t optimizer_steps = 0;
  float lr = 0;
  std::string rng_state;                     // opaque text (std::mt19937_64 streamed with <<)
  std::map<std::string, std::string> extra;  // e.g. metrics history as JSON text
};

// A weight file plus /optimizer/<name> for every tensor of opt.state(), and the
// info fields. opt's own steps() and lr() are what is saved as
// optimizer_steps and lr; info.optimizer_steps and info.lr are ignored.
void save_checkpoint(const std::string& path, ParamStore& params, Optimizer& opt, const CheckpointInfo& info);

// Restores the parameters, the optimizer state, steps and lr, with the checks
// of load_weights plus the same for the optimizer state.
CheckpointInfo load_checkpoint(const std::string& path, ParamStore& params, Optimizer& opt,
                               const std::string& expected_architecture = "");

}  // namespace roctomap::nn
