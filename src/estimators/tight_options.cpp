// Options of `tight`: validation and the strict YAML reader (song::OptionReader: unknown keys
// are errors naming the key and line).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/song_common.hpp"
#include "tagnav/estimators/tight.hpp"

namespace tagnav::estimators {
namespace {

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}
bool positive(double value) { return value > 0.0 && std::isfinite(value); }
bool non_negative(double value) { return value >= 0.0 && std::isfinite(value); }

}  // namespace

void TightOptions::validate() const {
  require(positive(output_rate_hz) && output_rate_hz <= 1000.0, "output_rate_hz",
          "expected an output rate in (0, 1000] Hz");
  require(!ranging.r1 || std::isfinite(*ranging.r1), "ranging.r1", "expected a finite RSSI");
  require(!ranging.exponent || positive(*ranging.exponent), "ranging.exponent",
          "expected a path-loss exponent > 0");
  require(positive(ranging.max_range_m), "ranging.max_range_m", "expected > 0 [m]");
  require(!image.frequency_mhz || (positive(*image.frequency_mhz) && *image.frequency_mhz > 1.0 &&
                                   *image.frequency_mhz < 1e5),
          "image.frequency_mhz", "expected the carrier in (1, 1e5) MHz");
  require(std::abs(image.wall_reflection) <= 1.0, "image.wall_reflection", "expected [-1, 1]");
  require(std::abs(image.floor_reflection) <= 1.0, "image.floor_reflection", "expected [-1, 1]");
  require(std::abs(image.ceiling_reflection) <= 1.0, "image.ceiling_reflection",
          "expected [-1, 1]");
  require(image.max_order >= 0 && image.max_order <= 6, "image.max_order", "expected 0..6");
  require(!image.width_m || non_negative(*image.width_m), "image.width_m", "expected >= 0 [m]");
  require(!image.height_m || non_negative(*image.height_m), "image.height_m", "expected >= 0 [m]");
  require(positive(image.units_per_db), "image.units_per_db", "expected > 0");
  require(positive(rssi_sigma), "rssi_sigma", "expected > 0 (dataset RSSI unit)");
  require(non_negative(huber_k), "huber_k", "expected >= 0 (0 = Gaussian)");
  require(gate_probability >= 0.0 && gate_probability < 1.0, "gate_probability",
          "expected a probability in [0, 1) (0 = no gating)");
  require(positive(wheel_sigma_mps), "wheel_sigma_mps", "expected > 0 [m/s]");
  require(positive(compass_sigma_rad), "compass_sigma_rad", "expected > 0 [rad]");
  require(positive(gnss_sigma_m), "gnss_sigma_m", "expected > 0 [m]");
  require(positive(range_sigma_m), "range_sigma_m", "expected > 0 [m]");
  require(positive(imu_timeout_s), "imu_timeout_s", "expected > 0 [s]");
  require(std::isfinite(vehicle_height_m), "vehicle_height_m", "expected finite [m]");
  require(non_negative(zero_velocity.wheel_threshold_mps), "zero_velocity.wheel_threshold_mps",
          "expected >= 0 [m/s]");
  require(non_negative(zero_velocity.gyro_threshold_radps), "zero_velocity.gyro_threshold_radps",
          "expected >= 0 [rad/s]");
  require(positive(zero_velocity.sigma_mps), "zero_velocity.sigma_mps", "expected > 0 [m/s]");
  require(positive(zero_velocity.imu_speed_mps), "zero_velocity.imu_speed_mps",
          "expected > 0 [m/s]");
  require(positive(zero_velocity.imu_accel_mps2), "zero_velocity.imu_accel_mps2",
          "expected > 0 [m/s^2]");
  require(positive(zero_velocity.imu_window_s), "zero_velocity.imu_window_s", "expected > 0 [s]");
  const tight::ProcessNoise& q = process_noise;
  require(non_negative(q.accel_sigma_mps2), "process_noise.accel_sigma_mps2", "expected >= 0");
  require(non_negative(q.gyro_sigma_radps), "process_noise.gyro_sigma_radps", "expected >= 0");
  require(positive(q.imu_rate_hz), "process_noise.imu_rate_hz", "expected > 0 [Hz]");
  require(positive(q.q_speed_m2ps3), "process_noise.q_speed_m2ps3", "expected > 0");
  require(positive(q.q_yaw_rad2ps), "process_noise.q_yaw_rad2ps", "expected > 0");
  require(non_negative(q.q_position_m2pm), "process_noise.q_position_m2pm", "expected >= 0");
  require(non_negative(q.gyro_bias_walk), "process_noise.gyro_bias_walk", "expected >= 0");
  require(non_negative(q.accel_bias_walk), "process_noise.accel_bias_walk", "expected >= 0");
  require(non_negative(q.wheel_scale_walk), "process_noise.wheel_scale_walk", "expected >= 0");
  require(non_negative(q.compass_bias_walk), "process_noise.compass_bias_walk", "expected >= 0");
  require(positive(biases.gyro_bias_sigma_radps), "biases.gyro_bias_sigma_radps", "expected > 0");
  require(positive(biases.accel_bias_sigma_mps2), "biases.accel_bias_sigma_mps2", "expected > 0");
  require(positive(biases.wheel_scale_sigma), "biases.wheel_scale_sigma", "expected > 0");
  require(positive(biases.compass_bias_sigma_rad), "biases.compass_bias_sigma_rad", "expected > 0");
  require(!initial.position || initial.position->allFinite(), "initial.position",
          "expected finite [x, y] [m]");
  require(!initial.yaw || std::isfinite(*initial.yaw), "initial.yaw", "expected finite [rad]");
  require(std::isfinite(initial.speed_mps), "initial.speed_mps", "expected finite [m/s]");
  require(positive(initial.sigma_position_m), "initial.sigma_position_m", "expected > 0 [m]");
  require(positive(initial.sigma_yaw_rad), "initial.sigma_yaw_rad", "expected > 0 [rad]");
  require(positive(initial.sigma_speed_mps), "initial.sigma_speed_mps", "expected > 0 [m/s]");
  require(non_negative(start.window_s), "start.window_s", "expected >= 0 [s]");
  require(positive(start.station_step_m), "start.station_step_m", "expected > 0 [m]");
  require(positive(start.lateral_step_m), "start.lateral_step_m", "expected > 0 [m]");
  require(positive(start.commit_log_ratio), "start.commit_log_ratio", "expected > 0");
  require(non_negative(start.min_time_s), "start.min_time_s", "expected >= 0 [s]");
  require(positive(start.prune_log_ratio) && start.prune_log_ratio > start.commit_log_ratio,
          "start.prune_log_ratio", "expected > start.commit_log_ratio");
  require(positive(start.separation_m), "start.separation_m", "expected > 0 [m]");
  require(positive(start.max_wait_s) && start.max_wait_s > start.window_s + start.min_time_s,
          "start.max_wait_s", "expected > start.window_s + start.min_time_s [s]");
  require(start.max_hypotheses >= 1 && start.max_hypotheses <= 100000, "start.max_hypotheses",
          "expected 1..100000");
  require(non_negative(road_constraint.margin_m), "road_constraint.margin_m", "expected >= 0 [m]");
  require(positive(road_constraint.sigma_m), "road_constraint.sigma_m", "expected > 0 [m]");
  require(non_negative(road_constraint.heading_sigma_rad), "road_constraint.heading_sigma_rad",
          "expected >= 0 [rad] (0 = off)");
  require(self_calibration.passes >= 0 && self_calibration.passes <= 10, "self_calibration.passes",
          "expected 0..10");
  require(self_calibration.passes == 0 || smooth, "self_calibration.passes",
          "expected smooth: true (the law is refitted against the smoothed drive)");
  require(non_negative(smoother_lag_s), "smoother_lag_s", "expected >= 0 [s] (0 = no lag)");
  require(non_negative(reorder_window_s) && reorder_window_s <= 10.0, "reorder_window_s",
          "expected 0..10 [s] (0 = no reordering)");
  require(!(smooth && smoother_lag_s > 0.0), "smoother_lag_s",
          "expected 0 with smooth: true (fixed-interval or fixed-lag, not both)");
  require(lock.max_gated >= 0, "lock.max_gated", "expected >= 0 (0 = off)");
  require(positive(lock.window_s), "lock.window_s", "expected > 0 [s]");
  require(non_negative(lock.search_m) && lock.search_m <= 50.0, "lock.search_m",
          "expected 0..50 [m]");
  require(positive(lock.station_step_m), "lock.station_step_m", "expected > 0 [m]");
  require(positive(lock.lateral_step_m), "lock.lateral_step_m", "expected > 0 [m]");
  require(non_negative(lanes.change_rate_per_s), "lanes.change_rate_per_s", "expected >= 0 [1/s]");
  require(lanes.emission_exponent > 0.0 && lanes.emission_exponent <= 1.0,
          "lanes.emission_exponent", "expected a value in (0, 1]");
}

TightOptions TightOptions::from_yaml(const YAML::Node& node) {
  TightOptions o;
  song::OptionReader reader(node, "");
  reader.read("output_rate_hz", o.output_rate_hz);
  {
    song::OptionReader r = reader.child("ranging");
    r.read("r1", o.ranging.r1);
    r.read("exponent", o.ranging.exponent);
    r.read("max_range_m", o.ranging.max_range_m);
    r.read("sigma_from_model", o.ranging.sigma_from_model);
    r.finish();
  }
  {
    song::OptionReader r = reader.child("image");
    r.read("frequency_mhz", o.image.frequency_mhz);
    r.read("wall_reflection", o.image.wall_reflection);
    r.read("floor_reflection", o.image.floor_reflection);
    r.read("ceiling_reflection", o.image.ceiling_reflection);
    r.read("max_order", o.image.max_order);
    r.read("width_m", o.image.width_m);
    r.read("height_m", o.image.height_m);
    r.read("units_per_db", o.image.units_per_db);
    r.finish();
  }
  reader.read("rssi_sigma", o.rssi_sigma);
  reader.read("huber_k", o.huber_k);
  reader.read("gate_probability", o.gate_probability);
  reader.read("wheel_sigma_mps", o.wheel_sigma_mps);
  reader.read("compass_sigma_rad", o.compass_sigma_rad);
  reader.read("use_wheel", o.use_wheel);
  reader.read("use_compass", o.use_compass);
  reader.read("use_gnss", o.use_gnss);
  reader.read("use_odometry", o.use_odometry);
  reader.read("use_ranges", o.use_ranges);
  reader.read("range_sigma_m", o.range_sigma_m);
  reader.read("gnss_sigma_m", o.gnss_sigma_m);
  reader.read("imu_timeout_s", o.imu_timeout_s);
  reader.read("vehicle_height_m", o.vehicle_height_m);
  {
    song::OptionReader z = reader.child("zero_velocity");
    z.read("enabled", o.zero_velocity.enabled);
    z.read("wheel_threshold_mps", o.zero_velocity.wheel_threshold_mps);
    z.read("gyro_threshold_radps", o.zero_velocity.gyro_threshold_radps);
    z.read("sigma_mps", o.zero_velocity.sigma_mps);
    z.read("hold_rssi", o.zero_velocity.hold_rssi);
    z.read("imu_detector", o.zero_velocity.imu_detector);
    z.read("imu_speed_mps", o.zero_velocity.imu_speed_mps);
    z.read("imu_accel_mps2", o.zero_velocity.imu_accel_mps2);
    z.read("imu_window_s", o.zero_velocity.imu_window_s);
    z.finish();
  }
  {
    song::OptionReader q = reader.child("process_noise");
    q.read("accel_sigma_mps2", o.process_noise.accel_sigma_mps2);
    q.read("gyro_sigma_radps", o.process_noise.gyro_sigma_radps);
    q.read("imu_rate_hz", o.process_noise.imu_rate_hz);
    q.read("q_speed_m2ps3", o.process_noise.q_speed_m2ps3);
    q.read("q_yaw_rad2ps", o.process_noise.q_yaw_rad2ps);
    q.read("q_position_m2pm", o.process_noise.q_position_m2pm);
    q.read("gyro_bias_walk", o.process_noise.gyro_bias_walk);
    q.read("accel_bias_walk", o.process_noise.accel_bias_walk);
    q.read("wheel_scale_walk", o.process_noise.wheel_scale_walk);
    q.read("compass_bias_walk", o.process_noise.compass_bias_walk);
    q.finish();
  }
  {
    song::OptionReader b = reader.child("biases");
    b.read("gyro_bias_sigma_radps", o.biases.gyro_bias_sigma_radps);
    b.read("accel_bias_sigma_mps2", o.biases.accel_bias_sigma_mps2);
    b.read("wheel_scale_sigma", o.biases.wheel_scale_sigma);
    b.read("compass_bias_sigma_rad", o.biases.compass_bias_sigma_rad);
    b.finish();
  }
  {
    song::OptionReader i = reader.child("initial");
    i.read("position", o.initial.position);
    i.read("yaw", o.initial.yaw);
    i.read("speed_mps", o.initial.speed_mps);
    i.read("sigma_position_m", o.initial.sigma_position_m);
    i.read("sigma_yaw_rad", o.initial.sigma_yaw_rad);
    i.read("sigma_speed_mps", o.initial.sigma_speed_mps);
    i.finish();
  }
  {
    song::OptionReader s = reader.child("start");
    s.read("window_s", o.start.window_s);
    s.read("station_step_m", o.start.station_step_m);
    s.read("lateral_step_m", o.start.lateral_step_m);
    s.read("commit_log_ratio", o.start.commit_log_ratio);
    s.read("min_time_s", o.start.min_time_s);
    s.read("prune_log_ratio", o.start.prune_log_ratio);
    s.read("separation_m", o.start.separation_m);
    s.read("max_wait_s", o.start.max_wait_s);
    s.read("max_hypotheses", o.start.max_hypotheses);
    s.finish();
  }
  {
    song::OptionReader r = reader.child("road_constraint");
    r.read("enabled", o.road_constraint.enabled);
    r.read("margin_m", o.road_constraint.margin_m);
    r.read("sigma_m", o.road_constraint.sigma_m);
    r.read("heading_sigma_rad", o.road_constraint.heading_sigma_rad);
    r.finish();
  }
  {
    song::OptionReader c = reader.child("self_calibration");
    c.read("passes", o.self_calibration.passes);
    c.finish();
  }
  reader.read("smooth", o.smooth);
  reader.read("smoother_lag_s", o.smoother_lag_s);
  reader.read("reorder_window_s", o.reorder_window_s);
  {
    song::OptionReader l = reader.child("lock");
    l.read("max_gated", o.lock.max_gated);
    l.read("window_s", o.lock.window_s);
    l.read("search_m", o.lock.search_m);
    l.read("station_step_m", o.lock.station_step_m);
    l.read("lateral_step_m", o.lock.lateral_step_m);
    l.finish();
  }
  {
    song::OptionReader l = reader.child("lanes");
    l.read("enabled", o.lanes.enabled);
    l.read("change_rate_per_s", o.lanes.change_rate_per_s);
    l.read("emission_exponent", o.lanes.emission_exponent);
    l.finish();
  }
  reader.finish();
  o.validate();
  return o;
}

}  // namespace tagnav::estimators
