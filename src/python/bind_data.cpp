// roctomap.Scan and the dataset readers: SemanticKITTI days (the layout the
// simulator writes too), KITTI object frames, single scan files.
#include <pybind11/stl.h>

#include "data/class_map.hpp"
#include "data/day_list.hpp"
#include "data/kitti_object.hpp"
#include "data/point_cloud_io.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"
#include "python/bindings.hpp"

namespace roctomap::python {
namespace {

using ScanPtr = std::shared_ptr<data::Scan>;

// An optional per-point array of the scan (labels, ids): a view, or None.
template <class T>
py::object optional_view(const std::vector<T>& v, py::handle self) {
  if (v.empty()) return py::none();
  return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
}

py::array scan_points(const data::Scan& s) {
  std::vector<float> p(4 * s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    for (size_t k = 0; k < 3; ++k) p[4 * i + k] = s.xyz[3 * i + k];
    p[4 * i + 3] = s.intensity.empty() ? 0.0f : s.intensity[i];
  }
  return take(std::move(p), {static_cast<py::ssize_t>(s.size()), 4});
}

size_t checked_index(py::ssize_t i, size_t n) {
  if (i < 0) i += static_cast<py::ssize_t>(n);
  if (i < 0 || static_cast<size_t>(i) >= n) throw py::index_error("scan index out of range");
  return static_cast<size_t>(i);
}

py::dict kitti_label_dict(const data::KittiLabel& l) {
  py::dict d;
  d["type"] = l.type;
  d["truncated"] = l.truncated;
  d["occluded"] = l.occluded;
  d["alpha"] = l.alpha;
  d["bbox"] = py::make_tuple(l.bbox[0], l.bbox[1], l.bbox[2], l.bbox[3]);
  d["dimensions"] = py::make_tuple(l.h, l.w, l.l);
  d["location"] = py::make_tuple(l.location_cam.x(), l.location_cam.y(), l.location_cam.z());
  d["rotation_y"] = l.rotation_y;
  d["score"] = l.has_score ? py::object(py::float_(l.score)) : py::object(py::none());
  return d;
}

template <int R, int C>
py::array matrix_array(const Eigen::Matrix<double, R, C>& m) {
  std::vector<double> v(R * C);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) v[static_cast<size_t>(C * r + c)] = m(r, c);
  return take(std::move(v), {R, C});
}

void bind_scan(py::module_& m) {
  py::class_<data::Scan, ScanPtr>(m, "Scan",
                                   "One lidar scan in the sensor frame. xyz, intensity and the labels are views of "
                                   "the scan's memory (no copy); points is an (N, 4) copy.")
      .def(py::init([](const py::object& points, double time, int64_t index) {
             auto s = std::make_shared<data::Scan>(scan_from_points(points, "Scan"));
             s->time = time;
             s->index = index;
             return s;
           }),
           py::arg("points"), py::arg("time") = 0.0, py::arg("index") = 0,
           "From an (N, 4) float32 array of x, y, z, intensity (or (N, 3)), sensor frame, metres")
      .def("__len__", &data::Scan::size)
      .def_property_readonly("xyz", [](py::object self) {
        const auto& s = self.cast<const data::Scan&>();
        return view(s.xyz.data(), {static_cast<py::ssize_t>(s.size()), 3}, self);
      }, "(N, 3) float32")
      .def_property_readonly("intensity", [](py::object self) {
        return optional_view(self.cast<const data::Scan&>().intensity, self);
      }, "(N,) float32, or None")
      .def_property_readonly("points", [](const data::Scan& s) { return scan_points(s); },
                             "(N, 4) float32 x, y, z, intensity (0 without intensity); a copy")
      .def_property_readonly("labels", [](py::object self) {
        return optional_view(self.cast<const data::Scan&>().label, self);
      }, "(N,) int32 class per point (0 background, 1 car, 2 pedestrian, 3 cyclist, -1 do not care), or None")
      .def_property_readonly("instance", [](py::object self) {
        return optional_view(self.cast<const data::Scan&>().instance, self);
      }, "(N,) uint32 object instance ids, or None")
      .def_property_readonly("semantic", [](py::object self) {
        return optional_view(self.cast<const data::Scan&>().semantic, self);
      }, "(N,) uint16 the dataset's own semantic ids, or None")
      .def_readwrite("time", &data::Scan::time, "seconds")
      .def_readwrite("index", &data::Scan::index, "frame number within its sequence")
      .def("__repr__", [](const data::Scan& s) {
        return "<roctomap.Scan " + std::to_string(s.size()) + " points, frame " + std::to_string(s.index) + ">";
      });
  m.def("read_velodyne_bin", [](const std::string& path) { return std::make_shared<data::Scan>(data::read_velodyne_bin(path)); },
        py::arg("path"), "A KITTI .bin scan (float32 x, y, z, intensity per point)");
  m.def("read_point_cloud", [](const std::string& path) { return std::make_shared<data::Scan>(data::read_point_cloud(path)); },
        py::arg("path"), "A PCD or PLY point cloud (by the extension)");
}

void bind_semantickitti(py::module_& m) {
  py::class_<data::SemanticKittiSequence>(m, "SemanticKittiSequence",
                                          "One day: ROOT/sequences/SEQ in the SemanticKITTI layout (velodyne/, "
                                          "labels/, poses.txt, times.txt, calib.txt, day.yaml). Indexing gives "
                                          "Scans; poses are lidar-to-world 4 x 4 matrices.")
      .def(py::init([](const std::string& root, const std::string& seq, const std::string& class_map) {
             return data::SemanticKittiSequence::open(
                 root, seq, class_map.empty() ? data::default_semantickitti_class_map() : data::load_class_map(class_map));
           }),
           py::arg("root"), py::arg("seq"), py::arg("class_map") = "",
           "Opens and checks the day (a class map YAML file maps the dataset's ids to our classes; "
           "default: SemanticKITTI's)")
      .def("__len__", &data::SemanticKittiSequence::size)
      .def("__getitem__", [](const data::SemanticKittiSequence& s, py::ssize_t i) {
        return std::make_shared<data::Scan>(s.scan(checked_index(i, s.size())));
      }, py::arg("i"))
      .def("scan", [](const data::SemanticKittiSequence& s, py::ssize_t i) {
        return std::make_shared<data::Scan>(s.scan(checked_index(i, s.size())));
      }, py::arg("i"), "Scan i (points, time, frame, labels when the day has them)")
      .def("pose", [](const data::SemanticKittiSequence& s, py::ssize_t i) {
        return pose_to_array(s.pose(checked_index(i, s.size())));
      }, py::arg("i"), "4 x 4 lidar-to-world pose of scan i")
      .def("time", [](const data::SemanticKittiSequence& s, py::ssize_t i) { return s.time(checked_index(i, s.size())); },
           py::arg("i"), "times.txt entry of scan i (s)")
      .def_property_readonly("poses", [](const data::SemanticKittiSequence& s) {
        std::vector<double> v(16 * s.size());
        for (size_t i = 0; i < s.size(); ++i)
          for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) v[16 * i + static_cast<size_t>(4 * r + c)] = s.pose(i).matrix()(r, c);
        return take(std::move(v), {static_cast<py::ssize_t>(s.size()), 4, 4});
      }, "(n, 4, 4) float64 lidar-to-world poses")
      .def_property_readonly("times", [](const data::SemanticKittiSequence& s) {
        std::vector<double> v(s.size());
        for (size_t i = 0; i < s.size(); ++i) v[i] = s.time(i);
        return take(std::move(v));
      }, "(n,) float64 times.txt")
      .def_property_readonly("has_labels", &data::SemanticKittiSequence::has_labels)
      .def_property_readonly("dir", &data::SemanticKittiSequence::dir)
      .def_property_readonly("lidar_to_camera", [](const data::SemanticKittiSequence& s) {
        return pose_to_array(s.lidar_to_camera());
      }, "Tr of calib.txt (identity without calib.txt)");
  m.def("list_sequences", &data::list_sequences, py::arg("root"), "Names of the folders under ROOT/sequences, sorted");
  m.def("parse_day_list", &data::parse_day_list, py::arg("spec"), py::arg("available"),
        "The days of a list like the command line's --days ('08-14', '01,03', 'all') among the available ones");
}

void bind_kitti_object(py::module_& m) {
  py::class_<data::KittiObjectFrame, std::shared_ptr<data::KittiObjectFrame>>(
      m, "KittiObjectFrame", "One frame of the KITTI 3D object layout: scan, calibration, labels, lidar boxes")
      .def_property_readonly("scan", [](const data::KittiObjectFrame& f) { return std::make_shared<data::Scan>(f.scan); },
                             "The HDL-64E scan (a copy, labels empty; see point_labels)")
      .def_property_readonly("labels", [](const data::KittiObjectFrame& f) {
        py::list l;
        for (const data::KittiLabel& label : f.labels) l.append(kitti_label_dict(label));
        return l;
      }, "label_2 lines as dicts (type, truncated, occluded, alpha, bbox, dimensions (h, w, l), location, rotation_y, score)")
      .def_property_readonly("boxes", [](const data::KittiObjectFrame& f) {
        std::vector<double> v;
        for (const data::Box3& b : f.boxes) v.insert(v.end(), {b.center.x(), b.center.y(), b.center.z(), b.size.x(),
                                                               b.size.y(), b.size.z(), b.yaw});
        return take(std::move(v), {static_cast<py::ssize_t>(f.boxes.size()), 7});
      }, "(B, 7) float64 lidar-frame boxes: centre x, y, z, length, width, height, yaw")
      .def_property_readonly("box_class", [](const data::KittiObjectFrame& f) {
        std::vector<int32_t> v(f.box_class.begin(), f.box_class.end());
        return take(std::move(v));
      }, "(B,) int32 our class of each box (-1: a type we do not score)")
      .def_property_readonly("calib", [](const data::KittiObjectFrame& f) {
        py::dict d;
        d["velo_to_cam"] = matrix_array(f.calib.velo_to_cam);
        d["R0_rect"] = matrix_array(f.calib.R0_rect);
        d["P2"] = matrix_array(f.calib.P2);
        return d;
      })
      .def("point_labels", [](const data::KittiObjectFrame& f, float ignore_margin, bool ignore_outside_camera,
                              bool ignore_dontcare_regions) {
        data::PointLabelConfig c;
        c.ignore_margin = ignore_margin;
        c.ignore_outside_camera = ignore_outside_camera;
        c.ignore_dontcare_regions = ignore_dontcare_regions;
        return take(data::label_points(f, c));
      }, py::arg("ignore_margin") = data::PointLabelConfig{}.ignore_margin,
         py::arg("ignore_outside_camera") = data::PointLabelConfig{}.ignore_outside_camera,
         py::arg("ignore_dontcare_regions") = data::PointLabelConfig{}.ignore_dontcare_regions,
         "(N,) int32 class per scan point from the boxes (-1 do not care)");
  m.def("read_kitti_object_frame", [](const std::string& dir, int index) {
    return std::make_shared<data::KittiObjectFrame>(data::read_kitti_object_frame(dir, index));
  }, py::arg("training_dir"), py::arg("index"), "velodyne/, label_2/ and calib/ of frame INDEX under training_dir");
  m.def("list_kitti_object_frames", &data::list_kitti_object_frames, py::arg("training_dir"),
        "Frame numbers with a velodyne/NNNNNN.bin, ascending");
  m.def("list_labelled_kitti_frames", &data::list_labelled_kitti_frames, py::arg("training_dir"),
        "The frames, after checking that every scan has its label and calibration file");
}

}  // namespace

void bind_data(py::module_& m) {
  bind_scan(m);
  bind_semantickitti(m);
  bind_kitti_object(m);
}

}  // namespace roctomap::python
