// Options of the `togashi` estimator: validation and the strict YAML reader (unknown keys and
// bad values name the key and its line). docs/methods/togashi.md, "Options".
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/togashi.hpp"

namespace tagnav::estimators {
namespace {

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}

bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }

// --- YAML reading -----------------------------------------------------------------------------

std::size_t line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0;
}

template <typename T>
T read_scalar(const YAML::Node& value, const std::string& key, const std::string& source,
              const char* expected) {
  if (!value.IsScalar())
    throw Error(source, line_of(value), key, std::string("expected ") + expected);
  try {
    return value.as<T>();
  } catch (const YAML::Exception&) {
    throw Error(source, line_of(value), key,
                std::string("expected ") + expected + ", got '" + value.Scalar() + "'");
  }
}

using Setter = std::function<void(const YAML::Node&, const std::string&)>;

void read_map(const YAML::Node& node, const std::string& source, const std::string& prefix,
              const std::vector<std::pair<std::string, Setter>>& setters) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) {
    throw Error(source, line_of(node), prefix.empty() ? "togashi" : prefix,
                "expected a YAML map of options");
  }
  for (const auto& entry : node) {
    // A complex key (`? [a, b]`) is no option name (fuzz/method_config_fuzz.cpp).
    if (!entry.first.IsScalar()) {
      throw Error(source, line_of(entry.first), prefix.empty() ? "togashi" : prefix,
                  "an option name must be a plain text key");
    }
    const std::string key = entry.first.Scalar();
    const std::string full_key = prefix.empty() ? key : prefix + "." + key;
    const auto it = std::find_if(setters.begin(), setters.end(),
                                 [&](const auto& setter) { return setter.first == key; });
    if (it == setters.end()) {
      std::string known;
      for (const auto& setter : setters) known += (known.empty() ? "" : ", ") + setter.first;
      throw Error(source, line_of(entry.first), full_key, "unknown option (known: " + known + ")");
    }
    it->second(entry.second, full_key);
  }
}

}  // namespace

void TogashiOptions::validate() const {
  // The event pipeline's output rate is 1 / estimation_interval_s, at most 1000 Hz.
  require(positive_finite(estimation_interval_s) && estimation_interval_s >= 1e-3,
          "estimation_interval_s", "must be >= 0.001 [s]");
  require(positive_finite(reception_window_s), "reception_window_s", "must be > 0 [s]");
  require(positive_finite(bootstrap_window_s), "bootstrap_window_s", "must be > 0 [s]");
  require(std::isfinite(r1_dbm), "r1_dbm", "must be a finite RSSI");
  require(positive_finite(min_distance_m), "min_distance_m", "must be > 0 [m]");
  require(distance_cutoff_m >= 0.0 && std::isfinite(distance_cutoff_m), "distance_cutoff_m",
          "must be >= 0 [m] (0 = no cut-off)");
  require(positive_finite(min_tag_separation_m), "min_tag_separation_m", "must be > 0 [m]");
  weighting.validate();
  require(min_antennas == 0 || min_antennas >= 2, "min_antennas",
          "must be 0 (all antennas) or >= 2");
  require(positive_finite(max_blend_gap_s), "max_blend_gap_s", "must be > 0 [s]");
  require(positive_finite(track_window_s), "track_window_s", "must be > 0 [s]");
  require(track_min_fixes >= 2, "track_min_fixes", "must be >= 2");
  require(positive_finite(velocity_time_constant_s), "velocity_time_constant_s", "must be > 0 [s]");
  require(recompensation_max_iterations >= 1, "recompensation_max_iterations", "must be >= 1");
  require(positive_finite(recompensation_tolerance_m), "recompensation_tolerance_m",
          "must be > 0 [m]");
  require(lane_sigma_m >= 0.0 && std::isfinite(lane_sigma_m), "lane_sigma_m", "must be >= 0 [m]");
  imu.validate();
  standstill.validate();
}

TogashiOptions TogashiOptions::from_yaml(const YAML::Node& node, const std::string& source) {
  TogashiOptions options;
  auto number = [&](double& target) {
    return [&target, &source](const YAML::Node& value, const std::string& key) {
      target = read_scalar<double>(value, key, source, "a number");
    };
  };
  auto integer = [&](int& target) {
    return [&target, &source](const YAML::Node& value, const std::string& key) {
      target = read_scalar<int>(value, key, source, "an integer");
    };
  };
  auto boolean = [&](bool& target) {
    return [&target, &source](const YAML::Node& value, const std::string& key) {
      target = read_scalar<bool>(value, key, source, "true or false");
    };
  };
  // A key whose value names one of `names` (an enum option); the error lists them.
  auto choice = [&]<typename Enum>(Enum& target, std::vector<std::pair<std::string, Enum>> names) {
    return [&target, &source, names = std::move(names)](const YAML::Node& value,
                                                        const std::string& key) {
      const std::string name = read_scalar<std::string>(value, key, source, "a string");
      std::string expected;
      for (const auto& [known, e] : names) {
        if (known == name) {
          target = e;
          return;
        }
        expected += (expected.empty() ? "'" : " or '") + known + "'";
      }
      throw Error(source, line_of(value), key, "expected " + expected + ", got '" + name + "'");
    };
  };
  auto& imu = options.imu;
  const std::vector<std::pair<std::string, Setter>> imu_setters = {
      {"gravity_mps2", number(imu.gravity_mps2)},
      {"tilt_from_accelerometer", boolean(imu.tilt_from_accelerometer)},
      {"tilt_average_s", number(imu.tilt_average_s)},
      {"history_s", number(imu.history_s)},
      {"max_gap_s", number(imu.max_gap_s)},
      {"max_extrapolation_s", number(imu.max_extrapolation_s)},
  };
  auto& still = options.standstill;
  const std::vector<std::pair<std::string, Setter>> standstill_setters = {
      {"enabled", boolean(still.enabled)},
      {"window_s", number(still.window_s)},
      {"accel_sigma_mps2", number(still.accel_sigma_mps2)},
      {"accel_bias_mps2", number(still.accel_bias_mps2)},
      {"gyro_limit_rad_s", number(still.gyro_limit_rad_s)},
      {"max_speed_mps", number(still.max_speed_mps)},
      {"wheel_limit_mps", number(still.wheel_limit_mps)},
      {"reception_window_s", number(still.reception_window_s)},
  };
  const std::vector<std::pair<std::string, Setter>> setters = {
      {"estimation_interval_s", number(options.estimation_interval_s)},
      {"reception_window_s", number(options.reception_window_s)},
      {"bootstrap_window_s", number(options.bootstrap_window_s)},
      {"r1_dbm", number(options.r1_dbm)},
      {"use_tag_r1", boolean(options.use_tag_r1)},
      {"min_distance_m", number(options.min_distance_m)},
      {"distance_cutoff_m", number(options.distance_cutoff_m)},
      {"min_tag_separation_m", number(options.min_tag_separation_m)},
      {"epsilon_m", number(options.weighting.epsilon_m)},
      {"max_exponent", integer(options.weighting.max_exponent)},
      {"centre_method",
       choice(options.centre_method, {{"antenna-pairs", TogashiCentreMethod::kAntennaPairs},
                                      {"rigid-fit", TogashiCentreMethod::kRigidFit}})},
      {"min_antennas", integer(options.min_antennas)},
      {"dead_reckoning_blend", boolean(options.dead_reckoning_blend)},
      {"max_blend_gap_s", number(options.max_blend_gap_s)},
      {"compensate_displacement", boolean(options.compensate_displacement)},
      {"lever_arm_rotation", boolean(options.lever_arm_rotation)},
      {"track_window_s", number(options.track_window_s)},
      {"track_min_fixes", integer(options.track_min_fixes)},
      {"velocity_source", choice(options.velocity_source,
                                 {{"track", TogashiVelocitySource::kTrack},
                                  {"imu-propagated", TogashiVelocitySource::kImuPropagated}})},
      {"velocity_time_constant_s", number(options.velocity_time_constant_s)},
      {"recompensate_bootstrap", boolean(options.recompensate_bootstrap)},
      {"recompensation_max_iterations", integer(options.recompensation_max_iterations)},
      {"recompensation_tolerance_m", number(options.recompensation_tolerance_m)},
      {"track_compensated_only", boolean(options.track_compensated_only)},
      {"bootstrap_extrapolation", boolean(options.bootstrap_extrapolation)},
      {"require_imu", boolean(options.require_imu)},
      {"lane_sigma_m", number(options.lane_sigma_m)},
      {"imu",
       [&imu_setters, &source](const YAML::Node& value, const std::string& key) {
         read_map(value, source, key, imu_setters);
       }},
      {"standstill",
       [&standstill_setters, &source](const YAML::Node& value, const std::string& key) {
         read_map(value, source, key, standstill_setters);
       }},
  };
  read_map(node, source, "", setters);
  try {
    options.validate();
  } catch (const Error& error) {
    // Point at the offending key's line when the key was given (top level or under imu:).
    std::string field = error.where().field;
    std::size_t line = 0;
    if (node && node.IsMap()) {
      if (node[field]) {
        line = line_of(node[field]);
      } else if (node["imu"] && node["imu"].IsMap() && node["imu"][field]) {
        line = line_of(node["imu"][field]);
        field = "imu." + field;
      } else if (const std::string prefix = "standstill.";
                 field.starts_with(prefix) && node["standstill"] && node["standstill"].IsMap() &&
                 node["standstill"][field.substr(prefix.size())]) {
        line = line_of(node["standstill"][field.substr(prefix.size())]);
      }
    }
    throw Error(source, line, field, error.issues().front().message);
  }
  return options;
}

}  // namespace tagnav::estimators
