#include "tagnav/estimators/song_option_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators::song {

struct OptionReader::Impl {
  YAML::Node node;
  std::string prefix;
  std::set<std::string> known;

  [[nodiscard]] std::size_t line_of(const YAML::Node& n) const {
    const YAML::Mark mark = n.Mark();
    return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0;
  }
  [[nodiscard]] YAML::Node get(const char* key) {
    known.insert(key);
    if (!node || !node.IsMap()) return YAML::Node();
    return node[key];
  }
  [[noreturn]] void fail(const YAML::Node& value, const char* key,
                         const std::string& expected) const {
    std::string got;
    if (value.IsScalar()) got = ", got '" + value.Scalar() + "'";
    throw Error("", line_of(value), prefix + key, "expected " + expected + got);
  }
  double number(const YAML::Node& value, const char* key) const {
    if (!value.IsScalar()) fail(value, key, "a number");
    try {
      const double number = value.as<double>();
      if (!std::isfinite(number)) fail(value, key, "a finite number");
      return number;
    } catch (const YAML::Exception&) {
      fail(value, key, "a number");
    }
  }
};

OptionReader::OptionReader(const YAML::Node& node, std::string prefix)
    : impl_(std::make_unique<Impl>()) {
  impl_->node = node;
  impl_->prefix = std::move(prefix);
  if (node && !node.IsNull() && !node.IsMap()) {
    throw Error("", impl_->line_of(node), impl_->prefix.empty() ? "config" : impl_->prefix,
                "expected a YAML map of options");
  }
}

OptionReader::~OptionReader() = default;

void OptionReader::read(const char* key, double& value) {
  const YAML::Node node = impl_->get(key);
  if (node && !node.IsNull()) value = impl_->number(node, key);
}

void OptionReader::read(const char* key, std::optional<double>& value) {
  const YAML::Node node = impl_->get(key);
  if (node && !node.IsNull()) value = impl_->number(node, key);
}

void OptionReader::read(const char* key, int& value) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  const double number = impl_->number(node, key);
  if (number != std::floor(number) || std::abs(number) > 1e9) impl_->fail(node, key, "an integer");
  value = static_cast<int>(number);
}

void OptionReader::read(const char* key, bool& value) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  try {
    if (!node.IsScalar()) impl_->fail(node, key, "true or false");
    value = node.as<bool>();
  } catch (const YAML::Exception&) {
    impl_->fail(node, key, "true or false");
  }
}

void OptionReader::read(const char* key, Eigen::Vector2d& value) {
  std::optional<Eigen::Vector2d> optional;
  read(key, optional);
  if (optional) value = *optional;
}

void OptionReader::read(const char* key, std::optional<Eigen::Vector2d>& value) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  if (!node.IsSequence() || node.size() != 2) impl_->fail(node, key, "a list of two numbers");
  value = Eigen::Vector2d(impl_->number(node[0], key), impl_->number(node[1], key));
}

OptionReader OptionReader::child(const char* key) {
  const YAML::Node node = impl_->get(key);
  return OptionReader(node ? node : YAML::Node(), impl_->prefix + key + ".");
}

void OptionReader::finish() const {
  if (!impl_->node || !impl_->node.IsMap()) return;
  for (const auto& entry : impl_->node) {
    // A complex key (`? [a, b]` or `? {a: 1}`) is no option name; as<std::string>() would
    // throw yaml-cpp's exception (found by fuzz/method_config_fuzz.cpp).
    if (!entry.first.IsScalar()) {
      throw Error("", impl_->line_of(entry.first), impl_->prefix,
                  "an option name must be a plain text key");
    }
    const std::string key = entry.first.Scalar();
    if (impl_->known.count(key) == 0) {
      std::string known;
      for (const auto& k : impl_->known) known += (known.empty() ? "" : ", ") + k;
      throw Error("", impl_->line_of(entry.first), impl_->prefix + key,
                  "unknown option (known: " + known + ")");
    }
  }
}

void OptionReader::read_choice(const char* key, std::string& value,
                               std::initializer_list<const char*> choices) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  std::string list;
  for (const char* choice : choices) list += (list.empty() ? "" : ", ") + std::string(choice);
  if (!node.IsScalar()) impl_->fail(node, key, "one of " + list);
  for (const char* choice : choices) {
    if (node.Scalar() == choice) {
      value = choice;
      return;
    }
  }
  impl_->fail(node, key, "one of " + list);
}

void OptionReader::read_common(CommonOptions& common) {
  read("output_rate_hz", common.output_rate_hz);
  read("sequential_updates", common.sequential_updates);
  read("gate_probability", common.gate_probability);
  read("gnss_gate_probability", common.gnss_gate_probability);
  read("gnss_sigma_m", common.gnss_sigma_m);
  read("imu_timeout_s", common.imu_timeout_s);
  read("reorder_window_s", common.reorder_window_s);
  read("max_coast_s", common.max_coast_s);
  {
    OptionReader r = child("ranging");
    r.read("r1", common.ranging.r1);
    r.read("exponent", common.ranging.exponent);
    r.read("sigma_from_model", common.ranging.sigma_from_model);
    r.read("range_sigma_m", common.ranging.range_sigma_m);
    r.read("min_range_m", common.ranging.min_range_m);
    r.read("max_range_m", common.ranging.max_range_m);
    r.read("radio_sigma_m", common.ranging.radio_sigma_m);
    r.read("radio_max_range_m", common.ranging.radio_max_range_m);
    r.finish();
  }
  {
    OptionReader g = child("geometry");
    g.read("vehicle_height_m", common.geometry.vehicle_height_m);
    g.read("horizontal", common.geometry.horizontal);
    g.finish();
  }
  {
    OptionReader i = child("initial");
    i.read("time_s", common.initial.time_s);
    std::string start = "auto";
    i.read_choice("start", start, {"auto", "gnss", "ranges"});
    common.initial.start = start == "gnss"     ? StartSource::kGnss
                           : start == "ranges" ? StartSource::kRanges
                                               : StartSource::kAuto;
    i.read("position", common.initial.position);
    i.read("velocity", common.initial.velocity);
    i.read("yaw", common.initial.yaw);
    i.read("sigma_position_m", common.initial.sigma_position_m);
    i.read("sigma_velocity_mps", common.initial.sigma_velocity_mps);
    i.read("sigma_yaw_rad", common.initial.sigma_yaw_rad);
    i.read("init_window_s", common.initial.init_window_s);
    i.finish();
  }
}

void OptionReader::read_sensor_noise(double& wheel_sigma_mps, double& compass_sigma_rad,
                                     double& nonholonomic_sigma_mps) {
  read("wheel_sigma_mps", wheel_sigma_mps);
  read("compass_sigma_rad", compass_sigma_rad);
  read("nonholonomic_sigma_mps", nonholonomic_sigma_mps);
}

void OptionReader::read_switches(SensorSwitches& switches, bool with_ranges) {
  if (with_ranges) read("use_ranges", switches.use_ranges);
  read("use_wheel", switches.use_wheel);
  read("use_compass", switches.use_compass);
  read("use_imu", switches.use_imu);
  read("use_gnss", switches.use_gnss);
}

void OptionReader::read_standstill(StandstillHold& hold) {
  OptionReader z = child("standstill");
  z.read("enabled", hold.detector.enabled);
  z.read("window_s", hold.detector.window_s);
  z.read("wheel_limit_mps", hold.detector.wheel_limit_mps);
  z.read("gyro_limit_rad_s", hold.detector.gyro_limit_rad_s);
  z.read("accel_sigma_mps2", hold.detector.accel_sigma_mps2);
  z.read("accel_bias_mps2", hold.detector.accel_bias_mps2);
  z.read("max_speed_mps", hold.detector.max_speed_mps);
  z.read("sigma_mps", hold.sigma_mps);
  z.read("hold_ranges", hold.hold_ranges);
  z.read("keep_position_covariance", hold.keep_position_covariance);
  z.finish();
}

void OptionReader::read_sigma_points(double& alpha, double& beta, double& kappa) {
  OptionReader ukf = child("ukf");
  ukf.read("alpha", alpha);
  ukf.read("beta", beta);
  ukf.read("kappa", kappa);
  ukf.finish();
}

void OptionReader::read_motion_noise(MotionNoise& noise) {
  OptionReader q = child("process_noise");
  q.read("accel_sigma_mps2", noise.accel_sigma_mps2);
  q.read("gyro_sigma_radps", noise.gyro_sigma_radps);
  q.read("q_position_m2ps", noise.q_position_m2ps);
  q.read("q_velocity_m2ps3", noise.q_velocity_m2ps3);
  q.read("q_yaw_rad2ps", noise.q_yaw_rad2ps);
  q.finish();
}

}  // namespace tagnav::estimators::song
