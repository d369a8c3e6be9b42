// The extension module tagnav._tagnav behind the Python package tagnav (python/tagnav/,
// docs/python.md). It binds the public C++ API only (include/tagnav/), so it builds against
// an installed tagnav as well as in this tree. Errors: tagnav::Error becomes tagnav.Error
// (a ValueError) whose text is the CLI's "file:line: field: message" (one line per issue),
// with the issues as dicts in .issues; tagnav::InternalError becomes tagnav.InternalError.

#include <Python.h>

#include "convert.hpp"
#include "tagnav/core/error.hpp"

PYBIND11_MODULE(_tagnav, m) {
  namespace py = pybind11;
  using tagnav::python::EstimateRow;
  m.doc() = "tagnav C++ core (use the package tagnav, not this module)";
  m.attr("__version__") = TAGNAV_VERSION;

  PYBIND11_NUMPY_DTYPE(EstimateRow, t, x, y, z, vx, vy, yaw, cov_xx, cov_xy, cov_yy, lane,
                       lane_prob, signals_used);

  // Owned by the module for the whole process (never released: see the dtypes' note).
  static PyObject* const error_type =
      PyErr_NewExceptionWithDoc("tagnav.Error",
                                "Bad input: a file, configuration or value. str() is the CLI's "
                                "'file:line: field: message' text; .issues lists every issue.",
                                PyExc_ValueError, nullptr);
  static PyObject* const internal_type = PyErr_NewExceptionWithDoc(
      "tagnav.InternalError", "A broken invariant inside tagnav (please report it).",
      PyExc_RuntimeError, nullptr);
  m.attr("Error") = py::handle(error_type);
  m.attr("InternalError") = py::handle(internal_type);

  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const tagnav::Error& e) {
      std::string text;
      py::list issues;
      for (const auto& issue : e.issues()) {
        text += (text.empty() ? "" : "\n") + issue.to_string();
        py::dict d;
        d["file"] = issue.where.file;
        d["line"] = issue.where.line;
        d["field"] = issue.where.field;
        d["message"] = issue.message;
        issues.append(d);
      }
      const py::object exception = py::reinterpret_borrow<py::object>(error_type)(text);
      exception.attr("issues") = issues;
      PyErr_SetObject(error_type, exception.ptr());
    } catch (const tagnav::InternalError& e) {
      PyErr_SetString(internal_type, e.what());
    }
  });

  tagnav::python::bind_dataset(m);
  tagnav::python::bind_run(m);
  tagnav::python::bind_ranging(m);
#if TAGNAV_PYTHON_BOUND
  tagnav::python::bind_bound(m);
#endif
}
