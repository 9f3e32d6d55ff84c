#include "mapping/bundle.hpp"
#include "core/hdf5_handle.hpp"

#include <hdf5.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <utility>

#include "data/types.hpp"
#include "mapping/map_export.hpp"
#include "core/atomic_file.hpp"
#include "core/classes.hpp"
#include "core/hash.hpp"

namespace roctomap::mapping {
namespace {

static_assert(std::endian::native == std::endian::little, "the checksum is defined over little-endian float32 bytes");

constexpr const char* kFormat = "roctomap bundle";

// ---------------------------------------------------------------- HDF5 plumbing

using core::Handle;
using core::QuietHdf5;

// The file being read or written; every error names it.
struct H5File {
  std::string path;
  [[noreturn]] void fail(const std::string& what) const { throw data::DataError(path, what); }
  Handle checked(hid_t id, Handle::Closer close, const std::string& what) const {
    if (id < 0) fail(what);
    return Handle(id, close);
  }
  void check(herr_t r, const std::string& what) const {
    if (r < 0) fail(what);
  }
};

constexpr uint64_t kFnvBasis = core::kFnvOffset;

uint64_t params_checksum(nn::ParamStore& store) {
  uint64_t h = kFnvBasis;
  for (int i = 0; i < store.size(); ++i) {
    const nn::Tensor v = store.value(i);
    h = core::fnv1a(v.data(), static_cast<size_t>(v.numel()) * sizeof(float), h);
  }
  return h;
}

// ---------------------------------------------------------------- writing

Handle vlen_string_type() {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return Handle(t, H5Tclose);
}

void write_attr(const H5File& f, hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                const void* value, hsize_t count = 0) {
  Handle space = count == 0 ? f.checked(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a dataspace")
                            : f.checked(H5Screate_simple(1, &count, nullptr), H5Sclose, "cannot create a dataspace");
  Handle a = f.checked(H5Acreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                       "cannot create attribute '" + name + "'");
  f.check(H5Awrite(a.get(), mem_type, value), "cannot write attribute '" + name + "'");
}

void write_string_attr(const H5File& f, hid_t loc, const std::string& name, const std::string& value) {
  const Handle t = vlen_string_type();
  const char* p = value.c_str();
  write_attr(f, loc, name, t.get(), t.get(), &p);
}

void write_strings_attr(const H5File& f, hid_t loc, const std::string& name, const std::vector<std::string>& values) {
  const Handle t = vlen_string_type();
  std::vector<const char*> p;
  for (const auto& s : values) p.push_back(s.c_str());
  if (p.empty()) {  // an attribute cannot have a zero-length simple dataspace: a null one
    Handle space = f.checked(H5Screate(H5S_NULL), H5Sclose, "cannot create a dataspace");
    Handle a = f.checked(H5Acreate2(loc, name.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                         "cannot create attribute '" + name + "'");
    return;
  }
  write_attr(f, loc, name, t.get(), t.get(), p.data(), p.size());
}

Handle create_group(const H5File& f, hid_t loc, const std::string& name) {
  Handle lcpl = f.checked(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "cannot create a property list");
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  return f.checked(H5Gcreate2(loc, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   "cannot create group '" + name + "'");
}

void write_dataset(const H5File& f, hid_t loc, const std::string& name, const std::vector<hsize_t>& dims,
                   hid_t file_type, hid_t mem_type, const void* data) {
  Handle lcpl = f.checked(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "cannot create a property list");
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle space = dims.empty() ? f.checked(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a dataspace")
                              : f.checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                                          H5Sclose, "cannot create a dataspace");
  Handle d = f.checked(H5Dcreate2(loc, name.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                       H5Dclose, "cannot create dataset '" + name + "'");
  f.check(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write dataset '" + name + "'");
}

void write_model(const H5File& f, hid_t file, const std::string& group, nn::ParamStore& store,
                 const std::string& architecture) {
  Handle g = create_group(f, file, group);
  write_string_attr(f, g.get(), "architecture", architecture);
  const uint64_t sum = params_checksum(store);
  write_attr(f, g.get(), "checksum", H5T_STD_U64LE, H5T_NATIVE_UINT64, &sum);
  Handle params = create_group(f, g.get(), "params");
  std::vector<std::string> names;
  for (int i = 0; i < store.size(); ++i) {
    const auto& e = store.entry(i);
    names.push_back(e.name);
    const std::vector<int64_t> shape = e.shape.vec();
    const std::vector<hsize_t> dims(shape.begin(), shape.end());
    write_dataset(f, params.get(), e.name, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, store.value(i).data());
  }
  write_strings_attr(f, params.get(), "names", names);
}

// ---------------------------------------------------------------- reading

bool link_exists(hid_t loc, const std::string& path) {
  // Each component must exist before the next is asked for.
  size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string part = path.substr(0, pos);
    if (H5Lexists(loc, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

std::vector<std::string> read_strings_attr(const H5File& f, hid_t loc, const std::string& obj, const std::string& name) {
  const std::string label = "attribute '" + name + "' of " + obj;
  if (H5Aexists(loc, name.c_str()) <= 0) f.fail("no " + label);
  Handle a = f.checked(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose, "cannot open " + label);
  Handle t = f.checked(H5Aget_type(a.get()), H5Tclose, "cannot read the type of " + label);
  if (H5Tget_class(t.get()) != H5T_STRING) f.fail(label + " is not a string");
  Handle space = f.checked(H5Aget_space(a.get()), H5Sclose, "cannot read the shape of " + label);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) f.fail("cannot read the shape of " + label);
  std::vector<std::string> out;
  if (n == 0) return out;
  if (H5Tis_variable_str(t.get()) > 0) {
    Handle mem = vlen_string_type();
    std::vector<char*> p(static_cast<size_t>(n), nullptr);
    f.check(H5Aread(a.get(), mem.get(), p.data()), "cannot read " + label);
    for (char* s : p) out.emplace_back(s ? s : "");
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, p.data());
  } else {
    const size_t size = H5Tget_size(t.get());
    std::vector<char> buf(size * static_cast<size_t>(n));
    Handle mem = f.checked(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
    H5Tset_size(mem.get(), size);
    f.check(H5Aread(a.get(), mem.get(), buf.data()), "cannot read " + label);
    for (hssize_t i = 0; i < n; ++i) {
      const char* s = buf.data() + i * size;
      out.emplace_back(s, strnlen(s, size));
    }
  }
  return out;
}

std::string read_string_attr(const H5File& f, hid_t loc, const std::string& obj, const std::string& name) {
  const auto v = read_strings_attr(f, loc, obj, name);
  if (v.size() != 1) f.fail("attribute '" + name + "' of " + obj + " is not one string");
  return v[0];
}

template <class T>
T read_number_attr(const H5File& f, hid_t loc, const std::string& obj, const std::string& name, hid_t mem_type,
                   H5T_class_t want) {
  const std::string label = "attribute '" + name + "' of " + obj;
  if (H5Aexists(loc, name.c_str()) <= 0) f.fail("no " + label);
  Handle a = f.checked(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose, "cannot open " + label);
  Handle t = f.checked(H5Aget_type(a.get()), H5Tclose, "cannot read the type of " + label);
  if (H5Tget_class(t.get()) != want) f.fail(label + " has the wrong type");
  T v{};
  f.check(H5Aread(a.get(), mem_type, &v), "cannot read " + label);
  return v;
}

// Fills `store` from GROUP/params: exactly the store's parameters, each
// float32 with the entry's shape, and the group's checksum.
void read_model(const H5File& f, hid_t file, const std::string& group, nn::ParamStore& store,
                const std::string& architecture) {
  Handle g = f.checked(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group " + group);
  const std::string arch = read_string_attr(f, g.get(), group, "architecture");
  if (arch != architecture)
    f.fail(group.substr(1) + " architecture '" + arch + "', this build runs '" + architecture + "'");
  if (!link_exists(g.get(), "params")) f.fail("no group " + group + "/params");
  Handle params = f.checked(H5Gopen2(g.get(), "params", H5P_DEFAULT), H5Gclose, "cannot open " + group + "/params");
  const auto names = read_strings_attr(f, params.get(), group + "/params", "names");
  if (static_cast<int>(names.size()) != store.size())
    f.fail(group + "/params holds " + std::to_string(names.size()) + " parameters, the model has " +
           std::to_string(store.size()));
  std::vector<std::vector<float>> values(store.size());
  for (int i = 0; i < store.size(); ++i) {
    const auto& e = store.entry(i);
    const std::string where = group + "/params/" + e.name;
    if (names[i] != e.name) f.fail(group + "/params@names[" + std::to_string(i) + "] is '" + names[i] + "', expected '" + e.name + "'");
    if (!link_exists(params.get(), e.name)) f.fail("no dataset " + where);
    Handle d = f.checked(H5Dopen2(params.get(), e.name.c_str(), H5P_DEFAULT), H5Dclose, "cannot open " + where);
    Handle t = f.checked(H5Dget_type(d.get()), H5Tclose, "cannot read the type of " + where);
    if (H5Tget_class(t.get()) != H5T_FLOAT || H5Tget_size(t.get()) != 4) f.fail(where + " is not float32");
    Handle space = f.checked(H5Dget_space(d.get()), H5Sclose, "cannot read the shape of " + where);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(std::max(rank, 0));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    if (std::vector<int64_t>(dims.begin(), dims.end()) != e.shape.vec())
      f.fail(where + " has the wrong shape (" + e.shape.str() + " expected)");
    values[i].resize(store.value(i).numel());
    f.check(H5Dread(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values[i].data()), "cannot read " + where);
  }
  uint64_t h = kFnvBasis;
  for (const auto& v : values) h = core::fnv1a(v.data(), v.size() * sizeof(float), h);
  if (h != read_number_attr<uint64_t>(f, g.get(), group, "checksum", H5T_NATIVE_UINT64, H5T_INTEGER))
    f.fail(group + ": checksum mismatch: file is corrupt");
  // Everything checked: only now is the store written.
  for (int i = 0; i < store.size(); ++i) std::copy(values[i].begin(), values[i].end(), store.value(i).data());
}

// ---------------------------------------------------------------- config JSON

nlohmann::json ground_json(const GroundConfig& g) {
  return {{"cell_size", g.cell_size},       {"grid_radius", g.grid_radius},
          {"min_cell_points", g.min_cell_points}, {"lpr_count", g.lpr_count},
          {"seed_height", g.seed_height},   {"fit_iterations", g.fit_iterations},
          {"distance_threshold", g.distance_threshold}, {"max_slope_deg", g.max_slope_deg},
          {"max_step", g.max_step}};
}

template <class T>
void get(const nlohmann::json& j, const std::string& where, const char* key, T& out) {
  if (!j.is_object() || !j.contains(key)) throw std::invalid_argument("config: no '" + where + key + "'");
  try {
    out = j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw std::invalid_argument("config: '" + where + key + "' has the wrong type");
  }
}

}  // namespace

nlohmann::json pipeline_config_json(const PipelineConfig& c) {
  const DetectorConfig& d = c.detector;
  const OccupancyConfig& o = c.occupancy;
  return {{"detector",
           {{"ground", ground_json(d.ground)},
            {"cluster",
             {{"band_widths", d.cluster.band_widths},
              {"base_tolerance", d.cluster.base_tolerance},
              {"tolerance_step", d.cluster.tolerance_step},
              {"min_cluster_size", d.cluster.min_cluster_size},
              {"max_cluster_size", d.cluster.max_cluster_size}}},
            {"max_points_per_cluster", d.max_points_per_cluster},
            {"unclustered_background_prob", d.unclustered_background_prob}}},
          {"map",
           {{"resolution", o.resolution},
            {"max_range", o.max_range},
            {"prob_hit", o.prob_hit},
            {"prob_miss", o.prob_miss},
            {"clamp_min", o.clamp_min},
            {"clamp_max", o.clamp_max},
            {"retention_s", o.retention_s},
            {"fusion", c.fusion},
            {"mntd", c.mntd}}}};
}

PipelineConfig pipeline_config_from_json(const nlohmann::json& j) {
  PipelineConfig c;
  nlohmann::json det, ground, cluster, map;
  get(j, "", "detector", det);
  get(det, "detector.", "ground", ground);
  get(det, "detector.", "cluster", cluster);
  get(j, "", "map", map);
  GroundConfig& g = c.detector.ground;
  const std::string gw = "detector.ground.";
  get(ground, gw, "cell_size", g.cell_size);
  get(ground, gw, "grid_radius", g.grid_radius);
  get(ground, gw, "min_cell_points", g.min_cell_points);
  get(ground, gw, "lpr_count", g.lpr_count);
  get(ground, gw, "seed_height", g.seed_height);
  get(ground, gw, "fit_iterations", g.fit_iterations);
  get(ground, gw, "distance_threshold", g.distance_threshold);
  get(ground, gw, "max_slope_deg", g.max_slope_deg);
  get(ground, gw, "max_step", g.max_step);
  ClusterConfig& k = c.detector.cluster;
  const std::string cw = "detector.cluster.";
  get(cluster, cw, "band_widths", k.band_widths);
  get(cluster, cw, "base_tolerance", k.base_tolerance);
  get(cluster, cw, "tolerance_step", k.tolerance_step);
  get(cluster, cw, "min_cluster_size", k.min_cluster_size);
  get(cluster, cw, "max_cluster_size", k.max_cluster_size);
  get(det, "detector.", "max_points_per_cluster", c.detector.max_points_per_cluster);
  get(det, "detector.", "unclustered_background_prob", c.detector.unclustered_background_prob);
  OccupancyConfig& o = c.occupancy;
  get(map, "map.", "resolution", o.resolution);
  get(map, "map.", "max_range", o.max_range);
  get(map, "map.", "prob_hit", o.prob_hit);
  get(map, "map.", "prob_miss", o.prob_miss);
  get(map, "map.", "clamp_min", o.clamp_min);
  get(map, "map.", "clamp_max", o.clamp_max);
  get(map, "map.", "retention_s", o.retention_s);
  get(map, "map.", "fusion", c.fusion);
  get(map, "map.", "mntd", c.mntd);
  return c;
}

BundleContents BundleContents::with_default_models(bool with_fusion) {
  BundleContents b;
  b.detector_store = std::make_unique<nn::ParamStore>();
  b.detector = std::make_unique<nn::PointNet>(*b.detector_store);
  if (with_fusion) {
    b.fusion_store = std::make_unique<nn::ParamStore>();
    b.fusion = std::make_unique<nn::FusionLstm>(*b.fusion_store);
  }
  b.class_names = roctomap::class_names();
  for (int k = 0; k < kNumClasses; ++k) b.class_colours.push_back(class_colour(k));
  return b;
}

void write_bundle(const std::string& path, const BundleContents& c) {
  if (!c.detector) throw std::invalid_argument("write_bundle: the bundle has no detector");
  if (c.class_names.size() != c.class_colours.size())
    throw std::invalid_argument("write_bundle: " + std::to_string(c.class_names.size()) + " class names but " +
                                std::to_string(c.class_colours.size()) + " colours");
  const QuietHdf5 quiet;
  core::AtomicWrite out(path);
  {
    const H5File f{path};
    Handle file = f.checked(H5Fcreate(out.temp().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                            "cannot create the file");
    const hid_t root = file.get();
    write_string_attr(f, root, "format", kFormat);
    const int32_t version = kBundleFormatVersion;
    write_attr(f, root, "bundle_version", H5T_STD_I32LE, H5T_NATIVE_INT32, &version);
    write_strings_attr(f, root, "class_names", c.class_names);
    write_string_attr(f, root, "class_map_yaml", c.class_map_yaml);
    write_string_attr(f, root, "config", pipeline_config_json(c.config).dump(2));
    std::vector<uint8_t> colours;
    for (const Rgb& col : c.class_colours) colours.insert(colours.end(), {col.r, col.g, col.b});
    write_dataset(f, root, "class_colours", {c.class_colours.size(), 3}, H5T_STD_U8LE, H5T_NATIVE_UINT8,
                  colours.data());
    write_model(f, root, "detector", *c.detector_store, c.detector->architecture());
    if (c.fusion) write_model(f, root, "fusion", *c.fusion_store, c.fusion->architecture());
    f.check(H5Fflush(root, H5F_SCOPE_LOCAL), "cannot flush the file");
  }
  out.commit();
}

BundleContents read_bundle(const std::string& path) {
  const QuietHdf5 quiet;
  const H5File f{path};
  if (!std::filesystem::exists(path) || H5Fis_hdf5(path.c_str()) <= 0) f.fail("not a readable HDF5 file");
  Handle file = f.checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "not a readable HDF5 file");
  const hid_t root = file.get();
  if (H5Aexists(root, "format") <= 0 || read_string_attr(f, root, "/", "format") != kFormat)
    f.fail("not a roctomap bundle (no @format = '" + std::string(kFormat) + "'; a weight file is read by load_weights)");
  const int32_t version = read_number_attr<int32_t>(f, root, "/", "bundle_version", H5T_NATIVE_INT32, H5T_INTEGER);
  if (version != kBundleFormatVersion)
    f.fail("bundle format version " + std::to_string(version) + ", this build reads version " +
           std::to_string(kBundleFormatVersion));

  const bool with_fusion = link_exists(root, "fusion");
  BundleContents c = BundleContents::with_default_models(with_fusion);
  c.class_names = read_strings_attr(f, root, "/", "class_names");
  c.class_map_yaml = read_string_attr(f, root, "/", "class_map_yaml");
  try {
    c.config = pipeline_config_from_json(nlohmann::json::parse(read_string_attr(f, root, "/", "config")));
  } catch (const std::exception& e) {  // parse errors and missing fields
    f.fail(std::string("invalid @config: ") + e.what());
  }
  // Colours
  if (!link_exists(root, "class_colours")) f.fail("no dataset /class_colours");
  {
    Handle d = f.checked(H5Dopen2(root, "class_colours", H5P_DEFAULT), H5Dclose, "cannot open /class_colours");
    Handle space = f.checked(H5Dget_space(d.get()), H5Sclose, "cannot read the shape of /class_colours");
    hsize_t dims[2] = {0, 0};
    if (H5Sget_simple_extent_ndims(space.get()) != 2 || (H5Sget_simple_extent_dims(space.get(), dims, nullptr), dims[1] != 3) ||
        dims[0] != c.class_names.size())
      f.fail("/class_colours is not [" + std::to_string(c.class_names.size()) + ", 3]");
    std::vector<uint8_t> v(dims[0] * 3);
    f.check(H5Dread(d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "cannot read /class_colours");
    c.class_colours.clear();
    for (size_t k = 0; k < dims[0]; ++k) c.class_colours.push_back({v[3 * k], v[3 * k + 1], v[3 * k + 2]});
  }
  if (static_cast<int64_t>(c.class_names.size()) != c.detector->config().num_classes)
    f.fail(std::to_string(c.class_names.size()) + " class names, the detector has " +
           std::to_string(c.detector->config().num_classes) + " outputs");
  if (!link_exists(root, "detector")) f.fail("no group /detector");
  read_model(f, root, "/detector", *c.detector_store, c.detector->architecture());
  if (c.fusion) read_model(f, root, "/fusion", *c.fusion_store, c.fusion->architecture());
  return c;
}

}  // namespace roctomap::mapping
