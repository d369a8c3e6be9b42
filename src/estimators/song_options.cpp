#include "tagnav/estimators/song_options.hpp"

#include <cmath>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/song_motion_model.hpp"

namespace tagnav::estimators::song {
namespace {

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}
bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }
bool non_negative_finite(double value) { return value >= 0.0 && std::isfinite(value); }

}  // namespace

void MotionNoise::validate() const {
  require(non_negative_finite(accel_sigma_mps2), "process_noise.accel_sigma_mps2", "expected >= 0");
  require(non_negative_finite(gyro_sigma_radps), "process_noise.gyro_sigma_radps", "expected >= 0");
  require(non_negative_finite(q_position_m2ps), "process_noise.q_position_m2ps", "expected >= 0");
  require(non_negative_finite(q_velocity_m2ps3), "process_noise.q_velocity_m2ps3", "expected >= 0");
  require(non_negative_finite(q_yaw_rad2ps), "process_noise.q_yaw_rad2ps", "expected >= 0");
  require(q_position_m2ps > 0.0 && q_velocity_m2ps3 > 0.0 && q_yaw_rad2ps > 0.0, "process_noise",
          "expected q_position_m2ps, q_velocity_m2ps3 and q_yaw_rad2ps > 0 (Q must be "
          "positive-definite)");
}

void StandstillHold::validate() const {
  detector.validate();  // names its fields standstill.*
  require(positive_finite(sigma_mps), "standstill.sigma_mps", "expected > 0 [m/s]");
}

void InitialState::validate() const {
  require(!time_s || std::isfinite(*time_s), "initial.time_s", "expected a finite time [s]");
  require(!position || position->allFinite(), "initial.position", "expected finite [x, y] [m]");
  require(velocity.allFinite(), "initial.velocity", "expected finite [ve, vn] [m/s]");
  require(!yaw || std::isfinite(*yaw), "initial.yaw", "expected a finite yaw [rad]");
  require(positive_finite(sigma_position_m), "initial.sigma_position_m", "expected > 0 [m]");
  require(positive_finite(sigma_velocity_mps), "initial.sigma_velocity_mps", "expected > 0 [m/s]");
  require(positive_finite(sigma_yaw_rad), "initial.sigma_yaw_rad", "expected > 0 [rad]");
  require(positive_finite(init_window_s), "initial.init_window_s", "expected > 0 [s]");
}

void CommonOptions::validate() const {
  require(positive_finite(output_rate_hz) && output_rate_hz <= 1000.0, "output_rate_hz",
          "expected an output rate in (0, 1000] Hz");
  require(gate_probability >= 0.0 && gate_probability < 1.0, "gate_probability",
          "expected a probability in [0, 1) (0 = no gating)");
  require(gnss_gate_probability >= 0.0 && gnss_gate_probability < 1.0, "gnss_gate_probability",
          "expected a probability in [0, 1) (0 = no gating)");
  require(positive_finite(gnss_sigma_m), "gnss_sigma_m", "expected > 0 [m]");
  require(positive_finite(imu_timeout_s), "imu_timeout_s", "expected > 0 [s]");
  require(std::isfinite(geometry.vehicle_height_m), "geometry.vehicle_height_m",
          "expected finite [m]");
  ranging.validate();
  initial.validate();
  pipeline().validate();
}

PipelineOptions CommonOptions::pipeline() const {
  PipelineOptions options;
  options.output_rate_hz = output_rate_hz;
  options.reorder_window_s = reorder_window_s;
  options.max_coast_s = max_coast_s;
  options.start_time_s = initial.time_s;
  return options;
}

void validate_sensor_noise(double wheel_sigma_mps, double compass_sigma_rad,
                           double nonholonomic_sigma_mps) {
  if (!(wheel_sigma_mps > 0.0) || !std::isfinite(wheel_sigma_mps)) {
    throw Error("", 0, "wheel_sigma_mps", "expected > 0 [m/s]");
  }
  if (!(compass_sigma_rad > 0.0) || !std::isfinite(compass_sigma_rad)) {
    throw Error("", 0, "compass_sigma_rad", "expected > 0 [rad]");
  }
  if (!(nonholonomic_sigma_mps >= 0.0) || !std::isfinite(nonholonomic_sigma_mps)) {
    throw Error("", 0, "nonholonomic_sigma_mps", "expected >= 0 [m/s] (0 = off)");
  }
}

}  // namespace tagnav::estimators::song
