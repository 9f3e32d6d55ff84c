#include "nn/weights_io.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cstdio>
#include <functional>
#include <set>

#include "core/hash.hpp"
#include "core/hdf5_io.hpp"

namespace roctomap::nn {
namespace {

static_assert(std::endian::native == std::endian::little, "the checksum is defined over little-endian float32 bytes");

// HDF5 plumbing: core/hdf5_io.hpp. Its core::Hdf5Error leaves the public
// functions as WeightsError (same message).
using core::Hdf5File;

// A parameter name is a relative HDF5 path: non-empty components, no "." or "..".
void check_name(const Hdf5File& f, const std::string& kind, const std::string& name) {
  bool ok = !name.empty() && name.front() != '/' && name.back() != '/';
  for (size_t b = 0; ok && b <= name.size();) {
    const size_t e = std::min(name.find('/', b), name.size());
    const std::string part = name.substr(b, e - b);
    ok = !part.empty() && part != "." && part != "..";
    b = e + 1;
  }
  if (!ok) f.fail(kind + " name '" + name + "' is not a valid path (empty, '.' or '..' component)");
}

// ---------------------------------------------------------------- checksum

// 64-bit FNV-1a (core/hash.hpp) over the float32 bytes.
struct Fnv1a {
  uint64_t h = core::kFnvOffset;
  void add(const float* p, int64_t n) { h = core::fnv1a(p, static_cast<size_t>(n) * sizeof(float), h); }
};

std::string hex(uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// ---------------------------------------------------------------- writing

struct NamedView {
  std::string name;
  Tensor tensor;
};

// group/<name> as float32 datasets (slashes in a name make nested groups), the
// group's `names` attribute in this order, and the checksum as a root attribute.
void write_tensors(const Hdf5File& f, const std::string& group, const std::string& kind,
                   const std::vector<NamedView>& tensors, const std::string& checksum_attr) {
  core::create_group(f, group);
  std::set<std::string> all;
  for (const auto& t : tensors) {
    check_name(f, kind, t.name);
    all.insert(t.name);
  }
  for (const auto& name : all)  // "a" and "a/b": a dataset cannot also be a group
    for (size_t slash = name.find('/'); slash != std::string::npos; slash = name.find('/', slash + 1))
      if (all.count(name.substr(0, slash)))
        f.fail(kind + " '" + name + "' lies below " + kind + " '" + name.substr(0, slash) +
               "': a dataset cannot also be a group");
  Fnv1a sum;
  std::vector<std::string> names;
  for (const auto& [name, t] : tensors) {
    core::write_dataset(f, group + "/" + name, core::dims_of(t.shape().vec()), t.data());
    sum.add(t.data(), t.numel());
    names.push_back(name);
  }
  core::write_attr_strings(f, group, "names", names);
  core::write_attr_u64(f, "/", checksum_attr, sum.h);
}

std::vector<NamedView> param_views(ParamStore& params) {
  std::vector<NamedView> v;
  for (int i = 0; i < params.size(); ++i) v.push_back({params.entry(i).name, params.value(i)});
  return v;
}

void write_weights_body(const Hdf5File& f, ParamStore& params, const WeightsMeta& meta) {
  core::write_attr_i32(f, "/", "format_version", kWeightsFormatVersion);
  core::write_attr_string(f, "/", "architecture", meta.architecture);
  core::write_attr_strings(f, "/", "class_names", meta.class_names);
  core::write_string_attrs(f, "/meta", meta.attributes);
  write_tensors(f, "/params", "parameter", param_views(params), "checksum");
}

// Writes through `body` atomically; every failure is a WeightsError.
void write_weights_file(const std::string& path, const std::function<void(const Hdf5File&)>& body) {
  try {
    core::write_file(path, body);
  } catch (const std::runtime_error& e) {  // core::Hdf5Error and the atomic write's errors
    throw WeightsError(e.what());
  }
}

// ---------------------------------------------------------------- reading

WeightsMeta read_meta(const Hdf5File& f) {
  WeightsMeta m;
  if (!core::has_attr(f, "/", "format_version")) f.fail("missing attribute 'format_version' (not a weight file)");
  const int64_t version = core::read_attr_int(f, "/", "format_version");
  if (version < INT_MIN || version > INT_MAX) f.fail("format_version " + std::to_string(version) + " is out of range");
  m.format_version = static_cast<int>(version);
  m.architecture = core::read_attr_string(f, "/", "architecture");
  if (core::has_attr(f, "/", "class_names")) m.class_names = core::read_attr_strings(f, "/", "class_names");
  m.attributes = core::read_string_attrs(f, "/meta");
  return m;
}

void check_meta(const Hdf5File& f, const WeightsMeta& m, const std::string& expected_architecture) {
  if (m.format_version != kWeightsFormatVersion)
    f.fail("format_version: expected " + std::to_string(kWeightsFormatVersion) + ", found " +
           std::to_string(m.format_version));
  if (!expected_architecture.empty() && m.architecture != expected_architecture)
    f.fail("architecture: expected '" + expected_architecture + "', found '" + m.architecture + "'");
}

struct Expected {
  std::string name;
  Shape shape;
};

// Reads group/<name> for every wanted tensor (float32, same shape), checks that
// the group holds nothing else, and verifies the root checksum attribute, which
// covers the tensors in the order of the group's `names` attribute. Returns the
// data in `want` order.
std::vector<std::vector<float>> read_tensors(const Hdf5File& f, const std::string& group, const std::string& kind,
                                             const std::vector<Expected>& want, const std::string& checksum_attr) {
  if (!core::link_exists(f, group))
    f.fail("missing group " + group + (group == "/optimizer" ? " (a weight file, not a checkpoint?)" : ""));
  std::vector<core::Dataset> datasets;
  std::set<std::string> wanted;
  for (const auto& w : want) {
    const std::string dpath = group + "/" + w.name;
    if (!core::link_exists(f, dpath)) f.fail("missing " + kind + " '" + w.name + "' (no dataset " + dpath + ")");
    datasets.push_back(core::open_dataset(f, dpath, core::Elem::kF32, core::dims_of(w.shape.vec())));
    wanted.insert(w.name);
  }
  std::string extra;
  for (const auto& name : core::list_non_groups(f, group))
    if (!wanted.count(name)) extra += (extra.empty() ? "'" : ", '") + name + "'";
  if (!extra.empty()) f.fail("extra " + kind + " in file, not in the model: " + extra + " (under " + group + ")");

  std::vector<std::vector<float>> data(want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    data[i].resize(static_cast<size_t>(want[i].shape.numel()));
    core::read_all(f, datasets[i], data[i].data());
  }

  // Checksum, in the order the writer used.
  const auto order = core::read_attr_strings(f, group, "names");
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < want.size(); ++i) index[want[i].name] = i;
  std::set<std::string> seen;
  Fnv1a sum;
  for (const auto& name : order) {
    const auto it = index.find(name);
    if (it == index.end() || !seen.insert(name).second)
      f.fail("attribute 'names' of " + group + ": lists '" + name + "', which is not one dataset of the group");
    sum.add(data[it->second].data(), static_cast<int64_t>(data[it->second].size()));
  }
  if (seen.size() != want.size()) f.fail("attribute 'names' of " + group + ": does not list every dataset of the group");
  const uint64_t stored = core::read_attr_u64(f, "/", checksum_attr);
  if (stored != sum.h)
    f.fail("checksum mismatch: file is corrupt (" + group + ": stored " + hex(stored) + ", computed " + hex(sum.h) + ")");
  return data;
}

std::vector<Expected> expected_params(const ParamStore& params) {
  std::vector<Expected> v;
  for (const auto& e : params.entries()) v.push_back({e.name, e.shape});
  return v;
}

void copy_into(const std::vector<float>& src, Tensor dst) { std::copy(src.begin(), src.end(), dst.data()); }

}  // namespace

// ---------------------------------------------------------------- public API

void save_weights(const std::string& path, ParamStore& params, const WeightsMeta& meta) {
  write_weights_file(path, [&](const Hdf5File& f) { write_weights_body(f, params, meta); });
}

WeightsMeta read_weights_meta(const std::string& path) {
  core::QuietHdf5 quiet;
  return core::rethrow_as<WeightsError>([&] { return read_meta(core::open_file(path)); });
}

WeightsMeta load_weights(const std::string& path, ParamStore& params, const std::string& expected_architecture) {
  core::QuietHdf5 quiet;
  return core::rethrow_as<WeightsError>([&] {
    const Hdf5File f = core::open_file(path);
    WeightsMeta meta = read_meta(f);
    check_meta(f, meta, expected_architecture);
    const auto data = read_tensors(f, "/params", "parameter", expected_params(params), "checksum");
    for (int i = 0; i < params.size(); ++i) copy_into(data[i], params.value(i));
    return meta;
  });
}

void save_checkpoint(const std::string& path, ParamStore& params, Optimizer& opt, const CheckpointInfo& info) {
  write_weights_file(path, [&](const Hdf5File& f) {
    write_weights_body(f, params, info.meta);
    std::vector<NamedView> state;
    for (auto& s : opt.state()) state.push_back({s.name, s.tensor});
    write_tensors(f, "/optimizer", "optimizer state", state, "optimizer_checksum");
    core::write_attr_i64(f, "/", "epoch", info.epoch);
    core::write_attr_i64(f, "/", "optimizer_steps", opt.steps());
    core::write_attr_f32(f, "/", "lr", opt.lr());
    core::write_attr_string(f, "/", "rng_state", info.rng_state);
    core::write_string_attrs(f, "/extra", info.extra);
  });
}

CheckpointInfo load_checkpoint(const std::string& path, ParamStore& params, Optimizer& opt,
                               const std::string& expected_architecture) {
  core::QuietHdf5 quiet;
  return core::rethrow_as<WeightsError>([&] {
    const Hdf5File f = core::open_file(path);
    CheckpointInfo info;
    info.meta = read_meta(f);
    check_meta(f, info.meta, expected_architecture);
    const auto data = read_tensors(f, "/params", "parameter", expected_params(params), "checksum");
    const auto state = opt.state();
    std::vector<Expected> want_state;
    for (const auto& s : state) want_state.push_back({s.name, s.tensor.shape()});
    const auto state_data = read_tensors(f, "/optimizer", "optimizer state", want_state, "optimizer_checksum");
    info.epoch = core::read_attr_int(f, "/", "epoch");
    info.optimizer_steps = core::read_attr_int(f, "/", "optimizer_steps");
    info.lr = core::read_attr_f32(f, "/", "lr");
    info.rng_state = core::read_attr_string(f, "/", "rng_state");
    info.extra = core::read_string_attrs(f, "/extra");

    // Everything is checked: now restore.
    for (int i = 0; i < params.size(); ++i) copy_into(data[i], params.value(i));
    for (size_t i = 0; i < state.size(); ++i) copy_into(state_data[i], state[i].tensor);
    opt.set_steps(info.optimizer_steps);
    opt.set_lr(info.lr);
    return info;
  });
}

}  // namespace roctomap::nn
