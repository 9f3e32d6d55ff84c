// The Recurrent-OctoMap (Sec. III-C, III-D): occupancy, Eq. 7 pooling, fusion,
// and the map's HDF5 file (layout in docs/DESIGN.md, "Semantic map").
#include "mapping/semantic_map.hpp"
#include "core/hdf5_handle.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "mapping/cell_pooling.hpp"
#include "mapping/cell_store.hpp"
#include "mapping/fusion.hpp"
#include "core/atomic_file.hpp"
#include "core/timing.hpp"

namespace roctomap::mapping {

inline constexpr int kSemanticMapFormatVersion = 1;
inline constexpr const char* kSemanticMapFormat = "roctomap-semantic-map";

struct SemanticMap::Impl {
  Impl(const SemanticMapConfig& config, const nn::FusionLstm* lstm, int64_t layers, int64_t hidden, int64_t classes)
      : store(layers, hidden, classes, config.fusion != FusionType::kBayes),
        fusion(config.fusion, config.mntd, config.bayes_min_prob, lstm) {}

  CellStore store;
  Fusion fusion;
  // Per-scan buffers, reused.
  ScanObservations obs;
  std::vector<float> world;                        // [n, 3]
  ScanInsertion insertion;
  CellPooling pooling;                             // Eq. 7
  std::vector<uint32_t> slots;                     // [M]
};

namespace {

using core::Clock;
using core::ms_since;

constexpr int64_t kClasses = 4;  // CellView::probs


// ---------------------------------------------------------------- HDF5 plumbing

using core::Handle;
using core::QuietHdf5;

// An open file and the path every message names.
struct H5File {
  std::string path;
  Handle id;
  hid_t get() const { return id.get(); }
};

[[noreturn]] void fail(const H5File& f, const std::string& what) { throw data::DataError(f.path, what); }

Handle checked(hid_t id, Handle::Closer close, const H5File& f, const std::string& what) {
  if (id < 0) fail(f, what);
  return Handle(id, close);
}

void check(herr_t r, const H5File& f, const std::string& what) {
  if (r < 0) fail(f, what);
}

Handle space_of(const std::vector<hsize_t>& dims, const H5File& f) {
  if (dims.empty()) return checked(H5Screate(H5S_SCALAR), H5Sclose, f, "cannot create a dataspace");
  return checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, f,
                 "cannot create a dataspace");
}

hsize_t numel(const std::vector<hsize_t>& dims) {
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  return n;
}

// ---- writing

void write_attr(const H5File& f, const char* name, hid_t file_type, hid_t mem_type, const void* value) {
  Handle space = space_of({}, f);
  Handle a = checked(H5Acreate2(f.get(), name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, f,
                     std::string("cannot create attribute '") + name + "'");
  check(H5Awrite(a.get(), mem_type, value), f, std::string("cannot write attribute '") + name + "'");
}

void write_attr(const H5File& f, const char* name, double v) { write_attr(f, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v); }
void write_attr(const H5File& f, const char* name, int64_t v) { write_attr(f, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v); }
void write_attr(const H5File& f, const char* name, const std::string& v) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  const char* p = v.c_str();
  write_attr(f, name, t.get(), t.get(), &p);
}

Handle create_dataset(const H5File& f, const std::string& name, hid_t file_type, const std::vector<hsize_t>& dims) {
  Handle lcpl = checked(H5Pcreate(H5P_LINK_CREATE), H5Pclose, f, "cannot create a property list");
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), f, "cannot set a property list");
  Handle space = space_of(dims, f);
  return checked(H5Dcreate2(f.get(), name.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose, f, "cannot create dataset " + name);
}

void write_dataset(const H5File& f, const std::string& name, hid_t file_type, hid_t mem_type,
                   const std::vector<hsize_t>& dims, const void* data) {
  Handle d = create_dataset(f, name, file_type, dims);
  if (numel(dims) > 0)
    check(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), f, "cannot write dataset " + name);
}

// ---- reading

Handle open_attr(const H5File& f, const char* name) {
  if (H5Aexists(f.get(), name) <= 0) fail(f, std::string("missing attribute '") + name + "'");
  return checked(H5Aopen(f.get(), name, H5P_DEFAULT), H5Aclose, f, std::string("cannot open attribute '") + name + "'");
}

void read_attr_number(const H5File& f, const char* name, H5T_class_t want, hid_t mem_type, void* out) {
  Handle a = open_attr(f, name);
  Handle type = checked(H5Aget_type(a.get()), H5Tclose, f, std::string("cannot read attribute '") + name + "'");
  Handle space = checked(H5Aget_space(a.get()), H5Sclose, f, std::string("cannot read attribute '") + name + "'");
  if (H5Tget_class(type.get()) != want || H5Sget_simple_extent_npoints(space.get()) != 1)
    fail(f, std::string("attribute '") + name + "' is not one " + (want == H5T_INTEGER ? "integer" : "number"));
  check(H5Aread(a.get(), mem_type, out), f, std::string("cannot read attribute '") + name + "'");
}

int64_t read_attr_int(const H5File& f, const char* name) {
  int64_t v = 0;
  read_attr_number(f, name, H5T_INTEGER, H5T_NATIVE_INT64, &v);
  return v;
}

double read_attr_double(const H5File& f, const char* name) {
  double v = 0;
  read_attr_number(f, name, H5T_FLOAT, H5T_NATIVE_DOUBLE, &v);
  return v;
}

std::string read_attr_string(const H5File& f, const char* name) {
  Handle a = open_attr(f, name);
  Handle type = checked(H5Aget_type(a.get()), H5Tclose, f, std::string("cannot read attribute '") + name + "'");
  Handle space = checked(H5Aget_space(a.get()), H5Sclose, f, std::string("cannot read attribute '") + name + "'");
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) <= 0 ||
      H5Sget_simple_extent_npoints(space.get()) != 1)
    fail(f, std::string("attribute '") + name + "' is not one string");
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), H5T_VARIABLE);
  H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
  char* p = nullptr;
  check(H5Aread(a.get(), mem.get(), &p), f, std::string("cannot read attribute '") + name + "'");
  std::string s = p ? p : "";
  H5free_memory(p);
  return s;
}

bool has_link(const H5File& f, const std::string& path) {
  for (size_t pos = path.find('/', 1);; pos = path.find('/', pos + 1)) {
    if (H5Lexists(f.get(), path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

std::string dims_str(const std::vector<hsize_t>& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + "]";
}

// Opens a dataset after checking its element type and shape.
Handle open_dataset(const H5File& f, const std::string& name, H5T_class_t cls, size_t elem_size,
                    const std::vector<hsize_t>& dims) {
  if (!has_link(f, name)) fail(f, "missing dataset " + name);
  Handle d = checked(H5Dopen2(f.get(), name.c_str(), H5P_DEFAULT), H5Dclose, f, "cannot open dataset " + name);
  Handle type = checked(H5Dget_type(d.get()), H5Tclose, f, "cannot read the type of dataset " + name);
  if (H5Tget_class(type.get()) != cls || H5Tget_size(type.get()) != elem_size)
    fail(f, "dataset " + name + " has the wrong element type");
  Handle space = checked(H5Dget_space(d.get()), H5Sclose, f, "cannot read the shape of dataset " + name);
  const int nd = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> got(nd > 0 ? nd : 0);
  if (nd < 0 || H5Sget_simple_extent_dims(space.get(), got.data(), nullptr) < 0)
    fail(f, "cannot read the shape of dataset " + name);
  if (got != dims) fail(f, "dataset " + name + " has shape " + dims_str(got) + ", expected " + dims_str(dims));
  return d;
}

void read_dataset(const H5File& f, const std::string& name, H5T_class_t cls, size_t elem_size, hid_t mem_type,
                  const std::vector<hsize_t>& dims, void* out) {
  Handle d = open_dataset(f, name, cls, elem_size, dims);
  if (numel(dims) > 0)
    check(H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out), f,
          "cannot read dataset " + name + " (truncated or damaged)");
}

// The length of a 1-D dataset.
hsize_t length_of(const H5File& f, const std::string& name) {
  if (!has_link(f, name)) fail(f, "missing dataset " + name);
  Handle d = checked(H5Dopen2(f.get(), name.c_str(), H5P_DEFAULT), H5Dclose, f, "cannot open dataset " + name);
  Handle space = checked(H5Dget_space(d.get()), H5Sclose, f, "cannot read the shape of dataset " + name);
  hsize_t n = 0;
  if (H5Sget_simple_extent_ndims(space.get()) != 1 || H5Sget_simple_extent_dims(space.get(), &n, nullptr) < 0)
    fail(f, "dataset " + name + " is not one-dimensional");
  return n;
}

// Reads or writes rows [begin, begin + count) of the state dataset [n, 2, L, H]
// from / to one contiguous block.
void state_rows(const H5File& f, hid_t dataset, hsize_t begin, hsize_t count, hsize_t L, hsize_t H, float* block,
                bool write) {
  Handle file_space = checked(H5Dget_space(dataset), H5Sclose, f, "cannot read the shape of dataset /cells/state");
  const hsize_t start[4] = {begin, 0, 0, 0}, counts[4] = {count, 2, L, H};
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, counts, nullptr), f,
        "cannot select rows of /cells/state");
  const std::vector<hsize_t> mem_dims{count * 2 * L * H};
  Handle mem_space = space_of(mem_dims, f);
  if (write)
    check(H5Dwrite(dataset, H5T_NATIVE_FLOAT, mem_space.get(), file_space.get(), H5P_DEFAULT, block), f,
          "cannot write dataset /cells/state");
  else {
    check(H5Dread(dataset, H5T_NATIVE_FLOAT, mem_space.get(), file_space.get(), H5P_DEFAULT, block), f,
          "cannot read dataset /cells/state (truncated or damaged)");
    for (hsize_t i = 0; i < mem_dims[0]; ++i)
      if (!std::isfinite(block[i])) fail(f, "the LSTM state of cell " + std::to_string(begin + i / (2 * L * H)) + " is not finite");
  }
}

}  // namespace

// ---------------------------------------------------------------- the map

namespace {

// The detector's output for the scan: a row per point, S cluster rows plus
// the background row of features [S + 1, F] and probabilities [S + 1, 4]; F
// the LSTM's input width when there is one.
void check_detection(const data::Scan& scan, const ScanDetection& detection, const nn::FusionLstm* lstm) {
  const size_t n = scan.size();
  const int64_t rows = detection.num_clusters() + 1;
  const int64_t F = detection.features.cols();
  if (detection.cluster_of.size() != n || detection.features.rows() != rows || detection.probs.rows() != rows ||
      detection.probs.cols() != kClasses)
    throw std::invalid_argument("SemanticMap::integrate: the detection does not match the scan (" + std::to_string(n) +
                                " points, " + std::to_string(rows - 1) + " clusters)");
  if (lstm && F != lstm->config().input)
    throw std::invalid_argument("SemanticMap::integrate: detector features of width " + std::to_string(F) +
                                ", the fusion LSTM takes " + std::to_string(lstm->config().input));
}

// Sec. III-C: the scan's points in the world frame, R x + T with the
// odometry pose T_t (in double), as float [n, 3].
void transform_to_world(const data::Scan& scan, const data::Pose& pose, std::vector<float>& world) {
  const size_t n = scan.size();
  world.resize(3 * n);
  const Eigen::Matrix3d R = pose.linear();
  const Eigen::Vector3d T = pose.translation();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = R * scan.point(i).cast<double>() + T;
    for (int k = 0; k < 3; ++k) world[3 * i + k] = static_cast<float>(p[k]);
  }
}

// Sec. III-D: the observed cells' slots in the store (a cell observed for
// the first time gets a new one), then one batched step of the fusion over
// all of them.
void fuse_cells(const ScanObservations& obs, Fusion& fusion, CellStore& store, std::vector<uint32_t>& slots) {
  slots.resize(obs.keys.size());
  for (size_t c = 0; c < obs.keys.size(); ++c) slots[c] = store.find_or_add(OccupancyMap::pack(obs.keys[c]));
  fusion.fuse(obs, slots, store);
}

// The step times and the insertion's counts and times (its per-point
// vectors cleared).
void report_timings(const ScanTimings& t, const ScanInsertion& insertion, ScanTimings& out) {
  out.transform_ms = t.transform_ms;
  out.insert_ms = t.insert_ms;
  out.pooling_ms = t.pooling_ms;
  out.fusion_ms = t.fusion_ms;
  out.total_ms = t.total_ms;
  out.insertion.occupied_updates = insertion.occupied_updates;
  out.insertion.free_updates = insertion.free_updates;
  out.insertion.retained = insertion.retained;
  out.insertion.raycast_ms = insertion.raycast_ms;
  out.insertion.update_ms = insertion.update_ms;
  out.insertion.point_key.clear();
  out.insertion.point_valid.clear();
}

}  // namespace

SemanticMap::SemanticMap(const SemanticMapConfig& config, const nn::FusionLstm* lstm)
    : config_(config), lstm_(lstm), occupancy_(config.occupancy) {
  if (config.fusion != FusionType::kBayes) {
    if (!lstm) throw std::invalid_argument("SemanticMap: fusion '" + fusion_type_name(config.fusion) + "' needs a fusion LSTM");
    if (lstm->config().num_classes != kClasses)
      throw std::invalid_argument("SemanticMap: the fusion LSTM " + lstm->architecture() + " does not have 4 classes");
  }
  const bool with_lstm = config.fusion != FusionType::kBayes;
  impl_ = std::make_shared<Impl>(config, lstm, with_lstm ? lstm->config().num_layers : 0,
                                 with_lstm ? lstm->config().hidden : 0, kClasses);
}

const ScanObservations& SemanticMap::integrate(const data::Scan& scan, const data::Pose& pose,
                                               const ScanDetection& detection, double time, int64_t frame,
                                               ScanTimings* timings) {
  check_detection(scan, detection, config_.fusion != FusionType::kBayes ? lstm_ : nullptr);
  Impl& m = *impl_;
  const auto t_start = Clock::now();
  ScanTimings t;
  // Transform to the world frame (Sec. III-C: the odometry T_t).
  auto t0 = Clock::now();
  transform_to_world(scan, pose, m.world);
  t.transform_ms = ms_since(t0);
  // Insert into the occupancy: ray casting and the log-odds update.
  t0 = Clock::now();
  occupancy_.insert(m.world.data(), scan.size(), pose.translation(), time, &m.insertion);
  t.insert_ms = ms_since(t0);
  // Pool the point features per cell (Eq. 7, average pooling).
  t0 = Clock::now();
  m.obs.time = time;
  m.obs.frame = frame;
  pool_cells(m.insertion, detection, m.pooling, m.obs);
  t.pooling_ms = ms_since(t0);
  // Fuse: one batched LSTM step (nap, lstm) or Eq. 1 (bayes) per observed cell.
  t0 = Clock::now();
  fuse_cells(m.obs, m.fusion, m.store, m.slots);
  t.fusion_ms = ms_since(t0);
  t.total_ms = ms_since(t_start);
  if (timings) report_timings(t, m.insertion, *timings);
  return m.obs;
}

double SemanticMap::fuse(const ScanObservations& obs) {
  Impl& m = *impl_;
  const auto M = static_cast<int64_t>(obs.keys.size());
  if (lstm_ && config_.fusion != FusionType::kBayes && M > 0 && obs.features.cols() != lstm_->config().input)
    throw std::invalid_argument("SemanticMap::fuse: observation features of width " +
                                std::to_string(obs.features.cols()) + ", the fusion LSTM takes " +
                                std::to_string(lstm_->config().input));
  const auto t0 = Clock::now();
  fuse_cells(obs, m.fusion, m.store, m.slots);
  return ms_since(t0);
}

size_t SemanticMap::num_cells() const { return impl_->store.size(); }

std::vector<CellView> SemanticMap::cells() const {
  const CellStore& s = impl_->store;
  const octomap::OcTree& tree = occupancy_.tree();
  std::vector<CellView> out;
  out.reserve(s.size());
  for (const uint32_t slot : s.slots_by_key()) {
    CellView v;
    v.key = OccupancyMap::unpack(s.key(slot));
    const octomap::point3d c = tree.keyToCoord(v.key);
    v.centre = Eigen::Vector3d(c.x(), c.y(), c.z());
    // A pruned leaf answers with its parent, which holds the same value.
    const octomap::OcTreeNode* node = tree.search(v.key);
    v.occupancy = node ? static_cast<float>(node->getOccupancy()) : 0.0f;
    std::copy(s.probs(slot), s.probs(slot) + kClasses, v.probs.begin());
    v.label = static_cast<int32_t>(std::max_element(v.probs.begin(), v.probs.end()) - v.probs.begin());
    v.last_time = s.last_time(slot);
    v.last_frame = s.last_frame(slot);
    v.observations = s.observations(slot);
    out.push_back(v);
  }
  return out;
}

bool SemanticMap::cell_state(const octomap::OcTreeKey& key, std::vector<float>* h, std::vector<float>* c) const {
  const CellStore& s = impl_->store;
  const int64_t slot = s.find(OccupancyMap::pack(key));
  if (slot < 0 || !s.with_state()) return false;
  const int64_t n = s.layers() * s.hidden();
  const auto i = static_cast<uint32_t>(slot);
  if (h) h->assign(s.h(i), s.h(i) + n);
  if (c) c->assign(s.c(i), s.c(i) + n);
  return true;
}

size_t SemanticMap::memory_bytes() const {
  const Impl& m = *impl_;
  return occupancy_.memory_bytes() + m.store.memory_bytes() + m.fusion.memory_bytes() + m.pooling.memory_bytes() +
         m.world.capacity() * sizeof(float) + m.slots.capacity() * sizeof(uint32_t);
}

size_t SemanticMap::payload_bytes_per_cell() const { return impl_->store.payload_bytes_per_cell(); }

// ---------------------------------------------------------------- save / load

void SemanticMap::save(const std::string& path) const {
  const CellStore& s = impl_->store;
  std::ostringstream tree_stream;
  std::vector<uint64_t> retention_keys;
  std::vector<double> retention_times;
  occupancy_.write(tree_stream, &retention_keys, &retention_times);
  const std::string tree = std::move(tree_stream).str();

  const hsize_t n = s.size(), L = s.with_state() ? s.layers() : 0, H = s.with_state() ? s.hidden() : 0;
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

  QuietHdf5 quiet;
  try {
    core::AtomicWrite w(path);
    {
      H5File f{path, {}};
      f.id = checked(H5Fcreate(w.temp().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, f,
                     "cannot create HDF5 file (temp file " + w.temp() + ")");
      write_attr(f, "format", std::string(kSemanticMapFormat));
      write_attr(f, "format_version", int64_t{kSemanticMapFormatVersion});
      write_attr(f, "fusion", fusion_type_name(config_.fusion));
      write_attr(f, "mntd", config_.mntd.str());
      write_attr(f, "bayes_min_prob", static_cast<double>(config_.bayes_min_prob));
      write_attr(f, "lstm_architecture", lstm_ && s.with_state() ? lstm_->architecture() : std::string());
      const OccupancyConfig& oc = occupancy_.config();
      write_attr(f, "resolution", oc.resolution);
      write_attr(f, "max_range", oc.max_range);
      write_attr(f, "prob_hit", oc.prob_hit);
      write_attr(f, "prob_miss", oc.prob_miss);
      write_attr(f, "clamp_min", oc.clamp_min);
      write_attr(f, "clamp_max", oc.clamp_max);
      write_attr(f, "retention_s", oc.retention_s);
      write_attr(f, "state_layers", static_cast<int64_t>(L));
      write_attr(f, "state_hidden", static_cast<int64_t>(H));

      write_dataset(f, "/occupancy/tree", H5T_STD_U8LE, H5T_NATIVE_UINT8, {tree.size()}, tree.data());
      write_dataset(f, "/occupancy/retention_keys", H5T_STD_U64LE, H5T_NATIVE_UINT64, {retention_keys.size()},
                    retention_keys.data());
      write_dataset(f, "/occupancy/retention_times", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {retention_times.size()},
                    retention_times.data());
      write_dataset(f, "/cells/keys", H5T_STD_U64LE, H5T_NATIVE_UINT64, {n}, keys.data());
      write_dataset(f, "/cells/probs", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n, kClasses}, probs.data());
      write_dataset(f, "/cells/last_time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, last_time.data());
      write_dataset(f, "/cells/last_frame", H5T_STD_I64LE, H5T_NATIVE_INT64, {n}, last_frame.data());
      write_dataset(f, "/cells/observations", H5T_STD_I64LE, H5T_NATIVE_INT64, {n}, observations.data());
      if (s.with_state()) {
        // [n, 2, L, H]: h then c per cell, written chunk by chunk of the store.
        Handle d = create_dataset(f, "/cells/state", H5T_IEEE_F32LE, {n, 2, L, H});
        for (hsize_t b = 0; b < n; b += CellStore::kChunkSlots)
          state_rows(f, d.get(), b, std::min<hsize_t>(CellStore::kChunkSlots, n - b), L, H,
                     const_cast<float*>(s.h(static_cast<uint32_t>(b))), true);
      }
      check(f.id.close(), f, "cannot close HDF5 file (temp file " + w.temp() + ")");
    }
    w.commit();
  } catch (const data::DataError& e) {
    throw std::runtime_error(std::string("cannot save the map: ") + e.what());
  }
}

std::unique_ptr<SemanticMap> SemanticMap::load(const std::string& path, const nn::FusionLstm* lstm) {
  QuietHdf5 quiet;
  H5File f{path, {}};
  if (std::FILE* probe = std::fopen(path.c_str(), "rb")) std::fclose(probe);
  else fail(f, std::string("cannot open: ") + std::strerror(errno));
  if (H5Fis_hdf5(path.c_str()) <= 0) fail(f, "not an HDF5 file");
  f.id = checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, f,
                 "cannot open HDF5 file (truncated or damaged)");

  if (H5Aexists(f.get(), "format") <= 0 || read_attr_string(f, "format") != kSemanticMapFormat)
    fail(f, std::string("not a semantic map (no attribute format = '") + kSemanticMapFormat + "')");
  const int64_t version = read_attr_int(f, "format_version");
  if (version != kSemanticMapFormatVersion)
    fail(f, "format version " + std::to_string(version) + ", this build reads version " +
                std::to_string(kSemanticMapFormatVersion));

  SemanticMapConfig config;
  try {
    config.fusion = parse_fusion_type(read_attr_string(f, "fusion"));
    config.mntd = Mntd::parse(read_attr_string(f, "mntd"));
  } catch (const std::invalid_argument& e) {
    fail(f, e.what());
  }
  config.bayes_min_prob = static_cast<float>(read_attr_double(f, "bayes_min_prob"));
  config.occupancy.resolution = read_attr_double(f, "resolution");
  config.occupancy.max_range = read_attr_double(f, "max_range");
  config.occupancy.prob_hit = read_attr_double(f, "prob_hit");
  config.occupancy.prob_miss = read_attr_double(f, "prob_miss");
  config.occupancy.clamp_min = read_attr_double(f, "clamp_min");
  config.occupancy.clamp_max = read_attr_double(f, "clamp_max");
  config.occupancy.retention_s = read_attr_double(f, "retention_s");
  const OccupancyConfig& oc = config.occupancy;
  if (!(oc.resolution > 0 && std::isfinite(oc.resolution)) || !(oc.prob_hit > 0 && oc.prob_hit < 1) ||
      !(oc.prob_miss > 0 && oc.prob_miss < 1) || !(oc.clamp_min > 0 && oc.clamp_min <= oc.clamp_max && oc.clamp_max < 1))
    fail(f, "bad occupancy config (resolution, hit/miss probabilities or clamping)");
  const bool with_state = config.fusion != FusionType::kBayes;
  const std::string arch = read_attr_string(f, "lstm_architecture");
  const int64_t L = read_attr_int(f, "state_layers"), H = read_attr_int(f, "state_hidden");
  if (with_state) {
    if (!lstm) throw std::invalid_argument(path + ": a '" + fusion_type_name(config.fusion) + "' map needs a fusion LSTM");
    if (arch != lstm->architecture() || L != lstm->config().num_layers || H != lstm->config().hidden)
      fail(f, "the map was made with the fusion LSTM '" + arch + "', not '" + lstm->architecture() + "'");
  }

  std::unique_ptr<SemanticMap> map;
  try {
    map = std::make_unique<SemanticMap>(config, lstm);
  } catch (const std::invalid_argument& e) {
    fail(f, std::string("bad config: ") + e.what());
  }

  // Occupancy.
  const hsize_t tree_bytes = length_of(f, "/occupancy/tree");
  std::string tree(tree_bytes, '\0');
  read_dataset(f, "/occupancy/tree", H5T_INTEGER, 1, H5T_NATIVE_UINT8, {tree_bytes}, tree.data());
  const hsize_t r = length_of(f, "/occupancy/retention_keys");
  std::vector<uint64_t> retention_keys(r);
  std::vector<double> retention_times(r);
  read_dataset(f, "/occupancy/retention_keys", H5T_INTEGER, 8, H5T_NATIVE_UINT64, {r}, retention_keys.data());
  read_dataset(f, "/occupancy/retention_times", H5T_FLOAT, 8, H5T_NATIVE_DOUBLE, {r}, retention_times.data());
  for (size_t i = 0; i < r; ++i) {
    if (retention_keys[i] >> 48) fail(f, "retention key " + std::to_string(retention_keys[i]) + " is not an OcTree key");
    if (!std::isfinite(retention_times[i])) fail(f, "a retention time is not finite");
  }
  try {
    std::istringstream in(tree);
    map->occupancy_.read(in, retention_keys, retention_times);
  } catch (const std::exception& e) {
    fail(f, std::string("bad occupancy tree: ") + e.what());
  }
  if (map->occupancy_.tree().getResolution() != config.occupancy.resolution)
    fail(f, "the tree's resolution differs from the map's");

  // Payload, in slot order, so that the loaded map continues exactly as the saved one.
  const hsize_t n = length_of(f, "/cells/keys");
  std::vector<uint64_t> keys(n);
  std::vector<float> probs(n * kClasses);
  std::vector<double> last_time(n);
  std::vector<int64_t> last_frame(n), observations(n);
  read_dataset(f, "/cells/keys", H5T_INTEGER, 8, H5T_NATIVE_UINT64, {n}, keys.data());
  read_dataset(f, "/cells/probs", H5T_FLOAT, 4, H5T_NATIVE_FLOAT, {n, kClasses}, probs.data());
  read_dataset(f, "/cells/last_time", H5T_FLOAT, 8, H5T_NATIVE_DOUBLE, {n}, last_time.data());
  read_dataset(f, "/cells/last_frame", H5T_INTEGER, 8, H5T_NATIVE_INT64, {n}, last_frame.data());
  read_dataset(f, "/cells/observations", H5T_INTEGER, 8, H5T_NATIVE_INT64, {n}, observations.data());
  CellStore& s = map->impl_->store;
  s.reserve(n);
  for (uint32_t i = 0; i < n; ++i) {
    if (keys[i] >> 48) fail(f, "cell key " + std::to_string(keys[i]) + " is not an OcTree key");
    for (int k = 0; k < kClasses; ++k)
      if (!(probs[i * kClasses + k] >= 0.0f && probs[i * kClasses + k] <= 1.0f))
        fail(f, "the class probabilities of cell " + std::to_string(i) + " are not in [0, 1]");
    if (!std::isfinite(last_time[i]) || observations[i] < 0)
      fail(f, "cell " + std::to_string(i) + " has a non-finite time or a negative observation count");
    if (s.find_or_add(keys[i]) != i) fail(f, "cell key " + std::to_string(keys[i]) + " appears twice");
    std::copy(probs.begin() + i * kClasses, probs.begin() + (i + 1) * kClasses, s.probs(i));
    s.last_time(i) = last_time[i];
    s.last_frame(i) = last_frame[i];
    s.observations(i) = observations[i];
  }
  if (with_state) {
    const auto hL = static_cast<hsize_t>(L), hH = static_cast<hsize_t>(H);
    Handle d = open_dataset(f, "/cells/state", H5T_FLOAT, 4, {n, 2, hL, hH});
    for (hsize_t b = 0; b < n; b += CellStore::kChunkSlots)
      state_rows(f, d.get(), b, std::min<hsize_t>(CellStore::kChunkSlots, n - b), hL, hH,
                 s.h(static_cast<uint32_t>(b)), false);
  }
  return map;
}

}  // namespace roctomap::mapping
