#pragma once
// Structure-aware fuzzing of our HDF5 formats. Byte-level mutation of an HDF5
// container mostly exercises libhdf5's own parser (which hangs in H5HG_read
// on a corrupt global heap, for one: a libhdf5 bug, not ours to fix); what our
// loaders must get right is the content: missing or extra attributes and
// datasets, wrong types, shapes, versions, names, NaN values, checksums. So
// these targets build a well-formed HDF5 file from a schema of the format,
// with every item mutated by the fuzzer's bytes, and give it to the loader.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace roctomap::fuzz {

struct H5Item {
  enum Kind { kInt, kFloat, kU64, kString, kStrings, kChecksum, kDataset };
  std::string object;  // group path the attribute sits on, or the dataset's path
  std::string name;    // attribute name (empty for a dataset)
  Kind kind;
  int64_t valid_int = 0;
  double valid_float = 0;
  std::vector<std::string> valid_strings;  // kString: one, kStrings: the list
  std::vector<int64_t> shape;              // kDataset
  std::string checksum_group;              // kChecksum: FNV-1a over this group's datasets ...
  std::string checksum_names;              // ... in the order of this attribute's names (of the same group)
};

namespace detail {

inline void ensure_groups(hid_t file, const std::string& path) {
  for (size_t p = path.find('/', 1); p != std::string::npos; p = path.find('/', p + 1)) {
    const std::string g = path.substr(0, p);
    if (H5Lexists(file, g.c_str(), H5P_DEFAULT) <= 0) H5Gclose(H5Gcreate2(file, g.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  }
  if (path != "/" && H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0)
    H5Gclose(H5Gcreate2(file, path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
}

inline void write_attr(hid_t obj, const std::string& name, hid_t type, hid_t mem, const void* data, hsize_t n,
                       bool scalar) {
  hid_t space = scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    H5Awrite(a, mem, data);
    H5Aclose(a);
  }
  H5Sclose(space);
}

inline void write_strings(hid_t obj, const std::string& name, const std::vector<std::string>& v, bool scalar) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  if (p.empty() && scalar) p.push_back("");
  write_attr(obj, name, t, t, p.data(), p.size(), scalar && p.size() == 1);
  H5Tclose(t);
}

inline std::string fuzzed_string(FuzzedDataProvider& fdp, const std::string& valid) {
  switch (fdp.ConsumeIntegralInRange(0, 7)) {
    case 0: return fdp.ConsumeRandomLengthString(64);
    case 1: return "";
    case 2: return valid.substr(0, valid.size() / 2);
    default: return valid;
  }
}

}  // namespace detail

// Builds the file at `path` from the schema, mutated by `fdp`.
inline void build_hdf5(const std::string& path, const std::vector<H5Item>& schema, FuzzedDataProvider& fdp) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) std::abort();
  // Dataset contents as written (for checksums), by path.
  std::vector<std::pair<std::string, std::vector<float>>> written;
  // Datasets first, so checksums can cover them.
  for (const H5Item& it : schema) {
    if (it.kind != H5Item::kDataset) continue;
    if (fdp.ConsumeIntegralInRange(0, 15) == 0) continue;  // missing
    std::vector<hsize_t> dims(it.shape.begin(), it.shape.end());
    switch (fdp.ConsumeIntegralInRange(0, 11)) {
      case 0: dims.push_back(1); break;                         // extra axis
      case 1: if (!dims.empty()) dims.pop_back(); break;         // lost axis
      case 2: if (!dims.empty()) dims[0] = fdp.ConsumeIntegralInRange<hsize_t>(0, 9); break;
      default: break;
    }
    hsize_t n = 1;
    for (hsize_t d : dims) n *= d;
    std::vector<float> values(n);
    for (float& v : values) {
      const int what = fdp.ConsumeIntegralInRange(0, 15);
      v = what == 0 ? std::numeric_limits<float>::quiet_NaN() : what == 1 ? std::numeric_limits<float>::infinity()
                                                                          : fdp.ConsumeFloatingPointInRange(-2.0f, 2.0f);
    }
    const std::string p = it.object;
    detail::ensure_groups(file, p.substr(0, p.rfind('/')).empty() ? "/" : p.substr(0, p.rfind('/')));
    const bool as_double = fdp.ConsumeIntegralInRange(0, 15) == 0;
    hid_t space = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t d = H5Dcreate2(file, p.c_str(), as_double ? H5T_IEEE_F64LE : H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT);
    if (d >= 0) {
      if (!values.empty()) H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
      H5Dclose(d);
      written.emplace_back(p, std::move(values));
    }
    H5Sclose(space);
  }
  if (fdp.ConsumeIntegralInRange(0, 15) == 0) {  // a dataset nobody expects
    const std::string p = schema.empty() ? "/x" : schema.back().object + "_extra";
    detail::ensure_groups(file, p.substr(0, p.rfind('/')).empty() ? "/" : p.substr(0, p.rfind('/')));
    hsize_t one = 1;
    hid_t space = H5Screate_simple(1, &one, nullptr);
    hid_t d = H5Dcreate2(file, p.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0) H5Dclose(d);
    H5Sclose(space);
  }
  std::vector<std::pair<std::string, std::vector<std::string>>> name_lists;  // "group@attr" -> names written
  for (int pass = 0; pass < 2; ++pass) {  // checksums last: they read the name lists
    for (const H5Item& it : schema) {
      if (it.kind == H5Item::kDataset || ((it.kind == H5Item::kChecksum) != (pass == 1))) continue;
      if (fdp.ConsumeIntegralInRange(0, 15) == 0) continue;  // missing
      detail::ensure_groups(file, it.object);
      hid_t obj = H5Oopen(file, it.object.c_str(), H5P_DEFAULT);
      if (obj < 0) continue;
      const bool wrong_type = fdp.ConsumeIntegralInRange(0, 15) == 0;
      H5Item::Kind kind = wrong_type ? static_cast<H5Item::Kind>(fdp.ConsumeIntegralInRange(0, 4)) : it.kind;
      if (it.kind == H5Item::kChecksum && !wrong_type) kind = H5Item::kChecksum;
      switch (kind) {
        case H5Item::kInt: {
          int64_t v = fdp.ConsumeBool() ? it.valid_int : fdp.ConsumeIntegral<int64_t>();
          detail::write_attr(obj, it.name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, 1, true);
          break;
        }
        case H5Item::kFloat: {
          float v = fdp.ConsumeBool() ? static_cast<float>(it.valid_float) : fdp.ConsumeFloatingPoint<float>();
          detail::write_attr(obj, it.name, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, &v, 1, true);
          break;
        }
        case H5Item::kU64: {
          uint64_t v = fdp.ConsumeIntegral<uint64_t>();
          detail::write_attr(obj, it.name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &v, 1, true);
          break;
        }
        case H5Item::kString:
          detail::write_strings(obj, it.name,
                                {detail::fuzzed_string(fdp, it.valid_strings.empty() ? "" : it.valid_strings[0])}, true);
          break;
        case H5Item::kStrings: {
          std::vector<std::string> v = it.valid_strings;
          const int m = fdp.ConsumeIntegralInRange(0, 7);
          if (m == 0 && !v.empty()) v.pop_back();
          if (m == 1 && !v.empty()) v.push_back(v.front());
          if (m == 2 && !v.empty()) std::swap(v.front(), v.back());
          if (m == 3) v.push_back(fdp.ConsumeRandomLengthString(16));
          if (m == 4 && !v.empty()) v[0] = detail::fuzzed_string(fdp, v[0]);
          detail::write_strings(obj, it.name, v, false);
          name_lists.emplace_back(it.object + "@" + it.name, v);
          break;
        }
        case H5Item::kChecksum: {
          uint64_t h = 14695981039346656037ull;
          for (const auto& [key, names] : name_lists) {
            if (key != it.checksum_group + "@" + it.checksum_names) continue;
            for (const std::string& n : names)
              for (const auto& [p, values] : written)
                if (p == it.checksum_group + "/" + n)
                  for (size_t b = 0; b < values.size() * sizeof(float); ++b) {
                    h ^= reinterpret_cast<const unsigned char*>(values.data())[b];
                    h *= 1099511628211ull;
                  }
          }
          if (fdp.ConsumeIntegralInRange(0, 7) == 0) h ^= fdp.ConsumeIntegral<uint64_t>();
          detail::write_attr(obj, it.name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &h, 1, true);
          break;
        }
        case H5Item::kDataset: break;
      }
      H5Oclose(obj);
    }
  }
  H5Fclose(file);
}

}  // namespace roctomap::fuzz
