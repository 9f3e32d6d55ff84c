#include "nn/weights_io.hpp"
#include "core/hdf5_handle.hpp"

#include <hdf5.h>

#include <bit>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <functional>
#include <set>
#include <utility>

#include "core/atomic_file.hpp"
#include "core/hash.hpp"

namespace roctomap::nn {
namespace {

static_assert(std::endian::native == std::endian::little, "the checksum is defined over little-endian float32 bytes");

// ---------------------------------------------------------------- HDF5 plumbing
// (Handle and QuietHdf5: core/hdf5_handle.hpp)
using core::AtomicWrite;
using core::Handle;
using core::QuietHdf5;

herr_t innermost_error(unsigned n, const H5E_error2_t* e, void* out) {
  if (n == 0 && e->desc && *e->desc) *static_cast<std::string*>(out) = e->desc;
  return 0;
}

// The description HDF5 gave at the point where the last failure was detected.
std::string hdf5_detail() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &s);
  H5Eclear2(H5E_DEFAULT);
  return s;
}

// An open file: its id, and the path that every error message names.
struct File {
  std::string path;
  Handle id;
};

[[noreturn]] void fail(const File& f, const std::string& what) { throw WeightsError(f.path + ": " + what); }

[[noreturn]] void fail_h5(const File& f, const std::string& what) {
  const std::string detail = hdf5_detail();
  fail(f, detail.empty() ? what : what + " (" + detail + ")");
}

Handle checked(hid_t id, Handle::Closer close, const File& f, const std::string& what) {
  if (id < 0) fail_h5(f, what);
  return Handle(id, close);
}

void check(herr_t r, const File& f, const std::string& what) {
  if (r < 0) fail_h5(f, what);
}

std::string attr_label(const std::string& obj, const std::string& name) {
  return obj == "/" ? "attribute '" + name + "'" : "attribute '" + name + "' of " + obj;
}

std::string type_desc(hid_t t) {
  const std::string bits = std::to_string(H5Tget_size(t) * 8);
  switch (H5Tget_class(t)) {
    case H5T_INTEGER: return (H5Tget_sign(t) == H5T_SGN_NONE ? "uint" : "int") + bits;
    case H5T_FLOAT: return "float" + bits;
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ARRAY: return "array";
    default: return "another type";
  }
}

// "[64, 3]"; the file may hold more dimensions than a Shape.
std::string dims_str(const std::vector<int64_t>& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + "]";
}

// True when every component of an absolute path exists (H5Lexists needs each
// parent to exist, and fails when a parent is a dataset).
bool link_exists(hid_t file, const std::string& path) {
  for (size_t pos = path.find('/', 1);; pos = path.find('/', pos + 1)) {
    const std::string prefix = path.substr(0, pos);
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

// A parameter name is a relative HDF5 path: non-empty components, no "." or "..".
void check_name(const File& f, const std::string& kind, const std::string& name) {
  bool ok = !name.empty() && name.front() != '/' && name.back() != '/';
  for (size_t b = 0; ok && b <= name.size();) {
    const size_t e = std::min(name.find('/', b), name.size());
    const std::string part = name.substr(b, e - b);
    ok = !part.empty() && part != "." && part != "..";
    b = e + 1;
  }
  if (!ok) fail(f, kind + " name '" + name + "' is not a valid path (empty, '.' or '..' component)");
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

Handle string_type(H5T_cset_t cset = H5T_CSET_UTF8) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), cset);
  return t;
}

Handle create_space(const std::vector<int64_t>& dims, const File& f) {
  if (dims.empty()) return checked(H5Screate(H5S_SCALAR), H5Sclose, f, "cannot create a dataspace");
  std::vector<hsize_t> d(dims.begin(), dims.end());
  return checked(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose, f,
                 "cannot create a dataspace");
}

void write_attr(const File& f, hid_t loc, const std::string& obj, const std::string& name, hid_t file_type,
                hid_t mem_type, const void* value) {
  Handle space = create_space({}, f);
  Handle a = checked(H5Acreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, f,
                     "cannot create " + attr_label(obj, name));
  check(H5Awrite(a.get(), mem_type, value), f, "cannot write " + attr_label(obj, name));
}

void write_attr_strings(const File& f, hid_t loc, const std::string& obj, const std::string& name,
                        const std::vector<std::string>& values, bool scalar) {
  std::vector<const char*> ptrs;
  for (const auto& v : values) {
    if (v.find('\0') != std::string::npos) fail(f, attr_label(obj, name) + ": a value contains a NUL byte");
    ptrs.push_back(v.c_str());
  }
  Handle type = string_type();
  Handle space =
      create_space(scalar ? std::vector<int64_t>{} : std::vector<int64_t>{static_cast<int64_t>(values.size())}, f);
  Handle a = checked(H5Acreate2(loc, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, f,
                     "cannot create " + attr_label(obj, name));
  if (!ptrs.empty()) check(H5Awrite(a.get(), type.get(), ptrs.data()), f, "cannot write " + attr_label(obj, name));
}

void write_attr_string(const File& f, hid_t loc, const std::string& obj, const std::string& name,
                       const std::string& value) {
  write_attr_strings(f, loc, obj, name, {value}, true);
}

Handle create_group(const File& f, const std::string& path) {
  return checked(H5Gcreate2(f.id.get(), path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, f,
                 "cannot create group " + path);
}

void write_string_attrs(const File& f, const std::string& group, const std::map<std::string, std::string>& attrs) {
  Handle g = create_group(f, group);
  for (const auto& [k, v] : attrs) write_attr_string(f, g.get(), group, k, v);
}

struct NamedView {
  std::string name;
  Tensor tensor;
};

// group/<name> as float32 datasets (slashes in a name make nested groups), the
// group's `names` attribute in this order, and the checksum as a root attribute.
void write_tensors(const File& f, const std::string& group, const std::string& kind,
                   const std::vector<NamedView>& tensors, const std::string& checksum_attr) {
  Handle g = create_group(f, group);
  Handle lcpl = checked(H5Pcreate(H5P_LINK_CREATE), H5Pclose, f, "cannot create a property list");
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), f, "cannot set a property list");
  std::set<std::string> all;
  for (const auto& t : tensors) {
    check_name(f, kind, t.name);
    all.insert(t.name);
  }
  for (const auto& name : all)  // "a" and "a/b": a dataset cannot also be a group
    for (size_t slash = name.find('/'); slash != std::string::npos; slash = name.find('/', slash + 1))
      if (all.count(name.substr(0, slash)))
        fail(f, kind + " '" + name + "' lies below " + kind + " '" + name.substr(0, slash) +
                    "': a dataset cannot also be a group");
  Fnv1a sum;
  std::vector<std::string> names;
  for (const auto& [name, t] : tensors) {
    Handle space = create_space(t.shape().vec(), f);
    Handle d =
        checked(H5Dcreate2(g.get(), name.c_str(), H5T_IEEE_F32LE, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Dclose, f, "cannot create dataset " + group + "/" + name + " for " + kind + " '" + name + "'");
    if (t.numel() > 0)
      check(H5Dwrite(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data()), f,
            "cannot write dataset " + group + "/" + name);
    sum.add(t.data(), t.numel());
    names.push_back(name);
  }
  write_attr_strings(f, g.get(), group, "names", names, false);
  write_attr(f, f.id.get(), "/", checksum_attr, H5T_STD_U64LE, H5T_NATIVE_UINT64, &sum.h);
}

std::vector<NamedView> param_views(ParamStore& params) {
  std::vector<NamedView> v;
  for (int i = 0; i < params.size(); ++i) v.push_back({params.entry(i).name, params.value(i)});
  return v;
}

void write_weights_body(const File& f, ParamStore& params, const WeightsMeta& meta) {
  const hid_t root = f.id.get();
  const int version = kWeightsFormatVersion;
  write_attr(f, root, "/", "format_version", H5T_STD_I32LE, H5T_NATIVE_INT, &version);
  write_attr_string(f, root, "/", "architecture", meta.architecture);
  write_attr_strings(f, root, "/", "class_names", meta.class_names, false);
  write_string_attrs(f, "/meta", meta.attributes);
  write_tensors(f, "/params", "parameter", param_views(params), "checksum");
}

// Writes through `body` into a temp file next to path and renames it over path.
void write_atomically(const std::string& path, const std::function<void(const File&)>& body) {
  QuietHdf5 quiet;
  try {
    AtomicWrite w(path);
    {
      File f{path, {}};
      f.id = checked(H5Fcreate(w.temp().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, f,
                     "cannot create HDF5 file (temp file " + w.temp() + ")");
      body(f);
      check(f.id.close(), f, "cannot close HDF5 file (temp file " + w.temp() + ")");
    }
    w.commit();
  } catch (const WeightsError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw WeightsError(e.what());
  }
}

// ---------------------------------------------------------------- reading

File open_file(const std::string& path) {
  File f{path, {}};
  if (std::FILE* probe = std::fopen(path.c_str(), "rb")) {
    std::fclose(probe);
  } else {
    fail(f, std::string("cannot open: ") + std::strerror(errno));
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) fail(f, "not an HDF5 file");
  Handle fapl = checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, f, "cannot create a property list");
#if H5_VERSION_GE(1, 10, 7)
  // Lock when the filesystem can; read anyway where it cannot (some network filesystems).
  H5Pset_file_locking(fapl.get(), true, true);
#endif
  f.id = checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, f,
                 "cannot open HDF5 file (truncated or damaged)");
  return f;
}

Handle open_attr(const File& f, hid_t loc, const std::string& obj, const std::string& name) {
  const htri_t e = H5Aexists(loc, name.c_str());
  if (e < 0) fail_h5(f, "cannot read " + attr_label(obj, name));
  if (e == 0) fail(f, "missing " + attr_label(obj, name));
  return checked(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose, f, "cannot open " + attr_label(obj, name));
}

// One number of class `want` (H5T_INTEGER or H5T_FLOAT), converted to mem_type.
void read_attr_number(const File& f, hid_t loc, const std::string& obj, const std::string& name, H5T_class_t want,
                      hid_t mem_type, void* out) {
  const std::string label = attr_label(obj, name);
  Handle a = open_attr(f, loc, obj, name);
  Handle type = checked(H5Aget_type(a.get()), H5Tclose, f, "cannot read the type of " + label);
  if (H5Tget_class(type.get()) != want)
    fail(f,
         label + ": expected " + (want == H5T_INTEGER ? "an integer" : "a float") + ", found " + type_desc(type.get()));
  Handle space = checked(H5Aget_space(a.get()), H5Sclose, f, "cannot read the dataspace of " + label);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n != 1) fail(f, label + ": expected one value, found " + std::to_string(n));
  check(H5Aread(a.get(), mem_type, out), f, "cannot read " + label);
}

int64_t read_attr_int(const File& f, hid_t loc, const std::string& obj, const std::string& name) {
  int64_t v = 0;
  read_attr_number(f, loc, obj, name, H5T_INTEGER, H5T_NATIVE_INT64, &v);
  return v;
}

std::vector<std::string> read_attr_strings(const File& f, hid_t loc, const std::string& obj, const std::string& name) {
  const std::string label = attr_label(obj, name);
  Handle a = open_attr(f, loc, obj, name);
  Handle type = checked(H5Aget_type(a.get()), H5Tclose, f, "cannot read the type of " + label);
  if (H5Tget_class(type.get()) != H5T_STRING) fail(f, label + ": expected a string, found " + type_desc(type.get()));
  Handle space = checked(H5Aget_space(a.get()), H5Sclose, f, "cannot read the dataspace of " + label);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail_h5(f, "cannot read the dataspace of " + label);
  std::vector<std::string> out(static_cast<size_t>(n));
  if (n == 0) return out;
  const H5T_cset_t cset = H5Tget_cset(type.get());
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem = string_type(cset);
    std::vector<char*> ptrs(out.size(), nullptr);
    const herr_t r = H5Aread(a.get(), mem.get(), ptrs.data());
    for (size_t i = 0; i < ptrs.size(); ++i) {
      if (ptrs[i]) out[i] = ptrs[i];
      H5free_memory(ptrs[i]);
    }
    check(r, f, "cannot read " + label);
  } else {  // fixed-length strings (as some writers produce)
    const size_t len = H5Tget_size(type.get());
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), len);
    H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
    H5Tset_cset(mem.get(), cset);
    std::vector<char> buf(out.size() * len);
    check(H5Aread(a.get(), mem.get(), buf.data()), f, "cannot read " + label);
    for (size_t i = 0; i < out.size(); ++i) out[i].assign(&buf[i * len], strnlen(&buf[i * len], len));
  }
  return out;
}

std::string read_attr_string(const File& f, hid_t loc, const std::string& obj, const std::string& name) {
  auto v = read_attr_strings(f, loc, obj, name);
  if (v.size() != 1) fail(f, attr_label(obj, name) + ": expected one string, found " + std::to_string(v.size()));
  return v[0];
}

herr_t collect_attr_name(hid_t, const char* name, const H5A_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

// All attributes of a group as strings; an absent group reads as empty.
std::map<std::string, std::string> read_string_attrs(const File& f, const std::string& group) {
  std::map<std::string, std::string> out;
  if (!link_exists(f.id.get(), group)) return out;
  Handle g = checked(H5Gopen2(f.id.get(), group.c_str(), H5P_DEFAULT), H5Gclose, f, "cannot open group " + group);
  std::vector<std::string> names;
  check(H5Aiterate2(g.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attr_name, &names), f,
        "cannot list the attributes of " + group);
  for (const auto& n : names) out[n] = read_attr_string(f, g.get(), group, n);
  return out;
}

WeightsMeta read_meta(const File& f) {
  const hid_t root = f.id.get();
  WeightsMeta m;
  if (H5Aexists(root, "format_version") <= 0) fail(f, "missing attribute 'format_version' (not a weight file)");
  const int64_t version = read_attr_int(f, root, "/", "format_version");
  if (version < INT_MIN || version > INT_MAX) fail(f, "format_version " + std::to_string(version) + " is out of range");
  m.format_version = static_cast<int>(version);
  m.architecture = read_attr_string(f, root, "/", "architecture");
  if (H5Aexists(root, "class_names") > 0) m.class_names = read_attr_strings(f, root, "/", "class_names");
  m.attributes = read_string_attrs(f, "/meta");
  return m;
}

void check_meta(const File& f, const WeightsMeta& m, const std::string& expected_architecture) {
  if (m.format_version != kWeightsFormatVersion)
    fail(f, "format_version: expected " + std::to_string(kWeightsFormatVersion) + ", found " +
                std::to_string(m.format_version));
  if (!expected_architecture.empty() && m.architecture != expected_architecture)
    fail(f, "architecture: expected '" + expected_architecture + "', found '" + m.architecture + "'");
}

struct Expected {
  std::string name;
  Shape shape;
};

// Opens group/name, checks that it is a float32 dataset of the wanted shape.
Handle open_tensor(const File& f, const std::string& group, const std::string& kind, const Expected& want) {
  const std::string dpath = group + "/" + want.name;
  const std::string label = kind + " '" + want.name + "'";
  if (!link_exists(f.id.get(), dpath)) fail(f, "missing " + label + " (no dataset " + dpath + ")");
  Handle d = checked(H5Oopen(f.id.get(), dpath.c_str(), H5P_DEFAULT), H5Oclose, f, "cannot open " + dpath);
  if (H5Iget_type(d.get()) != H5I_DATASET) fail(f, label + ": " + dpath + " is not a dataset");
  Handle type = checked(H5Dget_type(d.get()), H5Tclose, f, "cannot read the type of " + dpath);
  if (H5Tget_class(type.get()) != H5T_FLOAT || H5Tget_size(type.get()) != sizeof(float))
    fail(f, label + ": expected float32 data, found " + type_desc(type.get()));
  Handle space = checked(H5Dget_space(d.get()), H5Sclose, f, "cannot read the dataspace of " + dpath);
  std::vector<int64_t> found;
  switch (H5Sget_simple_extent_type(space.get())) {
    case H5S_SCALAR: break;
    case H5S_SIMPLE: {
      const int nd = H5Sget_simple_extent_ndims(space.get());
      if (nd < 0) fail_h5(f, "cannot read the shape of " + dpath);
      std::vector<hsize_t> dims(static_cast<size_t>(nd));
      check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), f, "cannot read the shape of " + dpath);
      found.assign(dims.begin(), dims.end());
      break;
    }
    default: fail(f, label + ": " + dpath + " holds no data");
  }
  if (found != want.shape.vec()) fail(f, label + ": expected shape " + want.shape.str() + ", found " + dims_str(found));
  return d;
}

struct VisitState {
  std::vector<std::string> datasets;  // and anything else that is not a group
};

herr_t collect_dataset(hid_t group, const char* name, const H5L_info_t*, void* out) {
  auto* s = static_cast<VisitState*>(out);
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj < 0 || H5Iget_type(obj) != H5I_GROUP) s->datasets.push_back(name);
  if (obj >= 0) H5Oclose(obj);
  return 0;
}

// Reads group/<name> for every wanted tensor (float32, same shape), checks that
// the group holds nothing else, and verifies the root checksum attribute, which
// covers the tensors in the order of the group's `names` attribute. Returns the
// data in `want` order.
std::vector<std::vector<float>> read_tensors(const File& f, const std::string& group, const std::string& kind,
                                             const std::vector<Expected>& want, const std::string& checksum_attr) {
  if (!link_exists(f.id.get(), group))
    fail(f, "missing group " + group + (group == "/optimizer" ? " (a weight file, not a checkpoint?)" : ""));
  std::vector<Handle> datasets;
  std::set<std::string> wanted;
  for (const auto& w : want) {
    datasets.push_back(open_tensor(f, group, kind, w));
    wanted.insert(w.name);
  }

  Handle g = checked(H5Gopen2(f.id.get(), group.c_str(), H5P_DEFAULT), H5Gclose, f, "cannot open group " + group);
  VisitState visit;
  check(H5Lvisit(g.get(), H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &visit), f, "cannot list " + group);
  std::string extra;
  for (const auto& name : visit.datasets)
    if (!wanted.count(name)) extra += (extra.empty() ? "'" : ", '") + name + "'";
  if (!extra.empty()) fail(f, "extra " + kind + " in file, not in the model: " + extra + " (under " + group + ")");

  std::vector<std::vector<float>> data(want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    data[i].resize(static_cast<size_t>(want[i].shape.numel()));
    if (!data[i].empty())
      check(H5Dread(datasets[i].get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data[i].data()), f,
            "cannot read " + kind + " '" + want[i].name + "'");
  }

  // Checksum, in the order the writer used.
  const auto order = read_attr_strings(f, g.get(), group, "names");
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < want.size(); ++i) index[want[i].name] = i;
  std::set<std::string> seen;
  Fnv1a sum;
  for (const auto& name : order) {
    const auto it = index.find(name);
    if (it == index.end() || !seen.insert(name).second)
      fail(f, attr_label(group, "names") + ": lists '" + name + "', which is not one dataset of the group");
    sum.add(data[it->second].data(), static_cast<int64_t>(data[it->second].size()));
  }
  if (seen.size() != want.size()) fail(f, attr_label(group, "names") + ": does not list every dataset of the group");
  uint64_t stored = 0;
  read_attr_number(f, f.id.get(), "/", checksum_attr, H5T_INTEGER, H5T_NATIVE_UINT64, &stored);
  if (stored != sum.h)
    fail(f,
         "checksum mismatch: file is corrupt (" + group + ": stored " + hex(stored) + ", computed " + hex(sum.h) + ")");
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
  write_atomically(path, [&](const File& f) { write_weights_body(f, params, meta); });
}

WeightsMeta read_weights_meta(const std::string& path) {
  QuietHdf5 quiet;
  const File f = open_file(path);
  return read_meta(f);
}

WeightsMeta load_weights(const std::string& path, ParamStore& params, const std::string& expected_architecture) {
  QuietHdf5 quiet;
  const File f = open_file(path);
  WeightsMeta meta = read_meta(f);
  check_meta(f, meta, expected_architecture);
  const auto data = read_tensors(f, "/params", "parameter", expected_params(params), "checksum");
  for (int i = 0; i < params.size(); ++i) copy_into(data[i], params.value(i));
  return meta;
}

void save_checkpoint(const std::string& path, ParamStore& params, Optimizer& opt, const CheckpointInfo& info) {
  write_atomically(path, [&](const File& f) {
    write_weights_body(f, params, info.meta);
    std::vector<NamedView> state;
    for (auto& s : opt.state()) state.push_back({s.name, s.tensor});
    write_tensors(f, "/optimizer", "optimizer state", state, "optimizer_checksum");
    const hid_t root = f.id.get();
    const int64_t steps = opt.steps();
    const float lr = opt.lr();
    write_attr(f, root, "/", "epoch", H5T_STD_I64LE, H5T_NATIVE_INT64, &info.epoch);
    write_attr(f, root, "/", "optimizer_steps", H5T_STD_I64LE, H5T_NATIVE_INT64, &steps);
    write_attr(f, root, "/", "lr", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, &lr);
    write_attr_string(f, root, "/", "rng_state", info.rng_state);
    write_string_attrs(f, "/extra", info.extra);
  });
}

CheckpointInfo load_checkpoint(const std::string& path, ParamStore& params, Optimizer& opt,
                               const std::string& expected_architecture) {
  QuietHdf5 quiet;
  const File f = open_file(path);
  CheckpointInfo info;
  info.meta = read_meta(f);
  check_meta(f, info.meta, expected_architecture);
  const auto data = read_tensors(f, "/params", "parameter", expected_params(params), "checksum");
  const auto state = opt.state();
  std::vector<Expected> want_state;
  for (const auto& s : state) want_state.push_back({s.name, s.tensor.shape()});
  const auto state_data = read_tensors(f, "/optimizer", "optimizer state", want_state, "optimizer_checksum");
  const hid_t root = f.id.get();
  info.epoch = read_attr_int(f, root, "/", "epoch");
  info.optimizer_steps = read_attr_int(f, root, "/", "optimizer_steps");
  read_attr_number(f, root, "/", "lr", H5T_FLOAT, H5T_NATIVE_FLOAT, &info.lr);
  info.rng_state = read_attr_string(f, root, "/", "rng_state");
  info.extra = read_string_attrs(f, "/extra");

  // Everything is checked: now restore.
  for (int i = 0; i < params.size(); ++i) copy_into(data[i], params.value(i));
  for (size_t i = 0; i < state.size(); ++i) copy_into(state_data[i], state[i].tensor);
  opt.set_steps(info.optimizer_steps);
  opt.set_lr(info.lr);
  return info;
}

}  // namespace roctomap::nn
