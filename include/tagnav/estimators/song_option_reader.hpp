#pragma once
/// \file
/// The strict YAML option reader of the Song methods and `tight`: reads a YAML map into the
/// plain option structs, remembering which keys were read so that unknown keys are refused
/// (tagnav::Error naming the key, the known keys and the YAML line).

#include <Eigen/Core>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>

#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/estimators/song_options.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators::song {

class OptionReader {
 public:
  OptionReader(const YAML::Node& node, std::string prefix);
  ~OptionReader();
  OptionReader(const OptionReader&) = delete;
  OptionReader& operator=(const OptionReader&) = delete;

  void read(const char* key, double& value);
  void read(const char* key, bool& value);
  void read(const char* key, int& value);
  void read(const char* key, std::optional<double>& value);
  void read(const char* key, std::optional<Eigen::Vector2d>& value);
  void read(const char* key, Eigen::Vector2d& value);
  /// A word out of `choices` (the error lists them).
  void read_choice(const char* key, std::string& value, std::initializer_list<const char*> choices);
  /// Nested map `key:` (may be absent).
  [[nodiscard]] OptionReader child(const char* key);
  /// Throws for any key that was not read.
  void finish() const;

  /// Reads the CommonOptions keys (output_rate_hz, sequential_updates, gate_probability,
  /// gnss_gate_probability, imu_timeout_s, reorder_window_s, ranging:, geometry:, initial:).
  void read_common(CommonOptions& common);
  void read_motion_noise(MotionNoise& noise);
  /// Reads the in-vehicle sensor noise keys the 5-state filters share: wheel_sigma_mps,
  /// compass_sigma_rad, nonholonomic_sigma_mps.
  void read_sensor_noise(double& wheel_sigma_mps, double& compass_sigma_rad,
                         double& nonholonomic_sigma_mps);
  /// Reads use_ranges, use_wheel, use_compass, use_imu, use_gnss (`with_ranges` false: no
  /// use_ranges key, as for dr).
  void read_switches(SensorSwitches& switches, bool with_ranges = true);
  /// The keys every 5-state filter method (fusion-ekf, ukf, dr, fukf) shares: read_common,
  /// process_noise:, read_sensor_noise and read_switches into the same-named members of
  /// `options` (common, process_noise, wheel_sigma_mps, compass_sigma_rad,
  /// nonholonomic_sigma_mps, sensors).
  template <class FilterOptions>
  void read_filter(FilterOptions& options) {
    read_common(options.common);
    read_motion_noise(options.process_noise);
    read_sensor_noise(options.wheel_sigma_mps, options.compass_sigma_rad,
                      options.nonholonomic_sigma_mps);
    read_switches(options.sensors);
    read_standstill(options.standstill);
  }
  /// The map `standstill:` (StandstillHold).
  void read_standstill(StandstillHold& hold);
  /// The map `ukf:` of the UKF methods: alpha, beta, kappa of the Merwe scaled sigma points.
  void read_sigma_points(double& alpha, double& beta, double& kappa);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tagnav::estimators::song
