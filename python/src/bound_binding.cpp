// tagnav.bound: the posterior Cramér-Rao bound of a drive (docs/bound.md), as `tagnav bound`.
// Built when the bound module is part of the build (python/CMakeLists.txt defines
// TAGNAV_PYTHON_BOUND then).

#include "convert.hpp"

#if TAGNAV_PYTHON_BOUND

#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/eval/efficiency.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::python {
namespace {

// BoundOptions from the dict `options` (keys = the field names; missing = the default).
bound::BoundOptions bound_options(const py::dict& options) {
  bound::BoundOptions o;
  const std::pair<const char*, double*> numbers[] = {
      {"epoch_interval_s", &o.epoch_interval_s},
      {"max_step_s", &o.max_step_s},
      {"batch_s", &o.batch_s},
      {"start_position_sigma_m", &o.start_position_sigma_m},
      {"start_speed_sigma_mps", &o.start_speed_sigma_mps},
      {"start_yaw_sigma_rad", &o.start_yaw_sigma_rad},
      {"no_imu_accel_psd_mps2_per_sqrt_hz", &o.no_imu_accel_psd_mps2_per_sqrt_hz},
      {"no_imu_yaw_rate_psd_radps_per_sqrt_hz", &o.no_imu_yaw_rate_psd_radps_per_sqrt_hz},
      {"image_gradient_baseline_m", &o.image_gradient_baseline_m},
      {"summary_start_s", &o.summary_start_s},
      {"summary_end_s", &o.summary_end_s}};
  const std::pair<const char*, bool*> flags[] = {{"use_rfid", &o.use_rfid},
                                                 {"use_imu", &o.use_imu},
                                                 {"use_wheel", &o.use_wheel},
                                                 {"use_compass", &o.use_compass},
                                                 {"use_gnss", &o.use_gnss}};
  for (const auto& item : options) {
    const std::string key = py::str(item.first);
    bool known = false;
    try {
      for (const auto& [name, field] : numbers) {
        if (key == name) {
          *field = item.second.cast<double>();
          known = true;
        }
      }
      for (const auto& [name, field] : flags) {
        if (key == name) {
          *field = item.second.cast<bool>();
          known = true;
        }
      }
    } catch (const py::cast_error&) {
      throw Error("<bound options>", 0, key, "has the wrong type");
    }
    if (!known) throw Error("<bound options>", 0, key, "unknown option (docs/bound.md)");
  }
  o.validate();
  return o;
}

py::dict result_to_dict(const bound::BoundResult& r) {
  const auto n = static_cast<py::ssize_t>(r.epochs.size());
  py::array_t<double> t(n), along(n), cross(n), horizontal(n), smooth_along(n), smooth_cross(n),
      smooth_horizontal(n), speed(n), yaw(n);
  py::array_t<std::int64_t> readings(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& e = r.epochs[static_cast<std::size_t>(i)];
    t.mutable_data()[i] = e.t;
    along.mutable_data()[i] = e.along_m;
    cross.mutable_data()[i] = e.cross_m;
    horizontal.mutable_data()[i] = e.horizontal_m;
    smooth_along.mutable_data()[i] = e.smooth_along_m;
    smooth_cross.mutable_data()[i] = e.smooth_cross_m;
    smooth_horizontal.mutable_data()[i] = e.smooth_horizontal_m;
    speed.mutable_data()[i] = e.speed_mps;
    yaw.mutable_data()[i] = e.yaw_rad;
    readings.mutable_data()[i] = static_cast<std::int64_t>(e.readings);
  }
  py::dict epochs;
  epochs["t"] = t;
  epochs["along_m"] = along;
  epochs["cross_m"] = cross;
  epochs["horizontal_m"] = horizontal;
  epochs["smooth_along_m"] = smooth_along;
  epochs["smooth_cross_m"] = smooth_cross;
  epochs["smooth_horizontal_m"] = smooth_horizontal;
  epochs["speed_mps"] = speed;
  epochs["yaw_rad"] = yaw;
  epochs["readings"] = readings;
  py::dict d;
  d["epochs"] = epochs;
  d["rms_along_m"] = r.rms_along_m;
  d["rms_cross_m"] = r.rms_cross_m;
  d["rms_horizontal_m"] = r.rms_horizontal_m;
  d["smooth_rms_along_m"] = r.smooth_rms_along_m;
  d["smooth_rms_cross_m"] = r.smooth_rms_cross_m;
  d["smooth_rms_horizontal_m"] = r.smooth_rms_horizontal_m;
  d["reading_sigma_eq_db"] = r.reading.sigma_eq_db;
  d["readings_used"] = r.readings_used;
  d["readings_skipped"] = r.readings_skipped;
  d["gnss_fixes_used"] = r.gnss_fixes_used;
  d["source"] = r.source;
  return d;
}

}  // namespace

py::object efficiency_dict(const io::Dataset& dataset, const eval::Metrics& metrics,
                           const std::optional<std::string>& bound_csv) {
  // The rule of `tagnav evaluate` (apps/tagnav/cmd_evaluate.cpp): --bound CSV, else the
  // bound computed with the dataset defaults when the dataset has truth, antennas and RSSI.
  std::optional<bound::BoundResult> bound;
  std::string source;
  if (bound_csv) {
    bound = bound::read_bound_csv(*bound_csv);
    source = *bound_csv;
  } else if (dataset.groundtruth.size() >= 2 && !dataset.meta.antennas.empty() &&
             !dataset.rfid.empty()) {
    try {
      py::gil_scoped_release release;
      bound = bound::compute_bound(dataset, bound::channel_information(dataset), {});
      source = "computed, dataset defaults";
    } catch (const Error&) {
      return py::none();  // the CLI prints a note and leaves efficiency out
    }
  }
  if (!bound) return py::none();
  const eval::Efficiency e = eval::efficiency(metrics, *bound);
  if (!e.valid()) return py::none();
  py::dict d;
  d["bound_source"] = source;
  d["epochs"] = e.epochs;
  d["rms_horizontal_m"] = e.rms_horizontal_m;
  d["bound_horizontal_m"] = e.bound_horizontal_m;
  d["ratio_horizontal"] = e.ratio_horizontal;
  d["smooth_bound_horizontal_m"] = e.smooth_bound_horizontal_m;
  d["smooth_ratio_horizontal"] = e.smooth_ratio_horizontal;
  d["cross_epochs"] = e.cross_epochs;
  auto cross = [&](double value) -> py::object {
    if (e.cross_epochs == 0) return py::none();
    return py::float_(value);
  };
  d["rms_cross_m"] = cross(e.rms_cross_m);
  d["bound_cross_m"] = cross(e.bound_cross_m);
  d["ratio_cross"] = cross(e.ratio_cross);
  return d;
}

void bind_bound(py::module_& m) {
  // A dataset with the dataset-only channel defaults, or a scenario (file or text) that is
  // simulated with `seed` and bounded with its own channel: `tagnav bound DATASET | SCENARIO`.
  m.def(
      "_bound",
      [](const SharedDataset* dataset, const std::optional<std::string>& scenario,
         const std::string& scenario_source, bool scenario_is_file,
         std::optional<std::uint64_t> seed, const std::optional<std::string>& config,
         const py::dict& options) {
        const bound::BoundOptions o = bound_options(options);
        std::optional<sim::Scenario> parsed;
        if (scenario) {
          parsed = scenario_is_file ? sim::load_scenario(*scenario)
                                    : sim::parse_scenario(*scenario, scenario_source);
        } else if (seed) {
          throw Error("", 0, "seed", "seed only applies to a scenario");
        }
        std::shared_ptr<const io::Dataset> data = dataset != nullptr ? dataset->data : nullptr;
        bound::BoundResult result;
        {
          py::gil_scoped_release release;
          bound::ChannelInformation information;
          if (parsed) {
            data =
                std::make_shared<io::Dataset>(sim::simulate(*parsed, seed.value_or(parsed->seed)));
            information = bound::channel_information(*parsed);
          } else {
            information = bound::channel_information(*data);
          }
          if (config) information = bound::read_channel_information(*config, information);
          result = bound::compute_bound(*data, information, o);
        }
        return result_to_dict(result);
      },
      py::arg("dataset").none(true), py::arg("scenario").none(true), py::arg("scenario_source"),
      py::arg("scenario_is_file"), py::arg("seed").none(true), py::arg("config").none(true),
      py::arg("options"));
}

}  // namespace tagnav::python

#endif  // TAGNAV_PYTHON_BOUND
