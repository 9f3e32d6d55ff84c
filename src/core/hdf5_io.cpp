#include "core/hdf5_io.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include "core/atomic_file.hpp"

namespace roctomap::core {
namespace {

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

std::string attr_label(const std::string& obj, const std::string& name) {
  return obj == "/" ? "attribute '" + name + "'" : "attribute '" + name + "' of " + obj;
}

Handle create_space(const Hdf5File& f, const Dims& dims) {
  if (dims.empty()) return f.checked(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a dataspace");
  return f.checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                   "cannot create a dataspace");
}

hsize_t numel(const Dims& dims) {
  hsize_t n = 1;
  for (const hsize_t d : dims) n *= d;
  return n;
}

Handle intermediate_groups_lcpl(const Hdf5File& f) {
  Handle lcpl = f.checked(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "cannot create a property list");
  f.check(H5Pset_create_intermediate_group(lcpl.get(), 1), "cannot set a property list");
  return lcpl;
}

Handle vlen_string_type(H5T_cset_t cset = H5T_CSET_UTF8) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), cset);
  return t;
}

// ---------------------------------------------------------------- attributes

void write_attr(const Hdf5File& f, const std::string& obj, const std::string& name, hid_t file_type, hid_t mem_type,
                const void* value, const Dims& dims = {}) {
  Handle space = create_space(f, dims);
  Handle a = f.checked(H5Acreate_by_name(f.get(), obj.c_str(), name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                         H5P_DEFAULT, H5P_DEFAULT),
                       H5Aclose, "cannot create " + attr_label(obj, name));
  if (numel(dims) > 0) f.check(H5Awrite(a.get(), mem_type, value), "cannot write " + attr_label(obj, name));
}

Handle open_attr(const Hdf5File& f, const std::string& obj, const std::string& name) {
  const htri_t e = H5Aexists_by_name(f.get(), obj.c_str(), name.c_str(), H5P_DEFAULT);
  if (e < 0) f.fail_h5("cannot read " + attr_label(obj, name));
  if (e == 0) f.fail("missing " + attr_label(obj, name));
  return f.checked(H5Aopen_by_name(f.get(), obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                   "cannot open " + attr_label(obj, name));
}

// One number of class `want` (H5T_INTEGER or H5T_FLOAT), converted to mem_type.
template <class T>
T read_attr_number(const Hdf5File& f, const std::string& obj, const std::string& name, H5T_class_t want,
                   hid_t mem_type) {
  const std::string label = attr_label(obj, name);
  Handle a = open_attr(f, obj, name);
  Handle type = f.checked(H5Aget_type(a.get()), H5Tclose, "cannot read the type of " + label);
  if (H5Tget_class(type.get()) != want)
    f.fail(label + ": expected " + (want == H5T_INTEGER ? "an integer" : "a float") + ", found " + type_desc(type.get()));
  Handle space = f.checked(H5Aget_space(a.get()), H5Sclose, "cannot read the dataspace of " + label);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n != 1) f.fail(label + ": expected one value, found " + std::to_string(n));
  T v{};
  f.check(H5Aread(a.get(), mem_type, &v), "cannot read " + label);
  return v;
}

herr_t collect_attr_name(hid_t, const char* name, const H5A_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

herr_t collect_non_group(hid_t group, const char* name, const H5L_info_t*, void* out) {
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj < 0 || H5Iget_type(obj) != H5I_GROUP) static_cast<std::vector<std::string>*>(out)->push_back(name);
  if (obj >= 0) H5Oclose(obj);
  return 0;
}

// ---------------------------------------------------------------- datasets

struct ElemInfo {
  H5T_class_t cls;
  size_t size;
  hid_t file, mem;
  const char* name;
};

ElemInfo info(Elem e) {
  switch (e) {
    case Elem::kU8: return {H5T_INTEGER, 1, H5T_STD_U8LE, H5T_NATIVE_UINT8, "uint8"};
    case Elem::kU16: return {H5T_INTEGER, 2, H5T_STD_U16LE, H5T_NATIVE_UINT16, "uint16"};
    case Elem::kI32: return {H5T_INTEGER, 4, H5T_STD_I32LE, H5T_NATIVE_INT32, "int32"};
    case Elem::kI64: return {H5T_INTEGER, 8, H5T_STD_I64LE, H5T_NATIVE_INT64, "int64"};
    case Elem::kU64: return {H5T_INTEGER, 8, H5T_STD_U64LE, H5T_NATIVE_UINT64, "uint64"};
    case Elem::kF32: return {H5T_FLOAT, 4, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, "float32"};
    case Elem::kF64: break;
  }
  return {H5T_FLOAT, 8, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, "float64"};
}

// The dims of a dataset's dataspace (a scalar: none); refuses a null one.
Dims dataset_dims(const Hdf5File& f, hid_t d, const std::string& path) {
  Handle space = f.checked(H5Dget_space(d), H5Sclose, "cannot read the dataspace of " + path);
  switch (H5Sget_simple_extent_type(space.get())) {
    case H5S_SCALAR: return {};
    case H5S_SIMPLE: {
      const int nd = H5Sget_simple_extent_ndims(space.get());
      if (nd < 0) f.fail_h5("cannot read the shape of " + path);
      Dims dims(static_cast<size_t>(nd));
      f.check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "cannot read the shape of " + path);
      return dims;
    }
    default: f.fail("dataset " + path + " holds no data");
  }
}

// Rows [begin, begin + count) of d (whole: all of it) from `in` or into `out`.
void transfer(const Hdf5File& f, const Dataset& d, bool whole, hsize_t begin, hsize_t count, const void* in,
              void* out) {
  Handle file_space, mem_space;  // H5S_ALL when whole
  hsize_t n = numel(d.dims);
  if (!whole) {
    if (d.dims.empty() || begin + count > d.dims[0]) f.fail("rows outside dataset " + d.path);
    file_space = f.checked(H5Dget_space(d.id.get()), H5Sclose, "cannot read the dataspace of " + d.path);
    Dims start(d.dims.size(), 0), counts = d.dims;
    start[0] = begin;
    counts[0] = count;
    f.check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, counts.data(), nullptr),
            "cannot select rows of " + d.path);
    n = numel(counts);
    mem_space = create_space(f, {n});
  }
  if (n == 0) return;
  const hid_t mem = info(d.elem).mem;
  const hid_t ms = whole ? H5S_ALL : mem_space.get(), fs = whole ? H5S_ALL : file_space.get();
  if (in)
    f.check(H5Dwrite(d.id.get(), mem, ms, fs, H5P_DEFAULT, in), "cannot write dataset " + d.path);
  else
    f.check(H5Dread(d.id.get(), mem, ms, fs, H5P_DEFAULT, out),
            "cannot read dataset " + d.path + " (truncated or damaged)");
}

}  // namespace

// ---------------------------------------------------------------- files

void Hdf5File::fail(const std::string& problem) const { throw Hdf5Error(path, problem); }

void Hdf5File::fail_h5(const std::string& problem) const {
  const std::string detail = hdf5_detail();
  fail(detail.empty() ? problem : problem + " (" + detail + ")");
}

Handle Hdf5File::checked(hid_t h, Handle::Closer close, const std::string& what) const {
  if (h < 0) fail_h5(what);
  return Handle(h, close);
}

void Hdf5File::check(herr_t r, const std::string& what) const {
  if (r < 0) fail_h5(what);
}

Hdf5File open_file(const std::string& path) {
  Hdf5File f{path, {}};
  if (std::FILE* probe = std::fopen(path.c_str(), "rb")) {
    std::fclose(probe);
  } else {
    f.fail(std::string("cannot open: ") + std::strerror(errno));
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) f.fail("not an HDF5 file");
  Handle fapl = f.checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create a property list");
#if H5_VERSION_GE(1, 10, 7)
  // Lock when the filesystem can; read anyway where it cannot (some network filesystems).
  H5Pset_file_locking(fapl.get(), true, true);
#endif
  f.id = f.checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose,
                   "cannot open HDF5 file (truncated or damaged)");
  return f;
}

void write_file(const std::string& path, const std::function<void(const Hdf5File&)>& body) {
  QuietHdf5 quiet;
  AtomicWrite w(path);
  {
    Hdf5File f{path, {}};
    f.id = f.checked(H5Fcreate(w.temp().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                     "cannot create HDF5 file (temp file " + w.temp() + ")");
    body(f);
    f.check(f.id.close(), "cannot close HDF5 file (temp file " + w.temp() + ")");
  }
  w.commit();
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

std::string dims_str(const Dims& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + "]";
}

// ---------------------------------------------------------------- attributes

bool has_attr(const Hdf5File& f, const std::string& obj, const std::string& name) {
  return H5Aexists_by_name(f.get(), obj.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

void write_attr_i32(const Hdf5File& f, const std::string& obj, const std::string& name, int32_t v) {
  write_attr(f, obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v);
}
void write_attr_i64(const Hdf5File& f, const std::string& obj, const std::string& name, int64_t v) {
  write_attr(f, obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v);
}
void write_attr_u64(const Hdf5File& f, const std::string& obj, const std::string& name, uint64_t v) {
  write_attr(f, obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &v);
}
void write_attr_f32(const Hdf5File& f, const std::string& obj, const std::string& name, float v) {
  write_attr(f, obj, name, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, &v);
}
void write_attr_f64(const Hdf5File& f, const std::string& obj, const std::string& name, double v) {
  write_attr(f, obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}

void write_attr_string(const Hdf5File& f, const std::string& obj, const std::string& name, const std::string& v) {
  if (v.find('\0') != std::string::npos) f.fail(attr_label(obj, name) + ": the value contains a NUL byte");
  const Handle t = vlen_string_type();
  const char* p = v.c_str();
  write_attr(f, obj, name, t.get(), t.get(), &p);
}

void write_attr_strings(const Hdf5File& f, const std::string& obj, const std::string& name,
                        const std::vector<std::string>& v) {
  std::vector<const char*> ptrs;
  for (const auto& s : v) {
    if (s.find('\0') != std::string::npos) f.fail(attr_label(obj, name) + ": a value contains a NUL byte");
    ptrs.push_back(s.c_str());
  }
  const Handle t = vlen_string_type();
  write_attr(f, obj, name, t.get(), t.get(), ptrs.data(), {ptrs.size()});
}

void write_attr_fixed_string(const Hdf5File& f, const std::string& obj, const std::string& name,
                             const std::string& v) {
  Handle t = f.checked(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
  f.check(H5Tset_size(t.get(), std::max<size_t>(1, v.size())), "cannot create a string type");
  const std::string padded = v.empty() ? std::string(1, '\0') : v;
  write_attr(f, obj, name, t.get(), t.get(), padded.data());
}

int64_t read_attr_int(const Hdf5File& f, const std::string& obj, const std::string& name) {
  return read_attr_number<int64_t>(f, obj, name, H5T_INTEGER, H5T_NATIVE_INT64);
}
uint64_t read_attr_u64(const Hdf5File& f, const std::string& obj, const std::string& name) {
  return read_attr_number<uint64_t>(f, obj, name, H5T_INTEGER, H5T_NATIVE_UINT64);
}
float read_attr_f32(const Hdf5File& f, const std::string& obj, const std::string& name) {
  return read_attr_number<float>(f, obj, name, H5T_FLOAT, H5T_NATIVE_FLOAT);
}
double read_attr_f64(const Hdf5File& f, const std::string& obj, const std::string& name) {
  return read_attr_number<double>(f, obj, name, H5T_FLOAT, H5T_NATIVE_DOUBLE);
}

std::vector<std::string> read_attr_strings(const Hdf5File& f, const std::string& obj, const std::string& name) {
  const std::string label = attr_label(obj, name);
  Handle a = open_attr(f, obj, name);
  Handle type = f.checked(H5Aget_type(a.get()), H5Tclose, "cannot read the type of " + label);
  if (H5Tget_class(type.get()) != H5T_STRING) f.fail(label + ": expected a string, found " + type_desc(type.get()));
  Handle space = f.checked(H5Aget_space(a.get()), H5Sclose, "cannot read the dataspace of " + label);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) f.fail_h5("cannot read the dataspace of " + label);
  std::vector<std::string> out(static_cast<size_t>(n));
  if (n == 0) return out;
  const H5T_cset_t cset = H5Tget_cset(type.get());
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem = vlen_string_type(cset);
    std::vector<char*> ptrs(out.size(), nullptr);
    const herr_t r = H5Aread(a.get(), mem.get(), ptrs.data());
    for (size_t i = 0; i < ptrs.size(); ++i) {
      if (ptrs[i]) out[i] = ptrs[i];
      H5free_memory(ptrs[i]);
    }
    f.check(r, "cannot read " + label);
  } else {  // fixed-length strings (the observation cache, some other writers)
    const size_t len = H5Tget_size(type.get());
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), len);
    H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
    H5Tset_cset(mem.get(), cset);
    std::vector<char> buf(out.size() * len);
    f.check(H5Aread(a.get(), mem.get(), buf.data()), "cannot read " + label);
    for (size_t i = 0; i < out.size(); ++i) out[i].assign(&buf[i * len], strnlen(&buf[i * len], len));
  }
  return out;
}

std::string read_attr_string(const Hdf5File& f, const std::string& obj, const std::string& name) {
  auto v = read_attr_strings(f, obj, name);
  if (v.size() != 1) f.fail(attr_label(obj, name) + ": expected one string, found " + std::to_string(v.size()));
  return v[0];
}

void write_string_attrs(const Hdf5File& f, const std::string& group, const std::map<std::string, std::string>& attrs) {
  create_group(f, group);
  for (const auto& [k, v] : attrs) write_attr_string(f, group, k, v);
}

std::map<std::string, std::string> read_string_attrs(const Hdf5File& f, const std::string& group) {
  std::map<std::string, std::string> out;
  if (!link_exists(f, group)) return out;
  Handle g = f.checked(H5Gopen2(f.get(), group.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group " + group);
  std::vector<std::string> names;
  f.check(H5Aiterate2(g.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attr_name, &names),
          "cannot list the attributes of " + group);
  for (const auto& n : names) out[n] = read_attr_string(f, group, n);
  return out;
}

// ---------------------------------------------------------------- groups, links

bool link_exists(const Hdf5File& f, const std::string& path) {
  // H5Lexists needs each parent to exist, and fails when a parent is a dataset.
  for (size_t pos = path.find('/', 1);; pos = path.find('/', pos + 1)) {
    if (H5Lexists(f.get(), path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

void create_group(const Hdf5File& f, const std::string& path) {
  Handle lcpl = intermediate_groups_lcpl(f);
  f.checked(H5Gcreate2(f.get(), path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
            "cannot create group " + path);
}

std::vector<std::string> list_non_groups(const Hdf5File& f, const std::string& group) {
  Handle g = f.checked(H5Gopen2(f.get(), group.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group " + group);
  std::vector<std::string> out;
  f.check(H5Lvisit(g.get(), H5_INDEX_NAME, H5_ITER_INC, collect_non_group, &out), "cannot list " + group);
  return out;
}

// ---------------------------------------------------------------- datasets

Dataset create_dataset(const Hdf5File& f, const std::string& path, Elem elem, const Dims& dims) {
  Handle lcpl = intermediate_groups_lcpl(f);
  Handle space = create_space(f, dims);
  Handle d = f.checked(
      H5Dcreate2(f.get(), path.c_str(), info(elem).file, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
      "cannot create dataset " + path);
  return {std::move(d), path, elem, dims};
}

Dataset open_dataset(const Hdf5File& f, const std::string& path, Elem elem, const Dims& dims) {
  if (!link_exists(f, path)) f.fail("missing dataset " + path);
  Handle d = f.checked(H5Oopen(f.get(), path.c_str(), H5P_DEFAULT), H5Oclose, "cannot open " + path);
  if (H5Iget_type(d.get()) != H5I_DATASET) f.fail(path + " is not a dataset");
  Handle type = f.checked(H5Dget_type(d.get()), H5Tclose, "cannot read the type of " + path);
  const ElemInfo want = info(elem);
  if (H5Tget_class(type.get()) != want.cls || H5Tget_size(type.get()) != want.size)
    f.fail("dataset " + path + ": expected " + want.name + " data, found " + type_desc(type.get()));
  const Dims found = dataset_dims(f, d.get(), path);
  if (found != dims) f.fail("dataset " + path + ": expected shape " + dims_str(dims) + ", found " + dims_str(found));
  return {std::move(d), path, elem, dims};
}

hsize_t dataset_length(const Hdf5File& f, const std::string& path) {
  if (!link_exists(f, path)) f.fail("missing dataset " + path);
  Handle d = f.checked(H5Oopen(f.get(), path.c_str(), H5P_DEFAULT), H5Oclose, "cannot open " + path);
  if (H5Iget_type(d.get()) != H5I_DATASET) f.fail(path + " is not a dataset");
  const Dims dims = dataset_dims(f, d.get(), path);
  if (dims.size() != 1) f.fail("dataset " + path + " is not one-dimensional");
  return dims[0];
}

void write_all(const Hdf5File& f, const Dataset& d, const void* data) { transfer(f, d, true, 0, 0, data, nullptr); }
void read_all(const Hdf5File& f, const Dataset& d, void* out) { transfer(f, d, true, 0, 0, nullptr, out); }
void write_rows(const Hdf5File& f, const Dataset& d, hsize_t begin, hsize_t count, const void* block) {
  transfer(f, d, false, begin, count, block, nullptr);
}
void read_rows(const Hdf5File& f, const Dataset& d, hsize_t begin, hsize_t count, void* block) {
  transfer(f, d, false, begin, count, nullptr, block);
}

}  // namespace roctomap::core
