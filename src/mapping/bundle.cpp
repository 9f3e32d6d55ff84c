#include "mapping/bundle.hpp"

#include <algorithm>
#include <bit>
#include <stdexcept>

#include "core/classes.hpp"
#include "core/hash.hpp"
#include "core/hdf5_io.hpp"
#include "data/types.hpp"
#include "mapping/map_export.hpp"

namespace roctomap::mapping {
namespace {

static_assert(std::endian::native == std::endian::little, "the checksum is defined over little-endian float32 bytes");

constexpr const char* kFormat = "roctomap bundle";

// HDF5 plumbing: core/hdf5_io.hpp; its core::Hdf5Error leaves the public
// functions as data::DataError (same message).
using core::Hdf5File;

uint64_t params_checksum(nn::ParamStore& store) {
  uint64_t h = core::kFnvOffset;
  for (int i = 0; i < store.size(); ++i) {
    const nn::Tensor v = store.value(i);
    h = core::fnv1a(v.data(), static_cast<size_t>(v.numel()) * sizeof(float), h);
  }
  return h;
}

// GROUP @architecture, @checksum, GROUP/params/<name> and GROUP/params @names.
void write_model(const Hdf5File& f, const std::string& group, nn::ParamStore& store,
                 const std::string& architecture) {
  core::create_group(f, group);
  core::write_attr_string(f, group, "architecture", architecture);
  core::write_attr_u64(f, group, "checksum", params_checksum(store));
  core::create_group(f, group + "/params");
  std::vector<std::string> names;
  for (int i = 0; i < store.size(); ++i) {
    const auto& e = store.entry(i);
    names.push_back(e.name);
    core::write_dataset(f, group + "/params/" + e.name, core::dims_of(e.shape.vec()), store.value(i).data());
  }
  core::write_attr_strings(f, group + "/params", "names", names);
}

// Fills `store` from GROUP/params: exactly the store's parameters, each
// float32 with the entry's shape, and the group's checksum.
void read_model(const Hdf5File& f, const std::string& group, nn::ParamStore& store, const std::string& architecture) {
  const std::string arch = core::read_attr_string(f, group, "architecture");
  if (arch != architecture)
    f.fail(group.substr(1) + " architecture '" + arch + "', this build runs '" + architecture + "'");
  const std::string params = group + "/params";
  if (!core::link_exists(f, params)) f.fail("missing group " + params);
  const auto names = core::read_attr_strings(f, params, "names");
  if (static_cast<int>(names.size()) != store.size())
    f.fail(params + " holds " + std::to_string(names.size()) + " parameters, the model has " +
           std::to_string(store.size()));
  std::vector<std::vector<float>> values(store.size());
  uint64_t h = core::kFnvOffset;
  for (int i = 0; i < store.size(); ++i) {
    const auto& e = store.entry(i);
    if (names[i] != e.name)
      f.fail(params + "@names[" + std::to_string(i) + "] is '" + names[i] + "', expected '" + e.name + "'");
    values[i].resize(store.value(i).numel());
    core::read_dataset(f, params + "/" + e.name, core::dims_of(e.shape.vec()), values[i].data());
    h = core::fnv1a(values[i].data(), values[i].size() * sizeof(float), h);
  }
  if (h != core::read_attr_u64(f, group, "checksum")) f.fail(group + ": checksum mismatch: file is corrupt");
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
              {"max_cluster_size", d.cluster.max_cluster_size},
              {"merge_across_bands", d.cluster.merge_across_bands}}},
            {"max_points_per_cluster", d.max_points_per_cluster},
            {"z_from_ground", d.z_from_ground},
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
  // Bundles written before the merge clustered band by band.
  k.merge_across_bands = false;
  if (cluster.is_object() && cluster.contains("merge_across_bands"))
    get(cluster, cw, "merge_across_bands", k.merge_across_bands);
  get(det, "detector.", "max_points_per_cluster", c.detector.max_points_per_cluster);
  // Bundles written before the ground-relative input centred every coordinate.
  c.detector.z_from_ground = false;
  if (det.is_object() && det.contains("z_from_ground")) get(det, "detector.", "z_from_ground", c.detector.z_from_ground);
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
  core::rethrow_as<data::DataError>([&] {
    core::write_file(path, [&](const Hdf5File& f) {
      core::write_attr_string(f, "/", "format", kFormat);
      core::write_attr_i32(f, "/", "bundle_version", kBundleFormatVersion);
      core::write_attr_strings(f, "/", "class_names", c.class_names);
      core::write_attr_string(f, "/", "class_map_yaml", c.class_map_yaml);
      core::write_attr_string(f, "/", "config", pipeline_config_json(c.config).dump(2));
      std::vector<uint8_t> colours;
      for (const Rgb& col : c.class_colours) colours.insert(colours.end(), {col.r, col.g, col.b});
      core::write_dataset(f, "/class_colours", {c.class_colours.size(), 3}, colours.data());
      write_model(f, "/detector", *c.detector_store, c.detector->architecture());
      if (c.fusion) write_model(f, "/fusion", *c.fusion_store, c.fusion->architecture());
    });
  });
}

BundleContents read_bundle(const std::string& path) {
  const core::QuietHdf5 quiet;
  return core::rethrow_as<data::DataError>([&] {
    const Hdf5File f = [&] {
      try {
        return core::open_file(path);
      } catch (const core::Hdf5Error& e) {
        throw core::Hdf5Error(path, "not a readable HDF5 file (" + e.problem() + ")");
      }
    }();
    if (!core::has_attr(f, "/", "format") || core::read_attr_string(f, "/", "format") != kFormat)
      f.fail("not a roctomap bundle (no @format = '" + std::string(kFormat) + "'; a weight file is read by load_weights)");
    const int64_t version = core::read_attr_int(f, "/", "bundle_version");
    if (version != kBundleFormatVersion)
      f.fail("bundle format version " + std::to_string(version) + ", this build reads version " +
             std::to_string(kBundleFormatVersion));

    BundleContents c = BundleContents::with_default_models(core::link_exists(f, "/fusion"));
    c.class_names = core::read_attr_strings(f, "/", "class_names");
    c.class_map_yaml = core::read_attr_string(f, "/", "class_map_yaml");
    try {
      c.config = pipeline_config_from_json(nlohmann::json::parse(core::read_attr_string(f, "/", "config")));
    } catch (const core::Hdf5Error&) {
      throw;
    } catch (const std::exception& e) {  // parse errors and missing fields
      f.fail(std::string("invalid @config: ") + e.what());
    }
    const hsize_t K = c.class_names.size();
    std::vector<uint8_t> colours(K * 3);
    core::read_dataset(f, "/class_colours", {K, 3}, colours.data());
    c.class_colours.clear();
    for (size_t k = 0; k < K; ++k) c.class_colours.push_back({colours[3 * k], colours[3 * k + 1], colours[3 * k + 2]});
    if (static_cast<int64_t>(K) != c.detector->config().num_classes)
      f.fail(std::to_string(K) + " class names, the detector has " + std::to_string(c.detector->config().num_classes) +
             " outputs");
    if (!core::link_exists(f, "/detector")) f.fail("missing group /detector");
    read_model(f, "/detector", *c.detector_store, c.detector->architecture());
    if (c.fusion) read_model(f, "/fusion", *c.fusion_store, c.fusion->architecture());
    return c;
  });
}

}  // namespace roctomap::mapping
