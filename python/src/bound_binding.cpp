// tagnav.bound: the posterior Cramér-Rao bound of a drive (docs/bound.md), as `tagnav bound`.
// Built when the bound module is part of the build (python/CMakeLists.txt defines
// TAGNAV_PYTHON_BOUND then).

#include "convert.hpp"

#if TAGNAV_PYTHON_BOUND

#include <optional>
#include <string>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::python {
namespace {

// Sets a BoundOptions field from the dict `options` (None / missing = its default).
bound::BoundOptions bound_options(const py::dict& options) {
  bound::BoundOptions o;
  for (const auto& item : options) {
    const std::string key = py::str(item.first);
    const py::handle value = item.second;
    auto number = [&](double& field) { field = value.cast<double>(); };
    auto flag = [&](bool& field) { field = value.cast<bool>(); };
    try {
      if (key == "epoch_interval_s") {
        number(o.epoch_interval_s);
      } else if (key == "max_step_s") {
        number(o.max_step_s);
      } else if (key == "start_position_sigma_m") {
        number(o.start_position_sigma_m);
      } else if (key == "start_speed_sigma_mps") {
        number(o.start_speed_sigma_mps);
      } else if (key == "start_yaw_sigma_rad") {
        number(o.start_yaw_sigma_rad);
      } else if (key == "no_imu_accel_psd_mps2_per_sqrt_hz") {
        number(o.no_imu_accel_psd_mps2_per_sqrt_hz);
      } else if (key == "no_imu_yaw_rate_psd_radps_per_sqrt_hz") {
        number(o.no_imu_yaw_rate_psd_radps_per_sqrt_hz);
      } else if (key == "use_rfid") {
        flag(o.use_rfid);
      } else if (key == "use_imu") {
        flag(o.use_imu);
      } else if (key == "use_wheel") {
        flag(o.use_wheel);
      } else if (key == "use_compass") {
        flag(o.use_compass);
      } else if (key == "summary_start_s") {
        number(o.summary_start_s);
      } else if (key == "summary_end_s") {
        number(o.summary_end_s);
      } else {
        throw Error("<bound options>", 0, key, "unknown option (docs/bound.md)");
      }
    } catch (const py::cast_error&) {
      throw Error("<bound options>", 0, key, "has the wrong type");
    }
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
  d["source"] = r.source;
  return d;
}

}  // namespace

void bind_bound(py::module_& m) {
  m.def(
      "_bound",
      [](const SharedDataset& dataset, const std::optional<std::string>& scenario_text,
         const std::string& scenario_source, bool scenario_is_file, const py::dict& options) {
        const bound::BoundOptions o = bound_options(options);
        std::optional<sim::Scenario> scenario;
        if (scenario_text) {
          scenario = scenario_is_file ? sim::load_scenario(*scenario_text)
                                      : sim::parse_scenario(*scenario_text, scenario_source);
        }
        const auto data = dataset.data;
        bound::BoundResult result;
        {
          py::gil_scoped_release release;
          const bound::ChannelInformation information =
              scenario ? bound::channel_information(*scenario) : bound::channel_information(*data);
          result = bound::compute_bound(*data, information, o);
        }
        return result_to_dict(result);
      },
      py::arg("dataset"), py::arg("scenario").none(true), py::arg("scenario_source"),
      py::arg("scenario_is_file"), py::arg("options"));
}

}  // namespace tagnav::python

#endif  // TAGNAV_PYTHON_BOUND
