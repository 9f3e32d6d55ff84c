// The map loader (SemanticMap::load, with OccupancyMap::read and the .ot
// stream check under it), structure-aware: a real small map (Nap-LSTM state,
// retention times, a few scans) is saved once and taken apart into its
// attributes and datasets with their HDF5 types and bytes. Each input rebuilds
// the file with every item kept, dropped, retyped, reshaped or overwritten by
// the fuzzer's bytes (the OctoMap tree stream also truncated, extended or
// byte-mutated), then loads it; a map that loads must also take a new scan.
// An empty input rebuilds the valid map, so the whole load path is covered.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cmath>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/rng.hpp"

namespace {

using namespace roctomap;

struct Item {
  std::string path;  // dataset path, or "" for a root attribute
  std::string attr;  // attribute name
  bool is_string = false;
  hid_t type = -1;   // native memory type of a number / dataset
  std::vector<hsize_t> dims;
  std::vector<uint8_t> bytes;  // numbers and datasets; the string's characters
};

nn::ParamStore& lstm_store() {
  static nn::ParamStore s;
  return s;
}

const nn::FusionLstm& lstm() {
  static const nn::FusionLstm* l = [] {
    auto* m = new nn::FusionLstm(lstm_store(), nn::FusionLstmConfig{16, 8, 2, 4});
    nn::Rng rng(1);
    m->init(rng);
    return m;
  }();
  return *l;
}

data::Scan small_scan(nn::Rng& rng, int n) {
  data::Scan s;
  for (int i = 0; i < n; ++i) {
    const float a = rng.uniform(0, 6.2831853f), d = rng.uniform(1, 3);
    s.xyz.insert(s.xyz.end(), {d * std::cos(a), d * std::sin(a), rng.uniform(-0.5f, 0.5f)});
  }
  return s;
}

mapping::ScanDetection small_detection(size_t n, int64_t input, nn::Rng& rng) {
  mapping::ScanDetection d;
  d.clusters.resize(1);
  d.cluster_of.resize(n);
  for (auto& c : d.cluster_of) c = static_cast<int32_t>(rng.below(2)) - 1;
  d.ground.assign(n, 0);
  d.features = nn::Tensor::empty(nn::Shape{2, input});
  for (int64_t i = 0; i < d.features.numel(); ++i) d.features.at(i) = rng.normal();
  d.probs = nn::Tensor::empty(nn::Shape{2, 4});
  for (int64_t i = 0; i < 8; ++i) d.probs.at(i) = 0.25f;
  return d;
}

herr_t collect_attr(hid_t obj, const char* name, const H5A_info_t*, void* op) {
  auto* items = static_cast<std::vector<Item>*>(op);
  Item it;
  it.attr = name;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  if (H5Tget_class(t) == H5T_STRING) {
    it.is_string = true;
    const hid_t mem = H5Tcopy(H5T_C_S1);
    H5Tset_size(mem, H5T_VARIABLE);
    char* p = nullptr;
    H5Aread(a, mem, &p);
    if (p) it.bytes.assign(p, p + std::strlen(p));
    H5free_memory(p);
    H5Tclose(mem);
  } else {
    it.type = H5Tget_native_type(t, H5T_DIR_DEFAULT);
    it.bytes.resize(H5Tget_size(it.type));
    H5Aread(a, it.type, it.bytes.data());
  }
  H5Tclose(t);
  H5Aclose(a);
  items->push_back(std::move(it));
  return 0;
}

herr_t collect_dataset(hid_t root, const char* name, const H5O_info_t* info, void* op) {
  if (info->type != H5O_TYPE_DATASET) return 0;
  auto* items = static_cast<std::vector<Item>*>(op);
  Item it;
  it.path = std::string("/") + name;
  const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
  const hid_t t = H5Dget_type(d), space = H5Dget_space(d);
  it.type = H5Tget_native_type(t, H5T_DIR_DEFAULT);
  it.dims.resize(H5Sget_simple_extent_ndims(space));
  H5Sget_simple_extent_dims(space, it.dims.data(), nullptr);
  it.bytes.resize(H5Sget_simple_extent_npoints(space) * H5Tget_size(it.type));
  if (!it.bytes.empty()) H5Dread(d, it.type, H5S_ALL, H5S_ALL, H5P_DEFAULT, it.bytes.data());
  H5Sclose(space);
  H5Tclose(t);
  H5Dclose(d);
  items->push_back(std::move(it));
  return 0;
}

// The items of a valid map file, saved once per process.
const std::vector<Item>& valid_items() {
  static const std::vector<Item> items = [] {
    mapping::SemanticMapConfig config;
    config.occupancy.retention_s = 100;
    mapping::SemanticMap map(config, &lstm());
    nn::Rng rng(3);
    for (int i = 0; i < 3; ++i) {
      const data::Scan s = small_scan(rng, 12);
      map.integrate(s, data::Pose::Identity(), small_detection(s.size(), lstm().config().input, rng), i, i);
    }
    const std::string path = fuzz::temp_file("_valid_map.h5");
    map.save(path);
    std::vector<Item> out;
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) std::abort();
    H5Aiterate2(f, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attr, &out);
    H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &out, H5O_INFO_BASIC);
    H5Fclose(f);
    std::remove(path.c_str());
    return out;
  }();
  return items;
}

void ensure_groups(hid_t file, const std::string& path) {
  for (size_t p = path.find('/', 1); p != std::string::npos; p = path.find('/', p + 1)) {
    const std::string g = path.substr(0, p);
    if (H5Lexists(file, g.c_str(), H5P_DEFAULT) <= 0) H5Gclose(H5Gcreate2(file, g.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  }
}

hid_t other_type(FuzzedDataProvider& fdp) {
  const hid_t types[] = {H5T_NATIVE_UINT8, H5T_NATIVE_UINT64, H5T_NATIVE_INT64, H5T_NATIVE_FLOAT, H5T_NATIVE_DOUBLE};
  return types[fdp.ConsumeIntegralInRange(0, 4)];
}

void mutate_bytes(std::vector<uint8_t>& b, FuzzedDataProvider& fdp) {
  const int edits = fdp.ConsumeIntegralInRange(1, 8);
  for (int e = 0; e < edits && !b.empty(); ++e)
    b[fdp.ConsumeIntegralInRange<size_t>(0, b.size() - 1)] = fdp.ConsumeIntegral<uint8_t>();
}

void write_attr(hid_t file, const Item& it, FuzzedDataProvider& fdp) {
  switch (fdp.ConsumeIntegralInRange(0, 15)) {
    case 1: return;  // missing
    case 2: {        // a string where a number belongs, or the other way round
      if (it.is_string) {
        const double v = fdp.ConsumeFloatingPoint<double>();
        const hid_t space = H5Screate(H5S_SCALAR);
        const hid_t a = H5Acreate2(file, it.attr.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
        H5Aclose(a);
        H5Sclose(space);
        return;
      }
      Item s = it;
      s.is_string = true;
      s.bytes = {'1'};
      return write_attr(file, s, fdp);
    }
    default: break;
  }
  std::vector<uint8_t> bytes = it.bytes;
  if (fdp.ConsumeIntegralInRange(0, 7) == 1) {
    if (it.is_string) {
      const std::string s = fdp.ConsumeRandomLengthString(24);
      bytes.assign(s.begin(), s.end());
    } else {
      mutate_bytes(bytes, fdp);
    }
  }
  const hid_t space = H5Screate(H5S_SCALAR);
  if (it.is_string) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    const std::string s(bytes.begin(), bytes.end());
    const char* p = s.c_str();
    const hid_t a = H5Acreate2(file, it.attr.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, &p);
    H5Aclose(a);
    H5Tclose(t);
  } else {
    const hid_t a = H5Acreate2(file, it.attr.c_str(), it.type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, it.type, bytes.data());
    H5Aclose(a);
  }
  H5Sclose(space);
}

void write_dataset(hid_t file, const Item& it, FuzzedDataProvider& fdp) {
  std::vector<hsize_t> dims = it.dims;
  std::vector<uint8_t> bytes = it.bytes;
  hid_t type = it.type;
  const size_t elem = H5Tget_size(it.type);
  switch (fdp.ConsumeIntegralInRange(0, 15)) {
    case 1: return;  // missing
    case 2:          // the same bytes as another element type
      type = other_type(fdp);
      dims = {bytes.size() / H5Tget_size(type)};
      bytes.resize(dims[0] * H5Tget_size(type));
      break;
    case 3: {  // another first dimension (rows cut or zero rows added)
      if (dims.empty()) break;
      size_t row = elem;
      for (size_t k = 1; k < dims.size(); ++k) row *= dims[k];
      dims[0] = fdp.ConsumeIntegralInRange<hsize_t>(0, dims[0] + 2);
      bytes.resize(dims[0] * row);
      break;
    }
    case 4:  // an axis more
      dims.push_back(1);
      break;
    case 5:
    case 6:
    case 7:
      mutate_bytes(bytes, fdp);
      break;
    case 8:  // cut (the tree stream: a truncated .ot)
      if (dims.size() == 1) {
        dims[0] = fdp.ConsumeIntegralInRange<hsize_t>(0, dims[0]);
        bytes.resize(dims[0] * elem);
      }
      break;
    case 9:  // bytes appended
      if (dims.size() == 1) {
        const std::vector<uint8_t> more = fdp.ConsumeBytes<uint8_t>(fdp.ConsumeIntegralInRange(1, 64) * elem);
        bytes.insert(bytes.end(), more.begin(), more.end());
        bytes.resize(bytes.size() / elem * elem);
        dims[0] = bytes.size() / elem;
      }
      break;
    default: break;
  }
  ensure_groups(file, it.path);
  const hid_t space = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(file, it.path.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d >= 0) {
    if (!bytes.empty()) H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    H5Dclose(d);
  }
  H5Sclose(space);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = fuzz::temp_file("_map.h5");
  const std::vector<Item>& items = valid_items();
  FuzzedDataProvider fdp(data, size);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) std::abort();
  for (const Item& it : items) {
    if (it.path.empty()) write_attr(file, it, fdp);
    else write_dataset(file, it, fdp);
  }
  H5Fclose(file);
  fuzz::expect_refusal_only<>([&] {
    const auto map = mapping::SemanticMap::load(path, &lstm());
    nn::Rng rng(4);
    const data::Scan s = small_scan(rng, 8);
    map->integrate(s, data::Pose::Identity(), small_detection(s.size(), lstm().config().input, rng), 10, 10);
    (void)map->cells();
  });
  return 0;
}
