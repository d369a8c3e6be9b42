// tagnav.calibrate and tagnav.RangingModel: the fits of `tagnav calibrate` (S §3, T eq. (1))
// with the model's RSSI -> distance curve vectorised over numpy arrays.

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "convert.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::python {
namespace {

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

// f applied to every element of `values` (any shape, the same shape out; a number for a
// number); the GIL is released while it runs.
template <class F>
py::object map_values(const Doubles& values, F&& f) {
  py::array_t<double> out(std::vector<py::ssize_t>(values.shape(), values.shape() + values.ndim()));
  const double* in = values.data();
  double* result = out.mutable_data();
  const auto n = static_cast<std::size_t>(values.size());
  {
    py::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) result[i] = f(in[i]);
  }
  if (values.ndim() == 0) return py::float_(result[0]);
  return py::object(std::move(out));
}

py::dict fit_stats_to_dict(const ranging::FitStatistics& stats) {
  auto errors = [](const ranging::ErrorStats& s) -> py::object {
    if (s.count == 0) return py::none();
    py::dict d;
    d["count"] = s.count;
    d["mean"] = s.mean;
    d["std"] = s.std;
    d["rms"] = s.rms;
    d["max_abs"] = s.max_abs;
    return d;
  };
  py::dict d;
  d["distance_error_m"] = errors(stats.distance_error);
  d["rssi_residual"] = errors(stats.rssi_residual);
  return d;
}

ranging::SampleSet samples_from(const Doubles& distance, const Doubles& rssi,
                                const std::optional<py::array>& tag_id) {
  if (distance.ndim() != 1 || rssi.ndim() != 1 || distance.shape(0) != rssi.shape(0))
    throw Error("<arrays>", 0, "distance/rssi", "expected two 1-D arrays of the same length");
  ranging::SampleSet set;
  set.source = "<arrays>";
  set.samples.resize(static_cast<std::size_t>(distance.shape(0)));
  // int64: read_samples gives -1 for a sample without a tag.
  std::optional<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>> tags;
  if (tag_id) {
    tags = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(*tag_id);
    if (!*tags || tags->ndim() != 1 || tags->shape(0) != distance.shape(0))
      throw Error("<arrays>", 0, "tag_id", "expected a 1-D integer array as long as distance");
  }
  for (std::size_t i = 0; i < set.samples.size(); ++i) {
    auto& s = set.samples[i];
    s.distance = distance.data()[i];
    s.rssi = rssi.data()[i];
    if (tags && tags->data()[i] >= 0) s.tag_id = static_cast<io::TagId>(tags->data()[i]);
  }
  ranging::validate_samples(set);
  return set;
}

}  // namespace

void bind_ranging(py::module_& m) {
  py::class_<SharedRangingModel>(m, "RangingModel", py::dynamic_attr(), R"doc(
An RSSI -> distance model (free-space T eq. (1), log-distance, LS-SVM S eq. (1)-(9)),
immutable. distance(), sigma_distance() and in_calibrated_range() take a number or an
array of RSSI values (the dataset's RSSI unit) and return the same shape.)doc")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            return SharedRangingModel{ranging::load_ranging_model_file(path.string())};
          },
          py::arg("path"), "Loads a model file written by `tagnav calibrate` or save().")
      .def_property_readonly("name", [](const SharedRangingModel& s) { return s.model->name(); })
      .def(
          "distance",
          [](const SharedRangingModel& s, const Doubles& rssi) {
            const auto* model = s.model.get();
            return map_values(rssi, [model](double r) { return model->distance(r); });
          },
          py::arg("rssi"), "Estimated distance [m] for each RSSI value.")
      .def(
          "sigma_distance",
          [](const SharedRangingModel& s, const Doubles& rssi) {
            const auto* model = s.model.get();
            return map_values(rssi, [model](double r) { return model->sigma_distance(r); });
          },
          py::arg("rssi"), "1-sigma uncertainty [m] of distance(rssi).")
      .def(
          "expected_rssi",
          [](const SharedRangingModel& s, const Doubles& distance_m) {
            const auto* model = s.model.get();
            return map_values(distance_m, [model](double d) { return model->expected_rssi(d); });
          },
          py::arg("distance_m"), "The RSSI the model expects at each distance (NaN: no inverse).")
      .def(
          "in_calibrated_range",
          [](const SharedRangingModel& s, const Doubles& rssi) {
            const auto* model = s.model.get();
            const py::object inside = map_values(
                rssi, [model](double r) { return model->in_calibrated_range(r) ? 1.0 : 0.0; });
            if (py::isinstance<py::float_>(inside))
              return py::object(py::bool_(inside.cast<double>() != 0.0));
            return inside.attr("astype")("bool");
          },
          py::arg("rssi"), "True where the RSSI lies inside the calibrated range.")
      .def(
          "save",
          [](const SharedRangingModel& s, const std::filesystem::path& path) {
            std::ofstream out(path);
            if (!out) throw Error(path.string(), 0, "path", "cannot write the model file");
            s.model->save(out);
            if (!out) throw Error(path.string(), 0, "path", "error while writing the model file");
          },
          py::arg("path"), "Writes the model file (the same text as `tagnav calibrate -o`).")
      .def("text",
           [](const SharedRangingModel& s) {
             std::ostringstream out;
             s.model->save(out);
             return out.str();
           })
      .def("__repr__", [](const SharedRangingModel& s) {
        return "<tagnav.RangingModel " + s.model->name() + ">";
      });

  m.def(
      "_calibrate",
      [](const Doubles& distance, const Doubles& rssi, const std::optional<py::array>& tag_id,
         const std::string& model, std::optional<double> r1,
         std::optional<std::size_t> prototypes) {
        const ranging::SampleSet set = samples_from(distance, rssi, tag_id);
        ranging::ModelKind kind = ranging::parse_model_kind(model);
        ranging::CalibrationOptions options;
        options.free_space.r1 = r1;
        // As `tagnav calibrate`: the exact O(N^3) LS-SVM solve is replaced by the fixed-size
        // model when asked for or when the sample set is too large for it.
        if (kind == ranging::ModelKind::kLssvm &&
            (prototypes || set.samples.size() > options.lssvm.max_exact_samples)) {
          kind = ranging::ModelKind::kLssvmFixedSize;
        }
        if (prototypes) options.fixed_size.prototypes = *prototypes;
        options.validate();
        ranging::Fit<ranging::RangingModel> fit;
        {
          py::gil_scoped_release release;
          fit = ranging::fit_model(kind, set, options);
        }
        const auto& s = fit.summary;
        py::dict summary;
        summary["kind"] = ranging::to_string(kind);
        summary["samples"] = s.samples;
        if (kind == ranging::ModelKind::kLssvm || kind == ranging::ModelKind::kLssvmFixedSize) {
          summary["gamma"] = s.gamma;
          summary["kernel_sigma"] = s.sigma;
          summary["search_loo_rmse_m"] = s.search_loo_rmse;
          summary["search_samples"] = s.search_samples;
          summary["search_evaluations"] = s.search_evaluations;
          summary["kernel_centres"] = s.prototypes;
        }
        summary["training"] = fit_stats_to_dict(ranging::evaluate(*fit.model, set.samples));
        return py::make_tuple(SharedRangingModel{std::move(fit.model)}, summary);
      },
      py::arg("distance"), py::arg("rssi"), py::arg("tag_id").none(true), py::arg("model"),
      py::arg("r1").none(true), py::arg("prototypes").none(true));

  m.def(
      "read_samples",
      [](const std::filesystem::path& path) {
        const ranging::SampleSet set = ranging::read_samples_file(path.string());
        const auto n = static_cast<py::ssize_t>(set.samples.size());
        py::array_t<double> distance(n), rssi(n);
        py::array_t<std::int64_t> tag(n);
        for (py::ssize_t i = 0; i < n; ++i) {
          const auto& s = set.samples[static_cast<std::size_t>(i)];
          distance.mutable_data()[i] = s.distance;
          rssi.mutable_data()[i] = s.rssi;
          tag.mutable_data()[i] = s.tag_id ? static_cast<std::int64_t>(*s.tag_id) : -1;
        }
        py::dict d;
        d["distance"] = distance;
        d["rssi"] = rssi;
        d["tag_id"] = tag;
        return d;
      },
      py::arg("path"),
      "Reads calibration samples (distance,rssi[,tag_id] CSV) into arrays; tag_id -1 = none.");
}

}  // namespace tagnav::python
