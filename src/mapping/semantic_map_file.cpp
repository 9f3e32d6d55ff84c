// The semantic map's HDF5 file (layout in docs/DESIGN.md, "Semantic map"):
// occupancy (the OctoMap tree stream and the retention times), the payload in
// slot order, and the config, in one file written atomically.
#include "mapping/semantic_map_file.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/hdf5_io.hpp"
#include "data/types.hpp"

namespace roctomap::mapping::map_file {
namespace {

inline constexpr int kSemanticMapFormatVersion = 1;
inline constexpr const char* kSemanticMapFormat = "roctomap-semantic-map";
constexpr hsize_t kClasses = std::tuple_size_v<decltype(CellView::probs)>;

using core::Dims;
using core::Hdf5File;

void write_config(const Hdf5File& f, const SemanticMap& map, const nn::FusionLstm* lstm, const CellStore& s) {
  const SemanticMapConfig& config = map.config();
  core::write_attr_string(f, "/", "format", kSemanticMapFormat);
  core::write_attr_i64(f, "/", "format_version", kSemanticMapFormatVersion);
  core::write_attr_string(f, "/", "fusion", fusion_type_name(config.fusion));
  core::write_attr_string(f, "/", "mntd", config.mntd.str());
  core::write_attr_f64(f, "/", "bayes_min_prob", static_cast<double>(config.bayes_min_prob));
  core::write_attr_string(f, "/", "lstm_architecture", lstm && s.with_state() ? lstm->architecture() : std::string());
  const OccupancyConfig& oc = map.occupancy().config();
  core::write_attr_f64(f, "/", "resolution", oc.resolution);
  core::write_attr_f64(f, "/", "max_range", oc.max_range);
  core::write_attr_f64(f, "/", "prob_hit", oc.prob_hit);
  core::write_attr_f64(f, "/", "prob_miss", oc.prob_miss);
  core::write_attr_f64(f, "/", "clamp_min", oc.clamp_min);
  core::write_attr_f64(f, "/", "clamp_max", oc.clamp_max);
  core::write_attr_f64(f, "/", "retention_s", oc.retention_s);
  core::write_attr_i64(f, "/", "state_layers", s.with_state() ? s.layers() : 0);
  core::write_attr_i64(f, "/", "state_hidden", s.with_state() ? s.hidden() : 0);
}

// The config a map was saved with; checks the LSTM for nap and lstm fusion.
SemanticMapConfig read_config(const Hdf5File& f, const nn::FusionLstm* lstm) {
  if (!core::has_attr(f, "/", "format") || core::read_attr_string(f, "/", "format") != kSemanticMapFormat)
    f.fail(std::string("not a semantic map (no attribute format = '") + kSemanticMapFormat + "')");
  const int64_t version = core::read_attr_int(f, "/", "format_version");
  if (version != kSemanticMapFormatVersion)
    f.fail("format version " + std::to_string(version) + ", this build reads version " +
           std::to_string(kSemanticMapFormatVersion));

  SemanticMapConfig config;
  try {
    config.fusion = parse_fusion_type(core::read_attr_string(f, "/", "fusion"));
    config.mntd = Mntd::parse(core::read_attr_string(f, "/", "mntd"));
  } catch (const std::invalid_argument& e) {
    f.fail(e.what());
  }
  config.bayes_min_prob = static_cast<float>(core::read_attr_f64(f, "/", "bayes_min_prob"));
  OccupancyConfig& oc = config.occupancy;
  oc.resolution = core::read_attr_f64(f, "/", "resolution");
  oc.max_range = core::read_attr_f64(f, "/", "max_range");
  oc.prob_hit = core::read_attr_f64(f, "/", "prob_hit");
  oc.prob_miss = core::read_attr_f64(f, "/", "prob_miss");
  oc.clamp_min = core::read_attr_f64(f, "/", "clamp_min");
  oc.clamp_max = core::read_attr_f64(f, "/", "clamp_max");
  oc.retention_s = core::read_attr_f64(f, "/", "retention_s");
  if (!(oc.resolution > 0 && std::isfinite(oc.resolution)) || !(oc.prob_hit > 0 && oc.prob_hit < 1) ||
      !(oc.prob_miss > 0 && oc.prob_miss < 1) || !(oc.clamp_min > 0 && oc.clamp_min <= oc.clamp_max && oc.clamp_max < 1))
    f.fail("bad occupancy config (resolution, hit/miss probabilities or clamping)");
  const std::string arch = core::read_attr_string(f, "/", "lstm_architecture");
  const int64_t L = core::read_attr_int(f, "/", "state_layers"), H = core::read_attr_int(f, "/", "state_hidden");
  if (config.fusion != FusionType::kBayes) {
    if (!lstm)
      throw std::invalid_argument(f.path + ": a '" + fusion_type_name(config.fusion) + "' map needs a fusion LSTM");
    if (arch != lstm->architecture() || L != lstm->config().num_layers || H != lstm->config().hidden)
      f.fail("the map was made with the fusion LSTM '" + arch + "', not '" + lstm->architecture() + "'");
  }
  return config;
}

void read_occupancy(const Hdf5File& f, OccupancyMap& occupancy) {
  const hsize_t tree_bytes = core::dataset_length(f, "/occupancy/tree");
  std::string tree(tree_bytes, '\0');
  core::read_dataset(f, "/occupancy/tree", {tree_bytes}, reinterpret_cast<uint8_t*>(tree.data()));
  const hsize_t r = core::dataset_length(f, "/occupancy/retention_keys");
  std::vector<uint64_t> retention_keys(r);
  std::vector<double> retention_times(r);
  core::read_dataset(f, "/occupancy/retention_keys", {r}, retention_keys.data());
  core::read_dataset(f, "/occupancy/retention_times", {r}, retention_times.data());
  for (size_t i = 0; i < r; ++i) {
    if (retention_keys[i] >> 48) f.fail("retention key " + std::to_string(retention_keys[i]) + " is not an OcTree key");
    if (!std::isfinite(retention_times[i])) f.fail("a retention time is not finite");
  }
  try {
    std::istringstream in(tree);
    occupancy.read(in, retention_keys, retention_times);
  } catch (const std::exception& e) {
    f.fail(std::string("bad occupancy tree: ") + e.what());
  }
}

// The payload, in slot order, so that the loaded map continues exactly as the saved one.
void read_payload(const Hdf5File& f, CellStore& s) {
  const CellColumns c = read_cell_columns(f);
  const hsize_t n = c.size();
  s.reserve(n);
  for (uint32_t i = 0; i < n; ++i) {
    if (s.find_or_add(c.keys[i]) != i) f.fail("cell key " + std::to_string(c.keys[i]) + " appears twice");
    std::copy(c.probs.begin() + i * kClasses, c.probs.begin() + (i + 1) * kClasses, s.probs(i));
    s.last_time(i) = c.last_time[i];
    s.last_frame(i) = c.last_frame[i];
    s.observations(i) = c.observations[i];
  }
  if (!s.with_state()) return;
  // [n, 2, L, H]: h then c per cell, read chunk by chunk of the store.
  const auto L = static_cast<hsize_t>(s.layers()), H = static_cast<hsize_t>(s.hidden());
  const core::Dataset d = core::open_dataset(f, "/cells/state", core::Elem::kF32, {n, 2, L, H});
  for (hsize_t b = 0; b < n; b += CellStore::kChunkSlots) {
    const hsize_t count = std::min<hsize_t>(CellStore::kChunkSlots, n - b);
    float* block = s.h(static_cast<uint32_t>(b));
    core::read_rows(f, d, b, count, block);
    for (hsize_t i = 0; i < count * 2 * L * H; ++i)
      if (!std::isfinite(block[i]))
        f.fail("the LSTM state of cell " + std::to_string(b + i / (2 * L * H)) + " is not finite");
  }
}

}  // namespace

CellColumns read_cell_columns(const Hdf5File& f) {
  const hsize_t n = core::dataset_length(f, "/cells/keys");
  CellColumns c;
  c.keys.resize(n);
  c.probs.resize(n * kClasses);
  c.last_time.resize(n);
  c.last_frame.resize(n);
  c.observations.resize(n);
  core::read_dataset(f, "/cells/keys", {n}, c.keys.data());
  core::read_dataset(f, "/cells/probs", {n, kClasses}, c.probs.data());
  core::read_dataset(f, "/cells/last_time", {n}, c.last_time.data());
  core::read_dataset(f, "/cells/last_frame", {n}, c.last_frame.data());
  core::read_dataset(f, "/cells/observations", {n}, c.observations.data());
  for (hsize_t i = 0; i < n; ++i) {
    if (c.keys[i] >> 48) f.fail("cell key " + std::to_string(c.keys[i]) + " is not an OcTree key");
    for (hsize_t k = 0; k < kClasses; ++k)
      if (!(c.probs[i * kClasses + k] >= 0.0f && c.probs[i * kClasses + k] <= 1.0f))
        f.fail("the class probabilities of cell " + std::to_string(i) + " are not in [0, 1]");
    if (!std::isfinite(c.last_time[i]) || c.observations[i] < 0)
      f.fail("cell " + std::to_string(i) + " has a non-finite time or a negative observation count");
  }
  return c;
}

void save(const std::string& path, const SemanticMap& map, const nn::FusionLstm* lstm, const CellStore& s) {
  std::ostringstream tree_stream;
  std::vector<uint64_t> retention_keys;
  std::vector<double> retention_times;
  map.occupancy().write(tree_stream, &retention_keys, &retention_times);
  const std::string tree = std::move(tree_stream).str();

  const hsize_t n = s.size();
  std::vector<float> probs(n * kClasses);
  std::vector<double> last_time(n);
  std::vector<int64_t> last_frame(n), observations(n);
  std::vector<uint64_t> keys(n);
  for (uint32_t i = 0; i < n; ++i) {
    keys[i] = s.key(i);
    std::copy(s.probs(i), s.probs(i) + kClasses, probs.begin() + i * kClasses);
    last_time[i] = s.last_time(i);
    last_frame[i] = s.last_frame(i);
    observations[i] = s.observations(i);
  }

  try {
    core::write_file(path, [&](const Hdf5File& f) {
      write_config(f, map, lstm, s);
      core::write_dataset(f, "/occupancy/tree", {tree.size()}, reinterpret_cast<const uint8_t*>(tree.data()));
      core::write_dataset(f, "/occupancy/retention_keys", {retention_keys.size()}, retention_keys.data());
      core::write_dataset(f, "/occupancy/retention_times", {retention_times.size()}, retention_times.data());
      core::write_dataset(f, "/cells/keys", {n}, keys.data());
      core::write_dataset(f, "/cells/probs", {n, kClasses}, probs.data());
      core::write_dataset(f, "/cells/last_time", {n}, last_time.data());
      core::write_dataset(f, "/cells/last_frame", {n}, last_frame.data());
      core::write_dataset(f, "/cells/observations", {n}, observations.data());
      if (!s.with_state()) return;
      // [n, 2, L, H]: h then c per cell, written chunk by chunk of the store.
      const auto L = static_cast<hsize_t>(s.layers()), H = static_cast<hsize_t>(s.hidden());
      const core::Dataset d = core::create_dataset(f, "/cells/state", core::Elem::kF32, {n, 2, L, H});
      for (hsize_t b = 0; b < n; b += CellStore::kChunkSlots)
        core::write_rows(f, d, b, std::min<hsize_t>(CellStore::kChunkSlots, n - b), s.h(static_cast<uint32_t>(b)));
    });
  } catch (const core::Hdf5Error& e) {
    throw std::runtime_error(std::string("cannot save the map: ") + e.what());
  }
}

std::unique_ptr<SemanticMap> load(const std::string& path, const nn::FusionLstm* lstm, PartsOf parts_of) {
  core::QuietHdf5 quiet;
  return core::rethrow_as<data::DataError>([&] {
    const Hdf5File f = core::open_file(path);
    const SemanticMapConfig config = read_config(f, lstm);
    std::unique_ptr<SemanticMap> map;
    try {
      map = std::make_unique<SemanticMap>(config, lstm);
    } catch (const std::invalid_argument& e) {
      f.fail(std::string("bad config: ") + e.what());
    }
    const MapParts parts = parts_of(*map);
    read_occupancy(f, parts.occupancy);
    if (parts.occupancy.tree().getResolution() != config.occupancy.resolution)
      f.fail("the tree's resolution differs from the map's");
    read_payload(f, parts.store);
    return map;
  });
}

}  // namespace roctomap::mapping::map_file
