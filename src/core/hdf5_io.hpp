#pragma once
// The one HDF5 helper set under every HDF5 file we read and write (weights,
// maps, bundles, observation caches): files (atomic creation), attributes,
// groups, datasets with element-type and shape checks, and one error type
// whose message names the file and the item:
//   "FILE: attribute 'x' of /group: expected an integer, found float64"
// Objects are named by absolute paths ("/" is the root). Hold a QuietHdf5
// (hdf5_handle.hpp) while reading: HDF5's own error printing stays off and its
// innermost error description is appended to our message instead.
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "core/hdf5_handle.hpp"

namespace roctomap::core {

// Every failure of the helpers below: what() is "PATH: PROBLEM".
class Hdf5Error : public std::runtime_error {
 public:
  Hdf5Error(const std::string& path, const std::string& problem)
      : std::runtime_error(path + ": " + problem), path_(path), problem_(problem) {}
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string path_, problem_;
};

// Runs fn and lets a Hdf5Error leave as the file format's own error type E,
// built from (path, problem) where E has that constructor, else from what().
template <class E, class Fn>
decltype(auto) rethrow_as(Fn&& fn) {
  try {
    return fn();
  } catch (const Hdf5Error& e) {
    if constexpr (std::is_constructible_v<E, const std::string&, const std::string&>) throw E(e.path(), e.problem());
    else throw E(e.what());
  }
}

// An open file: its id and the path every message names (for a file being
// written: the target, not its temp file).
struct Hdf5File {
  std::string path;
  Handle id;

  hid_t get() const { return id.get(); }
  [[noreturn]] void fail(const std::string& problem) const;
  // fail, with HDF5's description of the failure it just reported.
  [[noreturn]] void fail_h5(const std::string& problem) const;
  Handle checked(hid_t h, Handle::Closer close, const std::string& what) const;
  void check(herr_t r, const std::string& what) const;
};

// Read-only; refuses a missing file, a file that is not HDF5, and one that
// HDF5 cannot open (truncated or damaged).
Hdf5File open_file(const std::string& path);

// Writes the file atomically (atomic_file.hpp): body fills a new HDF5 file
// created as a temp file next to path, which is then renamed over path.
// Hdf5Error from the helpers; std::runtime_error from the atomic write.
void write_file(const std::string& path, const std::function<void(const Hdf5File&)>& body);

// "int32", "uint64", "float32", "string", ...
std::string type_desc(hid_t type);
std::string dims_str(const std::vector<hsize_t>& dims);  // "[64, 3]"

// ---------------------------------------------------------------- attributes
// Of object `obj`; one value each (scalar), strings variable-length UTF-8
// unless fixed-length is named.
bool has_attr(const Hdf5File& f, const std::string& obj, const std::string& name);
void write_attr_i32(const Hdf5File& f, const std::string& obj, const std::string& name, int32_t v);
void write_attr_i64(const Hdf5File& f, const std::string& obj, const std::string& name, int64_t v);
void write_attr_u64(const Hdf5File& f, const std::string& obj, const std::string& name, uint64_t v);
void write_attr_f32(const Hdf5File& f, const std::string& obj, const std::string& name, float v);
void write_attr_f64(const Hdf5File& f, const std::string& obj, const std::string& name, double v);
void write_attr_string(const Hdf5File& f, const std::string& obj, const std::string& name, const std::string& v);
// A 1-D [n] list (n may be 0).
void write_attr_strings(const Hdf5File& f, const std::string& obj, const std::string& name,
                        const std::vector<std::string>& v);
// Fixed-length ASCII of max(1, v.size()) bytes, NUL-terminated when shorter.
void write_attr_fixed_string(const Hdf5File& f, const std::string& obj, const std::string& name,
                             const std::string& v);

// Missing attributes, other types and more than one value are refused. An
// integer reads as any integer type (converted), a float as any float type;
// strings variable- or fixed-length.
int64_t read_attr_int(const Hdf5File& f, const std::string& obj, const std::string& name);
uint64_t read_attr_u64(const Hdf5File& f, const std::string& obj, const std::string& name);
float read_attr_f32(const Hdf5File& f, const std::string& obj, const std::string& name);
double read_attr_f64(const Hdf5File& f, const std::string& obj, const std::string& name);
std::string read_attr_string(const Hdf5File& f, const std::string& obj, const std::string& name);
std::vector<std::string> read_attr_strings(const Hdf5File& f, const std::string& obj, const std::string& name);

// A group holding one string attribute per entry (written by creating the
// group); an absent group reads as empty.
void write_string_attrs(const Hdf5File& f, const std::string& group, const std::map<std::string, std::string>& attrs);
std::map<std::string, std::string> read_string_attrs(const Hdf5File& f, const std::string& group);

// ---------------------------------------------------------------- groups, links
// True when every component of the absolute path exists.
bool link_exists(const Hdf5File& f, const std::string& path);
// With any missing parent groups.
void create_group(const Hdf5File& f, const std::string& path);
// The paths, relative to group, of everything below it that is not a group.
std::vector<std::string> list_non_groups(const Hdf5File& f, const std::string& group);

// ---------------------------------------------------------------- datasets
// The element types of our files, stored little-endian.
enum class Elem { kU8, kU16, kI32, kI64, kU64, kF32, kF64 };
template <class T>
constexpr Elem elem_of() {
  if constexpr (std::is_same_v<T, uint8_t>) return Elem::kU8;
  else if constexpr (std::is_same_v<T, uint16_t>) return Elem::kU16;
  else if constexpr (std::is_same_v<T, int32_t>) return Elem::kI32;
  else if constexpr (std::is_same_v<T, int64_t>) return Elem::kI64;
  else if constexpr (std::is_same_v<T, uint64_t>) return Elem::kU64;
  else if constexpr (std::is_same_v<T, float>) return Elem::kF32;
  else {
    static_assert(std::is_same_v<T, double>, "no HDF5 element type for T");
    return Elem::kF64;
  }
}

using Dims = std::vector<hsize_t>;  // empty: a scalar
inline Dims dims_of(const std::vector<int64_t>& shape) { return Dims(shape.begin(), shape.end()); }

struct Dataset {
  Handle id;
  std::string path;
  Elem elem = Elem::kU8;
  Dims dims;
};

// Created with any missing parent groups; contiguous.
Dataset create_dataset(const Hdf5File& f, const std::string& path, Elem elem, const Dims& dims);
// Missing, not a dataset, an element type of another class or size (the sign
// is not checked: the value is converted), or other dims are refused.
Dataset open_dataset(const Hdf5File& f, const std::string& path, Elem elem, const Dims& dims);
// The length of a 1-D dataset (of any element type).
hsize_t dataset_length(const Hdf5File& f, const std::string& path);

// The whole dataset, or rows [begin, begin + count) of its first dimension
// (every other dimension whole), from / to one contiguous block.
void write_all(const Hdf5File& f, const Dataset& d, const void* data);
void read_all(const Hdf5File& f, const Dataset& d, void* out);
void write_rows(const Hdf5File& f, const Dataset& d, hsize_t begin, hsize_t count, const void* block);
void read_rows(const Hdf5File& f, const Dataset& d, hsize_t begin, hsize_t count, void* block);

template <class T>
void write_dataset(const Hdf5File& f, const std::string& path, const Dims& dims, const T* data) {
  write_all(f, create_dataset(f, path, elem_of<T>(), dims), data);
}
template <class T>
void read_dataset(const Hdf5File& f, const std::string& path, const Dims& dims, T* out) {
  read_all(f, open_dataset(f, path, elem_of<T>(), dims), out);
}

}  // namespace roctomap::core
