// roctomap.Detector, Detection, FusionLstm and load_bundle: the networks of
// a deployment bundle or of the separate weight files (pipeline/
// mapping_models.hpp, as `roctomap infer` loads them).
#include <pybind11/stl.h>

#include "core/classes.hpp"
#include "mapping/bundle.hpp"
#include "mapping/map_export.hpp"
#include "python/bindings.hpp"
#include "python/objects.hpp"

namespace roctomap::python {
namespace {

void bind_detection(py::module_& m) {
  py::class_<mapping::ScanDetection, DetectionPtr>(
      m, "Detection",
      "The detector's output for one scan of N points with S clusters. Arrays are views of the detection's memory.")
      .def_property_readonly("num_clusters", &mapping::ScanDetection::num_clusters)
      .def_property_readonly("cluster_of", [](py::object self) {
        const auto& d = self.cast<const mapping::ScanDetection&>();
        return view(d.cluster_of.data(), {static_cast<py::ssize_t>(d.cluster_of.size())}, self);
      }, "(N,) int32 each point's cluster, -1 for points in none (ground, too small or too far)")
      .def_property_readonly("ground", [](py::object self) {
        const auto& d = self.cast<const mapping::ScanDetection&>();
        return view(reinterpret_cast<const bool*>(d.ground.data()), {static_cast<py::ssize_t>(d.ground.size())}, self);
      }, "(N,) bool ground points")
      .def_property_readonly("probs", [](py::object self) {
        const auto& d = self.cast<const mapping::ScanDetection&>();
        return tensor_view(d.probs.rows_view(0, d.num_clusters()), self);
      }, "(S, 4) float32 class probabilities per cluster (background, car, pedestrian, cyclist)")
      .def_property_readonly("features", [](py::object self) {
        const auto& d = self.cast<const mapping::ScanDetection&>();
        return tensor_view(d.features.rows_view(0, d.num_clusters()), self);
      }, "(S, 256) float32 object feature per cluster (Eq. 4)")
      .def_property_readonly("background_probs", [](py::object self) {
        const auto& d = self.cast<const mapping::ScanDetection&>();
        return view(d.probs.data() + d.num_clusters() * d.probs.cols(), {static_cast<py::ssize_t>(d.probs.cols())}, self);
      }, "(4,) float32 the observation of every point in no cluster (its feature is zero)")
      .def_property_readonly("clusters", [](py::object self) {
        const auto& d = self.cast<const mapping::ScanDetection&>();
        py::list l;
        for (const mapping::Cluster& c : d.clusters)
          l.append(view(c.indices.data(), {static_cast<py::ssize_t>(c.indices.size())}, self));
        return l;
      }, "S arrays of int32 point indices, ascending")
      .def_property_readonly("centroids", [](const mapping::ScanDetection& d) {
        std::vector<float> v;
        for (const mapping::Cluster& c : d.clusters) v.insert(v.end(), {c.centroid.x(), c.centroid.y(), c.centroid.z()});
        return take(std::move(v), {d.num_clusters(), 3});
      }, "(S, 3) float32 cluster centroids, sensor frame")
      .def_property_readonly("ground_levels", [](const mapping::ScanDetection& d) {
        std::vector<float> v;
        for (const mapping::Cluster& c : d.clusters) v.push_back(c.ground_z);
        return take(std::move(v), {d.num_clusters()});
      }, "(S,) float32 z of the ground under each cluster, sensor frame: the network's z is measured from it")
      .def_property_readonly("boxes", [](const mapping::ScanDetection& d) {
        std::vector<float> v;
        for (const mapping::Cluster& c : d.clusters)
          v.insert(v.end(), {c.min.x(), c.min.y(), c.min.z(), c.max.x(), c.max.y(), c.max.z()});
        return take(std::move(v), {d.num_clusters(), 6});
      }, "(S, 6) float32 axis-aligned boxes: min x, y, z, max x, y, z")
      .def_property_readonly("timings", [](const mapping::ScanDetection& d) {
        py::dict t;
        t["ground_ms"] = d.timings.ground_ms;
        t["cluster_ms"] = d.timings.cluster_ms;
        t["network_ms"] = d.timings.network_ms;
        t["total_ms"] = d.timings.total_ms;
        return t;
      })
      .def("__repr__", [](const mapping::ScanDetection& d) {
        return "<roctomap.Detection " + std::to_string(d.num_clusters()) + " clusters of " +
               std::to_string(d.cluster_of.size()) + " points>";
      });
}

DetectionPtr detect(const mapping::Detector& det, const py::object& scan) {
  std::shared_ptr<data::Scan> s = py::isinstance<data::Scan>(scan)
                                      ? scan.cast<std::shared_ptr<data::Scan>>()
                                      : std::make_shared<data::Scan>(scan_from_points(scan, "detect"));
  py::gil_scoped_release release;
  return std::make_shared<mapping::ScanDetection>(det.detect(*s));
}

}  // namespace

void bind_models(py::module_& m) {
  bind_detection(m);
  py::class_<mapping::Detector, DetectorPtr>(m, "Detector",
                                             "Single-scan detection (Sec. III-B): ground removal, clustering, "
                                             "PointNet per cluster")
      .def(py::init([](const std::string& path) { return DetectorPtr(pipeline::load_detector(path)); }),
           py::arg("weights"), "From detector weights (roctomap train detector), default detector settings")
      .def("detect", &detect, py::arg("points"),
           "Detection of one scan: an (N, 4) float32 array (x, y, z, intensity; or (N, 3)) or a Scan")
      .def_property_readonly("architecture", [](const mapping::Detector& d) { return d.model().architecture(); })
      .def_property_readonly("z_from_ground", [](const mapping::Detector& d) { return d.config().z_from_ground; },
                             "True: the network's z is measured from the ground under the cluster (ground_levels); "
                             "False: centred on the cluster's mean like x and y");

  py::class_<pipeline::FusionModel, FusionPtr>(m, "FusionLstm", "The fusion network shared by all cells (Nap-LSTM)")
      .def(py::init([](const std::string& path) {
             auto f = std::make_shared<pipeline::FusionModel>(pipeline::load_fusion(path));
             if (!f->lstm) throw std::invalid_argument("FusionLstm: no weight file given");
             return f;
           }),
           py::arg("weights"), "From fusion weights (roctomap train fusion)")
      .def_property_readonly("architecture", [](const pipeline::FusionModel& f) { return f.lstm->architecture(); });

  m.def("load_bundle", [](const std::string& path) {
    const mapping::BundleContents b = mapping::read_bundle(path);
    pipeline::MappingModels models = pipeline::models_from_bundle(b);
    py::dict out;
    out["detector"] = DetectorPtr(std::move(models.detector));
    out["fusion"] = models.fusion.lstm ? py::cast(std::make_shared<pipeline::FusionModel>(std::move(models.fusion)))
                                       : py::object(py::none());
    out["map_config"] = pipeline::map_config_from(b.config);
    out["class_names"] = b.class_names;
    std::vector<uint8_t> colours;
    for (const Rgb& c : b.class_colours) colours.insert(colours.end(), {c.r, c.g, c.b});
    out["class_colours"] = take(std::move(colours), {static_cast<py::ssize_t>(b.class_colours.size()), 3});
    out["class_map_yaml"] = b.class_map_yaml;
    out["config"] = py::module_::import("json").attr("loads")(mapping::pipeline_config_json(b.config).dump());
    return out;
  }, py::arg("path"),
  "A deployment bundle (roctomap export) as a dict: detector (Detector, with the bundle's detector settings), "
  "fusion (FusionLstm, or None for a bayes-only bundle), map_config (MapConfig: the bundle's resolution, range, "
  "retention, fusion type and MNTD), class_names, class_colours (K, 3) uint8, class_map_yaml, config (every setting)");
  m.attr("class_names") = class_names();
  std::vector<uint8_t> colours;
  for (int k = 0; k < kNumClasses; ++k) {
    const Rgb c = mapping::class_colour(k);
    colours.insert(colours.end(), {c.r, c.g, c.b});
  }
  m.attr("class_colours") = take(std::move(colours), {kNumClasses, 3});
}

}  // namespace roctomap::python
