#pragma once
// Conversions between tagnav's C++ types and Python/numpy objects, shared by the binding
// files of the extension module tagnav._tagnav (python/src/*.cpp). Private to the module.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::python {

namespace py = pybind11;

/// A dataset shared between Python objects: record arrays handed out are read-only views
/// into one snapshot and keep that snapshot alive, so replacing a record array (copy on
/// write, Dataset setters) never invalidates a view someone still holds.
struct SharedDataset {
  std::shared_ptr<const io::Dataset> data = std::make_shared<io::Dataset>();
};

/// A ranging model shared by every Python object that uses it (Estimator keeps it alive).
struct SharedRangingModel {
  std::shared_ptr<const ranging::RangingModel> model;
};

/// One row of the estimates array (dtype estimates_dtype()): estimates.csv's columns, with
/// NaN for an absent velocity / yaw / covariance and lane -1 for none.
struct EstimateRow {
  double t, x, y, z, vx, vy, yaw, cov_xx, cov_xy, cov_yy;
  std::int32_t lane;
  double lane_prob;
  std::int32_t signals_used;
};

/// numpy dtype of EstimateRow (registered in module.cpp).
[[nodiscard]] py::dtype estimates_dtype();
/// Estimates -> structured array (a copy).
[[nodiscard]] py::array estimates_to_array(const std::vector<estimators::Estimate>& estimates);
/// Structured array or mapping with at least t, x, y (other columns optional, NaN = absent)
/// -> estimates. Throws tagnav::Error naming `source` and the column on a bad value.
[[nodiscard]] std::vector<estimators::Estimate> estimates_from_object(const py::object& object,
                                                                      const std::string& source);

/// True when `object` (a structured array, a mapping or a DataFrame) has a column `name`.
[[nodiscard]] bool has_column(const py::object& object, const char* name);
/// Column `name` of `object` as a contiguous 1-D array of T (converted when needed); throws
/// tagnav::Error(source, 0, name) when it is missing or its length is not `expected_size`
/// (unless expected_size is SIZE_MAX).
template <class T>
[[nodiscard]] py::array_t<T, py::array::c_style | py::array::forcecast> column(
    const py::object& object, const char* name, const std::string& source,
    std::size_t expected_size = static_cast<std::size_t>(-1));
/// Number of rows of the column `name` (required).
[[nodiscard]] std::size_t column_size(const py::object& object, const char* name,
                                      const std::string& source);

/// A method configuration: YAML/JSON text (a map; null = defaults) parsed as the CLI's
/// --config file is, errors naming `source`.
[[nodiscard]] YAML::Node parse_config(const std::string& text, const std::string& source);
/// The same, from a file (the CLI's `locate --config FILE`).
[[nodiscard]] YAML::Node load_config_file(const std::string& path);

/// RunSummary as the dict `tagnav locate --json` prints.
[[nodiscard]] py::dict summary_to_dict(const std::string& method, const estimators::RunSummary& s,
                                       std::size_t events_total, std::size_t estimates,
                                       double wall_time_s);

void bind_dataset(py::module_& m);
void bind_run(py::module_& m);
void bind_ranging(py::module_& m);
void bind_bound(py::module_& m);  ///< only with TAGNAV_PYTHON_BOUND (bound_binding.cpp)
/// `tagnav evaluate`'s "efficiency" (RMS / PCRB): against the bound CSV `bound_csv` when
/// given, else against the bound computed from the dataset with its defaults when it has
/// what the bound needs; None when there is no bound. Only with TAGNAV_PYTHON_BOUND.
[[nodiscard]] py::object efficiency_dict(const io::Dataset& dataset, const eval::Metrics& metrics,
                                         const std::optional<std::string>& bound_csv);

}  // namespace tagnav::python
