// The Python module roctomap._roctomap (the package roctomap re-exports it):
// the errors, the thread count, and the areas of bindings.hpp.
#include <omp.h>

#include <stdexcept>

#include "core/hdf5_io.hpp"
#include "data/types.hpp"
#include "nn/weights_io.hpp"
#include "python/bindings.hpp"

namespace roctomap::python {

// Every error of the libraries reaches Python with the message the command
// line prints (what()): "FILE: what is wrong" for files.
//   roctomap.Error                      base of them all
//   roctomap.DataError(Error, OSError)  a missing, damaged or foreign input file
//   roctomap.WeightsError(DataError)    a weight file (architecture, checksum)
//   roctomap.InvalidArgument(Error, ValueError)  a bad argument (shape, option)
void bind_errors(py::module_& m) {
  static py::exception<void> error(m, "Error", PyExc_Exception);
  static py::exception<void> data_error(m, "DataError", py::make_tuple(error, py::handle(PyExc_OSError)));
  static py::exception<void> weights_error(m, "WeightsError", data_error);
  static py::exception<void> invalid(m, "InvalidArgument", py::make_tuple(error, py::handle(PyExc_ValueError)));
  for (py::handle e : {error, data_error, weights_error, invalid}) e.attr("__module__") = "roctomap";
  error.attr("__doc__") = "Base of every error of roctomap; the message is the command line's.";
  data_error.attr("__doc__") = "A missing, damaged or foreign input file; the message names the file.";
  weights_error.attr("__doc__") = "A weight file or bundle that does not fit (architecture, parameters, checksum).";
  invalid.attr("__doc__") = "A bad argument: an array's shape, an option's value.";
  py::register_local_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const nn::WeightsError& e) {
      weights_error(e.what());
    } catch (const data::DataError& e) {
      data_error(e.what());
    } catch (const core::Hdf5Error& e) {
      data_error(e.what());
    } catch (const std::invalid_argument& e) {
      invalid(e.what());
    }
  });
}

}  // namespace roctomap::python

PYBIND11_MODULE(_roctomap, m) {
  namespace rp = roctomap::python;
  namespace py = pybind11;
  m.doc() = "roctomap: long-term semantic mapping with a 3D lidar (Recurrent-OctoMap), from Python";
  m.attr("__version__") = "0.1.0";
  m.def("set_threads", [](int n) {
    if (n < 1) throw std::invalid_argument("set_threads: n must be at least 1");
    omp_set_num_threads(n);
  }, py::arg("n"), "OpenMP threads of the detector, the map and the engine (the command line's --threads)");
  m.def("get_threads", [] { return omp_get_max_threads(); });
  rp::bind_errors(m);
  rp::bind_data(m);
  rp::bind_models(m);
  rp::bind_map(m);
  rp::bind_eval(m);
}
