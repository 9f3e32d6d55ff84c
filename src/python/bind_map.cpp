// roctomap.MapConfig and roctomap.SemanticMap (Sec. III-C, III-D): a map
// built scan by scan (integrate) or day by day (map_days: the loop of
// `roctomap infer`), saved and loaded as map.h5, its cells and occupancy as
// arrays.
#include <octomap/OcTree.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "data/day_list.hpp"
#include "data/semantickitti.hpp"
#include "mapping/mapping_run.hpp"
#include "mapping/semantic_map.hpp"
#include "python/bindings.hpp"
#include "python/map_cells.hpp"
#include "python/objects.hpp"
#include "train/progress.hpp"

namespace roctomap::python {
namespace {

const nn::FusionLstm* lstm_of(const FusionPtr& f) { return f ? f->lstm.get() : nullptr; }

// As `roctomap infer --load-map`: a loaded map continues after its last frame.
int64_t frame_after(const mapping::SemanticMap& map) {
  int64_t next = 0;
  for (const mapping::CellView& c : map.cells()) next = std::max(next, c.last_frame + 1);
  return next;
}

// The command line's checks (CLI::PositiveNumber, NonNegativeNumber).
void check_config(const mapping::SemanticMapConfig& c) {
  if (!(c.occupancy.resolution > 0)) throw std::invalid_argument("MapConfig: resolution must be positive");
  if (!(c.occupancy.max_range > 0)) throw std::invalid_argument("MapConfig: max_range must be positive");
  if (!(c.occupancy.retention_s >= 0)) throw std::invalid_argument("MapConfig: retention must be non-negative");
}

mapping::SemanticMapConfig make_config(double resolution, const std::string& fusion, const std::string& mntd,
                                       double retention, double max_range) {
  mapping::SemanticMapConfig c;
  c.occupancy.resolution = resolution;
  c.occupancy.max_range = max_range;
  c.occupancy.retention_s = retention;
  c.fusion = mapping::parse_fusion_type(fusion);
  c.mntd = mapping::Mntd::parse(mntd);
  check_config(c);
  return c;
}

// A setter of one field that leaves the config as it was when the value is refused.
template <class V, class Set>
auto setter(Set set) {
  return [set](mapping::SemanticMapConfig& c, const V& v) {
    mapping::SemanticMapConfig changed = c;
    set(changed, v);
    check_config(changed);
    c = changed;
  };
}

std::string fusion_of(const mapping::SemanticMapConfig& c) { return mapping::fusion_type_name(c.fusion); }

std::string config_repr(const mapping::SemanticMapConfig& c) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "MapConfig(resolution=%g, fusion='%s', mntd='%s', retention=%g, max_range=%g)",
                c.occupancy.resolution, mapping::fusion_type_name(c.fusion).c_str(), c.mntd.str().c_str(),
                c.occupancy.retention_s, c.occupancy.max_range);
  return buf;
}

void bind_config(py::module_& m) {
  py::class_<mapping::SemanticMapConfig>(m, "MapConfig",
                                         "Settings of a semantic map; the defaults are `roctomap infer`'s")
      .def(py::init(&make_config), py::arg("resolution") = 0.4, py::arg("fusion") = "nap", py::arg("mntd") = "1d",
           py::arg("retention") = 300.0, py::arg("max_range") = 60.0,
           "resolution (m), fusion 'nap' | 'lstm' | 'bayes', MNTD ('100f', '30s', '2h', '1d', 'inf'), retention (s: "
           "how long an occupied cell stays when rays pass through it), max_range (m)")
      .def_property("resolution", [](const mapping::SemanticMapConfig& c) { return c.occupancy.resolution; },
                    setter<double>([](mapping::SemanticMapConfig& c, double v) { c.occupancy.resolution = v; }))
      .def_property("max_range", [](const mapping::SemanticMapConfig& c) { return c.occupancy.max_range; },
                    setter<double>([](mapping::SemanticMapConfig& c, double v) { c.occupancy.max_range = v; }))
      .def_property("retention", [](const mapping::SemanticMapConfig& c) { return c.occupancy.retention_s; },
                    setter<double>([](mapping::SemanticMapConfig& c, double v) { c.occupancy.retention_s = v; }))
      .def_property("fusion", &fusion_of, setter<std::string>([](mapping::SemanticMapConfig& c, const std::string& v) {
                      c.fusion = mapping::parse_fusion_type(v);
                    }))
      .def_property("mntd", [](const mapping::SemanticMapConfig& c) { return c.mntd.str(); },
                    setter<std::string>([](mapping::SemanticMapConfig& c, const std::string& v) {
                      c.mntd = mapping::Mntd::parse(v);
                    }))
      .def("__repr__", &config_repr);
}

DetectionPtr integrate(PyMap& self, const py::object& scan_in, const py::array& pose_in, double time,
                       const DetectorPtr& detector, DetectionPtr detection, std::optional<int64_t> frame) {
  std::shared_ptr<data::Scan> scan =
      py::isinstance<data::Scan>(scan_in)
          ? scan_in.cast<std::shared_ptr<data::Scan>>()
          : std::make_shared<data::Scan>(scan_from_points(scan_in, "integrate"));
  const data::Pose pose = pose_from_array(pose_in);
  if (!std::isfinite(time)) throw std::invalid_argument("integrate: time must be finite");
  if (!detection && !detector) throw std::invalid_argument("integrate: give a detector (or a detection of the scan)");
  const int64_t f = frame.value_or(self.next_frame);
  {
    py::gil_scoped_release release;
    if (!detection) detection = std::make_shared<mapping::ScanDetection>(detector->detect(*scan));
    self.map->integrate(*scan, pose, *detection, time, f);
  }
  self.next_frame = f + 1;
  return detection;
}

py::list map_days(PyMap& self, const std::string& root, const py::object& days_in, const DetectorPtr& detector,
                  size_t scan_stride, const py::object& progress) {
  if (!detector) throw std::invalid_argument("map_days: a detector is required");
  if (scan_stride < 1) throw std::invalid_argument("map_days: scan_stride must be at least 1");
  const std::vector<std::string> days =
      py::isinstance<py::str>(days_in) ? data::parse_day_list(days_in.cast<std::string>(), data::list_sequences(root))
                                       : days_in.cast<std::vector<std::string>>();
  mapping::MapRunConfig run;
  run.first_frame = self.next_frame;
  run.scan_stride = scan_stride;
  const bool bar = py::isinstance<py::bool_>(progress) && progress.cast<bool>();
  const bool call = !py::isinstance<py::bool_>(progress) && !progress.is_none();
  std::unique_ptr<ProgressBar> pbar;
  std::vector<mapping::DayInfo> done;
  mapping::MapRunCallbacks cb;
  cb.day_start = [&](const mapping::DayInfo& day) {
    if (bar) pbar = std::make_unique<ProgressBar>("day " + day.name, static_cast<int64_t>(day.scans));
  };
  cb.scan = [&](const mapping::ScanRecord& r) {
    if (pbar) pbar->update(static_cast<int64_t>(r.index) + 1, std::to_string(self.map->num_cells()) + " cells");
    if (call) {
      py::gil_scoped_acquire gil;
      progress(r.day.name, r.index, r.day.scans);
    }
  };
  cb.day_end = [&](const mapping::DayInfo& day) {
    if (pbar) pbar->finish();
    done.push_back(day);
  };
  int64_t next = 0;
  {
    py::gil_scoped_release release;
    next = mapping::map_days(root, days, *detector, *self.map, run, cb);
  }
  self.next_frame = next;
  py::list out;
  for (const mapping::DayInfo& d : done) {
    py::dict info;
    info["name"] = d.name;
    info["offset"] = d.offset;
    info["scans"] = d.scans;
    info["first_frame"] = d.first_frame;
    out.append(info);
  }
  return out;
}

py::dict occupancy_leaves(const mapping::SemanticMap& map, bool occupied_only) {
  const octomap::OcTree& tree = map.occupancy().tree();
  std::vector<double> centre, size;
  std::vector<float> prob;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (occupied_only && !tree.isNodeOccupied(*it)) continue;
    centre.insert(centre.end(), {it.getX(), it.getY(), it.getZ()});
    size.push_back(it.getSize());
    prob.push_back(static_cast<float>(it->getOccupancy()));
  }
  const auto n = static_cast<py::ssize_t>(size.size());
  py::dict d;
  d["centre"] = take(std::move(centre), {n, 3});
  d["size"] = take(std::move(size));
  d["occupancy"] = take(std::move(prob));
  return d;
}

}  // namespace

void bind_map(py::module_& m) {
  bind_config(m);
  m.def("day_time_offset", &mapping::day_time_offset, py::arg("root"), py::arg("seq"),
        py::arg("previous") = std::numeric_limits<double>::quiet_NaN(),
        "Seconds added to a day's scan times in the map (day.yaml's start time, else (SS - 1) days, else the "
        "previous day's offset plus one day); previous: the offset of the day before in the run, NaN for the first");

  py::class_<PyMap>(m, "SemanticMap",
                    "The Recurrent-OctoMap: occupancy plus, per observed cell, the fusion state and the latest "
                    "class probabilities")
      .def(py::init([](const mapping::SemanticMapConfig& config, FusionPtr fusion) {
             PyMap p;
             p.map = std::make_unique<mapping::SemanticMap>(config, lstm_of(fusion));
             p.fusion = std::move(fusion);
             return p;
           }),
           py::arg("config") = mapping::SemanticMapConfig{}, py::arg("fusion") = FusionPtr{},
           "A new map; nap and lstm fusion need the fusion network (FusionLstm)")
      .def_static("load", [](const std::string& path, FusionPtr fusion) {
        PyMap p;
        p.map = mapping::SemanticMap::load(path, lstm_of(fusion));
        p.fusion = std::move(fusion);
        p.next_frame = frame_after(*p.map);
        return p;
      }, py::arg("path"), py::arg("fusion") = FusionPtr{},
         "A saved map (map.h5 of roctomap infer or save()) with the settings it was saved with")
      .def("save", [](const PyMap& p, const std::string& path) {
        py::gil_scoped_release release;
        p.map->save(path);
      }, py::arg("path"), "The whole map as one HDF5 file (atomic)")
      .def("integrate", &integrate, py::arg("scan"), py::arg("pose"), py::arg("time"), py::kw_only(),
           py::arg("detector") = DetectorPtr{}, py::arg("detection") = DetectionPtr{},
           py::arg("frame") = std::optional<int64_t>{},
           "One scan (Scan or (N, 4) float32, sensor frame) with its 4 x 4 sensor-to-world pose and time (s): "
           "detection (unless given), occupancy, pooling per cell, fusion. frame: the scan's frame over the run "
           "(default: the one after the last). Returns the Detection.")
      .def("map_days", &map_days, py::arg("root"), py::arg("days") = "all", py::kw_only(), py::arg("detector"),
           py::arg("scan_stride") = 1, py::arg("progress") = py::bool_(true),
           "The days of a SemanticKITTI-layout dataset in order, as `roctomap infer` maps them (day time offsets, "
           "frames over the run). days: '08-14', '01,03', 'all' or a list of names. progress: True (a bar on "
           "stderr), False, or a callable(day, scan_index, scans). Returns the days mapped (name, offset, scans, "
           "first_frame).")
      .def("cells", [](const PyMap& p, std::optional<double> since) { return cells_dict(cells_since(*p.map, since)); },
           py::arg("since") = std::optional<double>{},
           "Every cell with a payload, in key order, as a dict of arrays: key (M, 3) uint16, centre (M, 3) float64, "
           "label (M,) int32, probs (M, 4) float32, occupancy (M,) float32, last_time (M,) float64, last_frame (M,) "
           "int64, observations (M,) int64. since: only cells last observed at or after this time (a day's "
           "predicted map: since = the day's offset)")
      .def("occupancy", [](const PyMap& p, bool occupied_only) { return occupancy_leaves(*p.map, occupied_only); },
           py::arg("occupied_only") = false,
           "The occupancy tree's leaves: centre (L, 3) float64, size (L,) float64 (m; pruned leaves are larger), "
           "occupancy (L,) float32 probability")
      .def("cell_state", [](const PyMap& p, const std::array<uint16_t, 3>& key) -> py::object {
        std::vector<float> h, c;
        if (!p.map->cell_state(octomap::OcTreeKey(key[0], key[1], key[2]), &h, &c)) return py::none();
        const auto layers = static_cast<py::ssize_t>(p.fusion->lstm->config().num_layers);
        const auto hidden = static_cast<py::ssize_t>(h.size()) / layers;
        return py::make_tuple(take(std::move(h), {layers, hidden}), take(std::move(c), {layers, hidden}));
      }, py::arg("key"), "The fusion state (h, c), each (layers, hidden) float32, of the cell with this key; None "
                         "without one (or with bayes fusion)")
      .def_property_readonly("config", [](const PyMap& p) { return p.map->config(); })
      .def_property_readonly("fusion", [](const PyMap& p) { return p.fusion; })
      .def_property_readonly("resolution", [](const PyMap& p) { return p.map->config().occupancy.resolution; })
      .def_readwrite("next_frame", &PyMap::next_frame, "Run frame that integrate gives the next scan by default")
      .def_property_readonly("memory_bytes", [](const PyMap& p) { return p.map->memory_bytes(); })
      .def("__len__", [](const PyMap& p) { return p.map->num_cells(); })
      .def("__repr__", [](const PyMap& p) {
        return "<roctomap.SemanticMap " + std::to_string(p.map->num_cells()) + " cells, " + config_repr(p.map->config()) + ">";
      });
}

}  // namespace roctomap::python
