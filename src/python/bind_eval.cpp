// Evaluation (Sec. IV-C, Table I): a day's ground truth, a map's day against
// it, and `roctomap eval` over the per-day maps of `roctomap infer`.
#include <octomap/OcTree.h>
#include <pybind11/stl.h>

#include "mapping/map_eval.hpp"
#include "pipeline/eval_maps_job.hpp"
#include "pipeline/ground_truth_job.hpp"
#include "python/bindings.hpp"
#include "python/map_cells.hpp"
#include "python/objects.hpp"

namespace roctomap::python {
namespace {

py::object json_to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

struct PyGroundTruth {
  mapping::GroundTruthMap map;
  std::string source;
};

pipeline::GroundTruthSource source_of(const std::string& data, const std::string& gt, const std::string& class_map) {
  if (data.empty() && gt.empty()) throw std::invalid_argument("ground truth: give data (a dataset root) or gt (a folder of SS.ply maps)");
  pipeline::GroundTruthSource s;
  s.data_root = data;
  s.dir = gt;
  s.class_map = class_map;
  return s;
}

py::dict ground_truth_arrays(const PyGroundTruth& g) {
  const std::vector<mapping::GroundTruthCell>& cells = g.map.cells();
  const octomap::OcTree tree(g.map.resolution());  // its keys' cell centres
  const size_t n = cells.size();
  std::vector<uint16_t> key(3 * n);
  std::vector<double> centre(3 * n);
  std::vector<int32_t> label(n);
  std::vector<uint32_t> points(n);
  for (size_t i = 0; i < n; ++i) {
    const mapping::GroundTruthCell& c = cells[i];
    const octomap::point3d p = tree.keyToCoord(octomap::OcTreeKey(c.key[0], c.key[1], c.key[2]));
    for (size_t k = 0; k < 3; ++k) {
      key[3 * i + k] = c.key[k];
      centre[3 * i + k] = p(static_cast<unsigned>(k));
    }
    label[i] = c.label;
    points[i] = c.points;
  }
  const auto m = static_cast<py::ssize_t>(n);
  py::dict d;
  d["key"] = take(std::move(key), {m, 3});
  d["centre"] = take(std::move(centre), {m, 3});
  d["label"] = take(std::move(label));
  d["points"] = take(std::move(points));
  return d;
}

}  // namespace

void bind_eval(py::module_& m) {
  py::class_<PyGroundTruth>(m, "GroundTruth", "The annotated map of one day, on the map's cell keys")
      .def_property_readonly("resolution", [](const PyGroundTruth& g) { return g.map.resolution(); })
      .def_property_readonly("source", [](const PyGroundTruth& g) { return g.source; })
      .def("cells", &ground_truth_arrays,
           "Dict of arrays: key (G, 3) uint16, centre (G, 3) float64, label (G,) int32 (-1 do not care), "
           "points (G,) uint32")
      .def("__len__", [](const PyGroundTruth& g) { return g.map.cells().size(); });

  m.def("ground_truth", [](const std::string& day, const std::string& data, const std::string& gt, double resolution,
                           const std::string& class_map) {
    const pipeline::GroundTruthSource source = source_of(data, gt, class_map);
    py::gil_scoped_release release;
    pipeline::DayGroundTruth d = pipeline::day_ground_truth(source, day, resolution);
    return PyGroundTruth{std::move(d.map), std::move(d.source)};
  }, py::arg("day"), py::kw_only(), py::arg("data") = "", py::arg("gt") = "", py::arg("resolution") = 0.4,
     py::arg("class_map") = "",
     "A day's ground truth as `roctomap eval` finds it: gt/SS.ply, else DATA/groundtruth/SS.ply, else the day's "
     "annotation.ply|pcd, else built from its labelled scans");

  m.def("evaluate_day", [](const PyMap& map, const PyGroundTruth& gt, std::optional<double> since) {
    const double res = map.map->config().occupancy.resolution;
    if (res != gt.map.resolution())
      throw std::invalid_argument("evaluate_day: the map's resolution " + std::to_string(res) +
                                  " m differs from the ground truth's " + std::to_string(gt.map.resolution()) + " m");
    const mapping::DayEval d = mapping::evaluate_day(cells_since(*map.map, since), gt.map);
    return json_to_python(mapping::day_eval_json(d));
  }, py::arg("map"), py::arg("ground_truth"), py::arg("since") = std::optional<double>{},
     "Scores of the map's cells observed since `since` (the day's offset: its predicted map) against the day's "
     "ground truth: overall_accuracy, mean_accuracy, mean_iou, per_class, cells, confusion (as `roctomap eval "
     "--json` per day; undefined values are None)");

  m.def("evaluate", [](const std::string& pred, const std::string& data, const std::string& gt,
                       const std::string& days, const std::string& name, const std::string& bev_dir) {
    pipeline::EvalMapsJob job;
    job.pred_dir = pred;
    job.days = days;
    job.name = name;
    job.ground_truth = source_of(data, gt, "");
    job.bev_dir = bev_dir;
    pipeline::EvalMapsResult r;
    {
      py::gil_scoped_release release;
      r = pipeline::run_eval_maps(job);
    }
    py::dict out;
    out["name"] = r.name;
    out["scores"] = json_to_python(r.scores);
    out["table"] = r.table;
    return out;
  }, py::arg("pred"), py::kw_only(), py::arg("data") = "", py::arg("gt") = "", py::arg("days") = "all",
     py::arg("name") = "", py::arg("bev_dir") = "",
     "`roctomap eval`: the per-day maps PRED/days/SS/cells.ply of `roctomap infer` against the ground truth. "
     "Returns name, scores (per_day and mean, as --json) and table (Table I in Markdown)");
}

}  // namespace roctomap::python
