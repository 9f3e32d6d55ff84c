// Weight files and checkpoints: bit-exact round trips, every kind of mismatch
// and damage named in the error, atomic saves, and a cross-check with h5py.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>

#include "core/atomic_file.hpp"
#include "nn/optim.hpp"
#include "nn/rng.hpp"
#include "nn/weights_io.hpp"
#include "common/temp_dir_test.hpp"

namespace fs = std::filesystem;
using namespace roctomap::nn;
using namespace roctomap::core;  // the atomic writes under the weight files

namespace {

const char* kArch = "pointnet/3-64/64-4/4";

struct ParamSpec {
  std::string name;
  Shape shape;
};

std::vector<ParamSpec> default_specs() {
  return {{"point_mlp/0/weight", Shape{64, 3}},  // [out, in], as torch.nn.Linear
          {"point_mlp/0/bias", Shape{64}},
          {"head/weight", Shape{4, 64}},
          {"head/bias", Shape{4}}};
}

// Registers specs; values seeded normal, or all `fill` when given.
void build(ParamStore& s, const std::vector<ParamSpec>& specs, uint64_t seed, const float* fill = nullptr) {
  for (const auto& p : specs) s.add(p.name, p.shape);
  Rng rng(seed);
  Tensor v = s.flat_values();
  for (int64_t i = 0; i < v.numel(); ++i) v.at(i) = fill ? *fill : rng.normal();
}

WeightsMeta default_meta() {
  WeightsMeta m;
  m.architecture = kArch;
  m.class_names = {"background", "chair", "table", "sofa"};
  m.attributes = {{"dataset", "scannet"}, {"trained_by", "roctomap train"}, {"notes", "line one\nline two"}};
  return m;
}

bool same_bits(const Tensor& a, const Tensor& b) {
  return a.numel() == b.numel() && std::memcmp(a.data(), b.data(), sizeof(float) * a.numel()) == 0;
}

// Every parameter (the flat buffer's alignment padding is not saved).
bool same_params(ParamStore& a, ParamStore& b) {
  if (a.size() != b.size()) return false;
  for (int i = 0; i < a.size(); ++i)
    if (!same_bits(a.value(i), b.value(i))) return false;
  return true;
}

// Runs fn, expects a WeightsError whose message holds every one of `parts`.
void expect_error(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "no WeightsError thrown";
  } catch (const WeightsError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Edits a file with the HDF5 API directly (as a damaged or foreign writer would).
void edit_file(const std::string& path, const std::function<void(hid_t)>& fn) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  fn(f);
  ASSERT_GE(H5Fclose(f), 0);
}

// Replaces dataset `name` with one of the given type and dims.
void replace_dataset(hid_t f, const std::string& name, hid_t type, const std::vector<hsize_t>& dims) {
  ASSERT_GE(H5Ldelete(f, name.c_str(), H5P_DEFAULT), 0);
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dclose(d);
  H5Sclose(space);
}

std::vector<hsize_t> file_dims(const std::string& path, const std::string& name) {
  std::vector<hsize_t> dims;
  edit_file(path, [&](hid_t f) {
    const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    const hid_t s = H5Dget_space(d);
    dims.resize(static_cast<size_t>(H5Sget_simple_extent_ndims(s)));
    H5Sget_simple_extent_dims(s, dims.data(), nullptr);
    H5Sclose(s);
    H5Dclose(d);
  });
  return dims;
}

class WeightsIo : public roctomap::testing::TempDirTest {
 protected:
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

}  // namespace

TEST_F(WeightsIo, RoundTripIsBitExact) {
  ParamStore a;
  build(a, default_specs(), 1);
  // Values that a lossy path would change.
  Tensor hb = a.value(a.find("head/bias"));
  hb.at(0) = -0.0f;
  hb.at(1) = 1e-40f;  // subnormal
  hb.at(2) = std::numeric_limits<float>::infinity();
  hb.at(3) = std::numeric_limits<float>::quiet_NaN();
  const std::string path = file("w.h5");
  save_weights(path, a, default_meta());
  EXPECT_EQ(listing(), std::vector<std::string>{"w.h5"});  // no temp file left

  ParamStore b;
  build(b, default_specs(), 2);
  const WeightsMeta m = load_weights(path, b, kArch);
  for (int i = 0; i < a.size(); ++i) EXPECT_TRUE(same_bits(a.value(i), b.value(i))) << a.entry(i).name;
  const WeightsMeta want = default_meta();
  EXPECT_EQ(m.architecture, want.architecture);
  EXPECT_EQ(m.format_version, kWeightsFormatVersion);
  EXPECT_EQ(m.class_names, want.class_names);
  EXPECT_EQ(m.attributes, want.attributes);

  const WeightsMeta only = read_weights_meta(path);
  EXPECT_EQ(only.architecture, want.architecture);
  EXPECT_EQ(only.class_names, want.class_names);
  EXPECT_EQ(only.attributes, want.attributes);

  // PyTorch layout: a bias is 1-D, a linear weight [out, in].
  EXPECT_EQ(file_dims(path, "/params/point_mlp/0/bias"), (std::vector<hsize_t>{64}));
  EXPECT_EQ(file_dims(path, "/params/point_mlp/0/weight"), (std::vector<hsize_t>{64, 3}));
}

TEST_F(WeightsIo, EmptyMetaRoundTrips) {
  ParamStore a, b;
  build(a, default_specs(), 1);
  build(b, default_specs(), 2);
  WeightsMeta meta;
  meta.architecture = kArch;
  save_weights(file("w.h5"), a, meta);
  const WeightsMeta m = load_weights(file("w.h5"), b);
  EXPECT_TRUE(m.class_names.empty());
  EXPECT_TRUE(m.attributes.empty());
  EXPECT_TRUE(same_params(a, b));
}

TEST_F(WeightsIo, MissingParameterIsNamed) {
  auto specs = default_specs();
  ParamStore partial;
  build(partial, {specs[0], specs[1], specs[2]}, 1);
  save_weights(file("w.h5"), partial, default_meta());
  ParamStore full;
  build(full, specs, 2);
  expect_error([&] { load_weights(file("w.h5"), full); }, {file("w.h5"), "missing parameter", "head/bias"});
}

TEST_F(WeightsIo, WrongShapeNamesBothShapes) {
  ParamStore a;
  build(a, default_specs(), 1);
  save_weights(file("w.h5"), a, default_meta());
  auto specs = default_specs();
  specs[2].shape = Shape{5, 64};
  ParamStore b;
  build(b, specs, 2);
  expect_error([&] { load_weights(file("w.h5"), b); },
               {file("w.h5"), "head/weight", "expected shape [5, 64]", "found [4, 64]"});
}

TEST_F(WeightsIo, ExtraParameterIsNamed) {
  ParamStore a;
  build(a, default_specs(), 1);
  save_weights(file("w.h5"), a, default_meta());
  auto specs = default_specs();
  specs.pop_back();
  ParamStore b;
  build(b, specs, 2);
  expect_error([&] { load_weights(file("w.h5"), b); }, {file("w.h5"), "extra parameter", "head/bias"});
}

TEST_F(WeightsIo, WrongFormatVersion) {
  ParamStore a, b;
  build(a, default_specs(), 1);
  build(b, default_specs(), 2);
  save_weights(file("w.h5"), a, default_meta());
  edit_file(file("w.h5"), [](hid_t f) {
    const hid_t attr = H5Aopen(f, "format_version", H5P_DEFAULT);
    const int v = kWeightsFormatVersion + 1;
    H5Awrite(attr, H5T_NATIVE_INT, &v);
    H5Aclose(attr);
  });
  expect_error([&] { load_weights(file("w.h5"), b); },
               {file("w.h5"), "format_version", "expected " + std::to_string(kWeightsFormatVersion),
                "found " + std::to_string(kWeightsFormatVersion + 1)});
  EXPECT_EQ(read_weights_meta(file("w.h5")).format_version, kWeightsFormatVersion + 1);
}

TEST_F(WeightsIo, WrongArchitecture) {
  ParamStore a, b;
  build(a, default_specs(), 1);
  build(b, default_specs(), 2);
  save_weights(file("w.h5"), a, default_meta());
  expect_error([&] { load_weights(file("w.h5"), b, "pointnet/other"); },
               {file("w.h5"), "architecture", "pointnet/other", kArch});
  EXPECT_NO_THROW(load_weights(file("w.h5"), b, ""));  // no expectation: any architecture
}

TEST_F(WeightsIo, TruncatedFile) {
  ParamStore a, b;
  build(a, default_specs(), 1);
  build(b, default_specs(), 2);
  save_weights(file("w.h5"), a, default_meta());
  const std::string bytes = read_bytes(file("w.h5"));
  write_bytes(file("w.h5"), bytes.substr(0, bytes.size() / 2));
  expect_error([&] { load_weights(file("w.h5"), b); }, {file("w.h5")});
  expect_error([&] { read_weights_meta(file("w.h5")); }, {file("w.h5")});
}

TEST_F(WeightsIo, NotAnHdf5File) {
  ParamStore b;
  build(b, default_specs(), 2);
  write_bytes(file("w.h5"), "this is a text file, not weights\n");
  expect_error([&] { load_weights(file("w.h5"), b); }, {file("w.h5") + ": not an HDF5 file"});
  write_bytes(file("empty.h5"), "");
  expect_error([&] { load_weights(file("empty.h5"), b); }, {file("empty.h5") + ": not an HDF5 file"});
  expect_error([&] { load_weights(file("absent.h5"), b); }, {file("absent.h5"), "cannot open"});
}

TEST_F(WeightsIo, HdfFileThatIsNotWeights) {
  ParamStore b;
  build(b, default_specs(), 2);
  const hid_t f = H5Fcreate(file("other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Fclose(f);
  expect_error([&] { load_weights(file("other.h5"), b); }, {file("other.h5"), "missing attribute 'format_version'"});
}

TEST_F(WeightsIo, WrongDatasetTypeOrRank) {
  ParamStore a, b;
  build(a, default_specs(), 1);
  build(b, default_specs(), 2);
  save_weights(file("w.h5"), a, default_meta());
  fs::copy_file(file("w.h5"), file("w2.h5"));
  fs::copy_file(file("w.h5"), file("w3.h5"));
  edit_file(file("w.h5"), [](hid_t f) { replace_dataset(f, "/params/head/bias", H5T_STD_I32LE, {4}); });
  expect_error([&] { load_weights(file("w.h5"), b); }, {file("w.h5"), "head/bias", "expected float32", "int32"});
  edit_file(file("w2.h5"), [](hid_t f) { replace_dataset(f, "/params/head/bias", H5T_IEEE_F32LE, {4, 1}); });
  expect_error([&] { load_weights(file("w2.h5"), b); }, {"head/bias", "expected shape [4]", "found [4, 1]"});
  edit_file(file("w3.h5"), [](hid_t f) {  // a group where a dataset should be
    ASSERT_GE(H5Ldelete(f, "/params/head/bias", H5P_DEFAULT), 0);
    H5Gclose(H5Gcreate2(f, "/params/head/bias", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  });
  expect_error([&] { load_weights(file("w3.h5"), b); }, {"head/bias", "not a dataset"});
}

TEST_F(WeightsIo, ChecksumDetectsFlippedByte) {
  ParamStore a;
  build(a, default_specs(), 1);
  const float marker = 1234.5f;
  a.value(a.find("point_mlp/0/bias")).at(10) = marker;
  save_weights(file("w.h5"), a, default_meta());

  std::string bytes = read_bytes(file("w.h5"));
  const std::string pattern(reinterpret_cast<const char*>(&marker), sizeof marker);
  const size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes.find(pattern, at + 1), std::string::npos) << "marker must occur once";
  bytes[at] ^= 0x01;  // lowest mantissa byte: still a plausible float
  write_bytes(file("w.h5"), bytes);

  const float seven = 7.0f;
  ParamStore b;
  build(b, default_specs(), 2, &seven);
  expect_error([&] { load_weights(file("w.h5"), b); }, {file("w.h5"), "checksum mismatch: file is corrupt"});
  // A failed load changes nothing.
  Tensor v = b.flat_values();
  for (int64_t i = 0; i < v.numel(); ++i) ASSERT_EQ(v.at(i), 7.0f);
}

TEST_F(WeightsIo, SaveIntoMissingDirectoryFails) {
  ParamStore a;
  build(a, default_specs(), 1);
  const std::string path = file("no/such/dir/w.h5");
  expect_error([&] { save_weights(path, a, default_meta()); }, {path, "does not exist"});
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(listing().empty());
}

TEST_F(WeightsIo, FailedSaveKeepsOldFile) {
  ParamStore good;
  build(good, default_specs(), 1);
  save_weights(file("w.h5"), good, default_meta());
  const std::string before = read_bytes(file("w.h5"));

  // Each of these fails in the middle of writing the temp file.
  ParamStore clash;  // "a" as a dataset and "a/b" below it cannot both exist
  build(clash, {{"a", Shape{2}}, {"a/b", Shape{3}}}, 3);
  expect_error([&] { save_weights(file("w.h5"), clash, default_meta()); }, {file("w.h5"), "'a/b' lies below"});
  WeightsMeta unnamed = default_meta();  // HDF5 itself refuses an empty attribute name
  unnamed.attributes[""] = "x";
  expect_error([&] { save_weights(file("w.h5"), good, unnamed); }, {file("w.h5"), "attribute '' of /meta"});
  ParamStore bad_name;
  build(bad_name, {{"x//y", Shape{2}}}, 3);
  expect_error([&] { save_weights(file("w.h5"), bad_name, default_meta()); }, {file("w.h5"), "x//y"});

  EXPECT_EQ(read_bytes(file("w.h5")), before);
  EXPECT_EQ(listing(), std::vector<std::string>{"w.h5"});
  ParamStore b;
  build(b, default_specs(), 2);
  load_weights(file("w.h5"), b, kArch);
  EXPECT_TRUE(same_params(good, b));
}

TEST_F(WeightsIo, SaveOverExistingFileReplacesIt) {
  ParamStore a, a2, b;
  build(a, default_specs(), 1);
  build(a2, default_specs(), 5);
  build(b, default_specs(), 2);
  save_weights(file("w.h5"), a, default_meta());
  save_weights(file("w.h5"), a2, default_meta());
  load_weights(file("w.h5"), b);
  EXPECT_TRUE(same_params(a2, b));
  EXPECT_EQ(listing(), std::vector<std::string>{"w.h5"});
}

TEST_F(WeightsIo, AtomicCommitFailureRemovesTemp) {
  const std::string target = file("target");
  fs::create_directories(target + "/inside");  // rename over a non-empty directory fails
  const std::string temp = temp_path_for(target);
  EXPECT_EQ(fs::path(temp).parent_path(), fs::path(target).parent_path());
  EXPECT_NE(temp, temp_path_for(target));
  write_bytes(temp, "data");
  try {
    commit_atomic(temp, target);
    ADD_FAILURE() << "commit_atomic did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(target), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_THROW(check_output_dir(target), std::runtime_error);  // a directory, not a file path
  EXPECT_NO_THROW(check_output_dir(file("fine.h5")));
}

TEST_F(WeightsIo, CheckpointRoundTripResumesExactly) {
  ParamStore a;
  build(a, default_specs(), 1);
  AdamOptions ao;
  ao.lr = 0.01f;
  Adam opt_a(a, ao);
  Rng grads(9);
  for (int step = 0; step < 3; ++step) {
    Tensor g = a.flat_grads();
    for (int64_t i = 0; i < g.numel(); ++i) g.at(i) = grads.normal();
    opt_a.step();
  }
  opt_a.set_lr(0.0005f);
  std::mt19937_64 gen(42);
  for (int i = 0; i < 1000; ++i) gen();
  std::ostringstream rng_text;
  rng_text << gen;

  CheckpointInfo info;
  info.meta = default_meta();
  info.epoch = 7;
  info.rng_state = rng_text.str();
  info.extra = {{"metrics", R"({"loss": [1.25, 0.5], "miou": [0.1, 0.2]})"}, {"best_epoch", "6"}};
  save_checkpoint(file("ckpt.h5"), a, opt_a, info);

  ParamStore b;
  build(b, default_specs(), 2);
  Adam opt_b(b, AdamOptions{});
  const CheckpointInfo got = load_checkpoint(file("ckpt.h5"), b, opt_b, kArch);

  EXPECT_TRUE(same_params(a, b));
  const auto sa = opt_a.state(), sb = opt_b.state();
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_TRUE(same_bits(sa[i].tensor, sb[i].tensor)) << sa[i].name;
    EXPECT_GT(sb[i].tensor.vec().cwiseAbs().maxCoeff(), 0.0f) << sa[i].name << " should be non-zero";
  }
  EXPECT_EQ(opt_b.steps(), 3);
  EXPECT_EQ(opt_b.lr(), 0.0005f);
  EXPECT_EQ(got.optimizer_steps, 3);
  EXPECT_EQ(got.lr, 0.0005f);
  EXPECT_EQ(got.epoch, 7);
  EXPECT_EQ(got.rng_state, info.rng_state);
  EXPECT_EQ(got.extra, info.extra);
  EXPECT_EQ(got.meta.class_names, info.meta.class_names);
  std::mt19937_64 restored;
  std::istringstream(got.rng_state) >> restored;
  EXPECT_EQ(restored(), gen());

  // One more identical step on both: resuming is exact.
  for (ParamStore* s : {&a, &b}) s->flat_grads().fill(0.25f);
  opt_a.step();
  opt_b.step();
  EXPECT_TRUE(same_params(a, b));

  // A checkpoint is also a weight file; a weight file is not a checkpoint.
  ParamStore c;
  build(c, default_specs(), 3);
  load_weights(file("ckpt.h5"), c, kArch);
  save_weights(file("w.h5"), c, default_meta());
  Adam opt_c(c, AdamOptions{});
  expect_error([&] { load_checkpoint(file("w.h5"), c, opt_c); }, {file("w.h5"), "/optimizer"});
}

TEST_F(WeightsIo, CheckpointChecksumCoversOptimizerState) {
  ParamStore a;
  build(a, default_specs(), 1);
  Adam opt(a, AdamOptions{});
  a.flat_grads().fill(0.5f);
  opt.step();
  save_checkpoint(file("ckpt.h5"), a, opt, CheckpointInfo{});
  edit_file(file("ckpt.h5"), [&](hid_t f) {
    const hid_t d = H5Dopen2(f, "/optimizer/exp_avg", H5P_DEFAULT);
    std::vector<float> v(static_cast<size_t>(a.numel()), 0.0f);
    H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
  });
  ParamStore b;
  build(b, default_specs(), 2);
  Adam opt_b(b, AdamOptions{});
  expect_error([&] { load_checkpoint(file("ckpt.h5"), b, opt_b); }, {"checksum mismatch", "/optimizer"});
  EXPECT_EQ(opt_b.steps(), 0);
}

TEST_F(WeightsIo, PythonH5pyReadsTheFile) {
  if (std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with h5py not available";
  ParamStore a;
  build(a, default_specs(), 1);
  save_weights(file("w.h5"), a, default_meta());
  write_bytes(file("check.py"), R"(import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    w = f["params/point_mlp/0/weight"]
    print(" ".join(str(d) for d in w.shape))
    print(repr(float(w[()].flat[0])))
    print(" ".join(str(d) for d in f["params/point_mlp/0/bias"].shape))
    h = 0xcbf29ce484222325
    for name in f["params"].attrs["names"]:
        for b in f["params/" + name][()].astype("<f4").tobytes():
            h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    print("checksum", "ok" if h == int(f.attrs["checksum"]) else "bad")
    print(f.attrs["architecture"])
    print(",".join(f.attrs["class_names"]))
    print(f["meta"].attrs["dataset"])
)");
  const std::string cmd =
      "/usr/bin/python3 " + file("check.py") + " " + file("w.h5") + " > " + file("out.txt") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_bytes(file("out.txt"));
  std::istringstream out(read_bytes(file("out.txt")));
  std::string shape, first, bias_shape, checksum, arch, classes, dataset;
  std::getline(out, shape);
  std::getline(out, first);
  std::getline(out, bias_shape);
  std::getline(out, checksum);
  std::getline(out, arch);
  std::getline(out, classes);
  std::getline(out, dataset);
  EXPECT_EQ(shape, "64 3");
  EXPECT_EQ(static_cast<float>(std::stod(first)), a.value(a.find("point_mlp/0/weight")).at(0));
  EXPECT_EQ(bias_shape, "64");
  EXPECT_EQ(checksum, "checksum ok");
  EXPECT_EQ(arch, kArch);
  EXPECT_EQ(classes, "background,chair,table,sofa");
  EXPECT_EQ(dataset, "scannet");
}
