// Options of `tight`: validation and the strict YAML reader (song::OptionReader: unknown keys
// are errors naming the key and line).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <optional>
#include <string>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/song_option_reader.hpp"
#include "tagnav/estimators/tight.hpp"

namespace tagnav::estimators {
namespace {

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}
bool positive(double value) { return value > 0.0 && std::isfinite(value); }
bool non_negative(double value) { return value >= 0.0 && std::isfinite(value); }

// One option of struct S: its YAML key and the member it sets (any type song::OptionReader
// reads). The tables below name each key once, beside its member.
template <class S>
struct Field {
  using Member = std::variant<double S::*, bool S::*, int S::*, std::optional<double> S::*,
                              std::optional<Eigen::Vector2d> S::*>;
  const char* key;
  Member member;
};

template <class S>
void read_fields(song::OptionReader& reader, S& target, std::initializer_list<Field<S>> fields) {
  for (const Field<S>& field : fields) {
    std::visit([&](auto member) { reader.read(field.key, target.*member); }, field.member);
  }
}

// The nested map `key:` (may be absent) into `target`; unknown keys in it are errors.
template <class S>
void read_map(song::OptionReader& parent, const char* key, S& target,
              std::initializer_list<Field<S>> fields) {
  song::OptionReader reader = parent.child(key);
  read_fields(reader, target, fields);
  reader.finish();
}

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
  require(non_negative(rssi_sigma), "rssi_sigma",
          "expected > 0 (dataset RSSI unit), or 0 for the unit's default");
  require(non_negative(huber_k), "huber_k", "expected >= 0 (0 = Gaussian)");
  require(gate_probability >= 0.0 && gate_probability < 1.0, "gate_probability",
          "expected a probability in [0, 1) (0 = no gating)");
  require(non_negative(linearisation.above_m), "linearisation.above_m",
          "expected >= 0 [m] (0 = every committed row)");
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
  require(non_negative(start.widen_m), "start.widen_m", "expected >= 0 [m]");
  require(non_negative(start.scale_step) && start.scale_step <= 0.2, "start.scale_step",
          "expected 0..0.2 (0 = the wheel's speed only)");
  require(non_negative(start.reopen_heading_sigma_rad) && start.reopen_heading_sigma_rad <= 1.0,
          "start.reopen_heading_sigma_rad", "expected 0..1 [rad] (0 = keep the committed heading)");
  require(non_negative(start.committed_q_yaw_rad2ps), "start.committed_q_yaw_rad2ps",
          "expected >= 0 [rad²/s] (0 = process_noise.q_yaw_rad2ps)");
  require(non_negative(start.reopen_scale_sigma) && start.reopen_scale_sigma <= 0.2,
          "start.reopen_scale_sigma", "expected 0..0.2 (0 = keep the committed scale)");
  require(non_negative(start.scale_bank_step) && start.scale_bank_step <= 0.1,
          "start.scale_bank_step", "expected 0..0.1 (0 = one committed filter)");
  require(non_negative(start.offset_bank_m) && start.offset_bank_m <= 10.0, "start.offset_bank_m",
          "expected 0..10 [m] (0 = one committed filter)");
  require(start.offset_bank_count >= 1 && start.offset_bank_count <= 5, "start.offset_bank_count",
          "expected 1..5 members on each side");
  require(non_negative(start.offset_bank_lateral_m) && start.offset_bank_lateral_m <= 5.0,
          "start.offset_bank_lateral_m", "expected 0..5 [m] (0 = along-track only)");
  require(non_negative(start.offset_bank_scale_step) && start.offset_bank_scale_step <= 0.1,
          "start.offset_bank_scale_step", "expected 0..0.1 (0 = the winner's scale only)");
  require(start.offset_bank_m <= 0.0 || start.scale_bank_step <= 0.0, "start.offset_bank_m",
          "expected 0 when start.scale_bank_step is set (one bank at a time)");
  require(non_negative(start.basin_m), "start.basin_m",
          "expected >= 0 [m] (0 = the leader's lead alone)");
  require(non_negative(start.max_wait_m), "start.max_wait_m",
          "expected >= 0 [m] (0 = start.max_wait_s alone)");
  require(non_negative(start.extend_lead), "start.extend_lead",
          "expected >= 0 (0 = restart at start.max_wait_s whatever the lead)");
  require(positive(start.extend_s), "start.extend_s", "expected > 0 [s]");
  require(start.confirm_tags >= 0 && start.confirm_tags <= 20, "start.confirm_tags",
          "expected 0..20 distinct tags (0 = commit at the first margin)");
  require(positive(start.max_wait_s) && start.max_wait_s > start.window_s + start.min_time_s,
          "start.max_wait_s", "expected > start.window_s + start.min_time_s [s]");
  require(start.max_hypotheses >= 1 && start.max_hypotheses <= 100000, "start.max_hypotheses",
          "expected 1..100000");
  require(non_negative(road_constraint.margin_m), "road_constraint.margin_m", "expected >= 0 [m]");
  require(positive(road_constraint.sigma_m), "road_constraint.sigma_m", "expected > 0 [m]");
  require(non_negative(road_constraint.heading_sigma_rad), "road_constraint.heading_sigma_rad",
          "expected >= 0 [rad] (0 = off)");
  require(non_negative(road_constraint.heading_release_radps),
          "road_constraint.heading_release_radps", "expected >= 0 [rad/s] (0 = never left out)");
  require(non_negative(road_constraint.heading_release_s), "road_constraint.heading_release_s",
          "expected >= 0 [s]");
  require(self_calibration.passes >= 0 && self_calibration.passes <= 10, "self_calibration.passes",
          "expected 0..10");
  require(self_calibration.passes == 0 || smooth, "self_calibration.passes",
          "expected smooth: true (the law is refitted against the smoothed drive)");
  require(non_negative(smoother_lag_s), "smoother_lag_s", "expected >= 0 [s] (0 = no lag)");
  require(non_negative(reorder_window_s) && reorder_window_s <= 10.0, "reorder_window_s",
          "expected 0..10 [s] (0 = no reordering)");
  require(positive(max_coast_s), "max_coast_s", "expected > 0 [s]");
  require(!(smooth && smoother_lag_s > 0.0), "smoother_lag_s",
          "expected 0 with smooth: true (fixed-interval or fixed-lag, not both)");
  require(lock.max_gated >= 0, "lock.max_gated", "expected >= 0 (0 = off)");
  require(positive(lock.window_s), "lock.window_s", "expected > 0 [s]");
  require(non_negative(lock.search_m) && lock.search_m <= 50.0, "lock.search_m",
          "expected 0..50 [m]");
  require(positive(lock.station_step_m), "lock.station_step_m", "expected > 0 [m]");
  require(positive(lock.lateral_step_m), "lock.lateral_step_m", "expected > 0 [m]");
  require(non_negative(lock.scan_above_m), "lock.scan_above_m", "expected >= 0 [m]");
  require(non_negative(lock.scan_along_m) && lock.scan_along_m <= 10.0, "lock.scan_along_m",
          "expected 0..10 [m] (0 = off)");
  require(positive(lock.scan_step_m), "lock.scan_step_m", "expected > 0 [m]");
  require(non_negative(lock.scan_lateral_m) && lock.scan_lateral_m <= 5.0, "lock.scan_lateral_m",
          "expected 0..5 [m]");
  require(positive(lock.scan_time_s), "lock.scan_time_s", "expected > 0 [s]");
  require(positive(lock.scan_log_ratio), "lock.scan_log_ratio", "expected > 0");
  require(lock.scan_every >= 1, "lock.scan_every", "expected >= 1");
  require(non_negative(lock.outage_s), "lock.outage_s", "expected >= 0 [s] (0 = off)");
  require(non_negative(outliers.packet_sigma), "outliers.packet_sigma",
          "expected >= 0 [σ] (0 = off)");
  require(outliers.min_rows >= 3, "outliers.min_rows", "expected >= 3 (a median needs a majority)");
  require(non_negative(correlated.tag_sigma), "correlated.tag_sigma",
          "expected >= 0 [dataset unit] (0 = off)");
  require(non_negative(correlated.tag_decorrelation_m), "correlated.tag_decorrelation_m",
          "expected >= 0 [m] (0 = constant)");
  require(positive(correlated.forget_m), "correlated.forget_m", "expected > 0 [m]");
  require(non_negative(compass_disturbance.sigma_rad), "compass_disturbance.sigma_rad",
          "expected >= 0 [rad] (0 = off)");
  require(positive(compass_disturbance.decorrelation_m), "compass_disturbance.decorrelation_m",
          "expected > 0 [m]");
  require(non_negative(lanes.change_rate_per_s), "lanes.change_rate_per_s", "expected >= 0 [1/s]");
  require(lanes.emission_exponent > 0.0 && lanes.emission_exponent <= 1.0,
          "lanes.emission_exponent", "expected a value in (0, 1]");
}

TightOptions TightOptions::from_yaml(const YAML::Node& node) {
  using O = TightOptions;
  TightOptions o;
  song::OptionReader reader(node, "");
  read_fields(reader, o,
              {{"output_rate_hz", &O::output_rate_hz},
               {"rssi_sigma", &O::rssi_sigma},
               {"huber_k", &O::huber_k},
               {"gate_probability", &O::gate_probability},
               {"wheel_sigma_mps", &O::wheel_sigma_mps},
               {"compass_sigma_rad", &O::compass_sigma_rad},
               {"use_wheel", &O::use_wheel},
               {"use_compass", &O::use_compass},
               {"use_gnss", &O::use_gnss},
               {"use_odometry", &O::use_odometry},
               {"use_ranges", &O::use_ranges},
               {"range_sigma_m", &O::range_sigma_m},
               {"gnss_sigma_m", &O::gnss_sigma_m},
               {"imu_timeout_s", &O::imu_timeout_s},
               {"vehicle_height_m", &O::vehicle_height_m},
               {"smooth", &O::smooth},
               {"smoother_lag_s", &O::smoother_lag_s},
               {"reorder_window_s", &O::reorder_window_s},
               {"max_coast_s", &O::max_coast_s}});
  read_map(reader, "ranging", o.ranging,
           {{"r1", &O::Ranging::r1},
            {"exponent", &O::Ranging::exponent},
            {"max_range_m", &O::Ranging::max_range_m},
            {"sigma_from_model", &O::Ranging::sigma_from_model}});
  read_map(reader, "image", o.image,
           {{"frequency_mhz", &O::Image::frequency_mhz},
            {"wall_reflection", &O::Image::wall_reflection},
            {"floor_reflection", &O::Image::floor_reflection},
            {"ceiling_reflection", &O::Image::ceiling_reflection},
            {"max_order", &O::Image::max_order},
            {"width_m", &O::Image::width_m},
            {"height_m", &O::Image::height_m},
            {"units_per_db", &O::Image::units_per_db},
            {"fringe_averaging", &O::Image::fringe_averaging}});
  read_map(
      reader, "linearisation", o.linearisation,
      {{"sigma_points", &O::Linearisation::sigma_points}, {"above_m", &O::Linearisation::above_m}});
  read_map(reader, "zero_velocity", o.zero_velocity,
           {{"enabled", &O::ZeroVelocity::enabled},
            {"wheel_threshold_mps", &O::ZeroVelocity::wheel_threshold_mps},
            {"gyro_threshold_radps", &O::ZeroVelocity::gyro_threshold_radps},
            {"sigma_mps", &O::ZeroVelocity::sigma_mps},
            {"hold_rssi", &O::ZeroVelocity::hold_rssi},
            {"imu_detector", &O::ZeroVelocity::imu_detector},
            {"imu_speed_mps", &O::ZeroVelocity::imu_speed_mps},
            {"imu_accel_mps2", &O::ZeroVelocity::imu_accel_mps2},
            {"imu_window_s", &O::ZeroVelocity::imu_window_s}});
  using Q = tight::ProcessNoise;
  read_map(reader, "process_noise", o.process_noise,
           {{"accel_sigma_mps2", &Q::accel_sigma_mps2},
            {"gyro_sigma_radps", &Q::gyro_sigma_radps},
            {"imu_rate_hz", &Q::imu_rate_hz},
            {"q_speed_m2ps3", &Q::q_speed_m2ps3},
            {"q_yaw_rad2ps", &Q::q_yaw_rad2ps},
            {"q_position_m2pm", &Q::q_position_m2pm},
            {"gyro_bias_walk", &Q::gyro_bias_walk},
            {"accel_bias_walk", &Q::accel_bias_walk},
            {"wheel_scale_walk", &Q::wheel_scale_walk},
            {"compass_bias_walk", &Q::compass_bias_walk}});
  read_map(reader, "biases", o.biases,
           {{"gyro_bias_sigma_radps", &O::Biases::gyro_bias_sigma_radps},
            {"accel_bias_sigma_mps2", &O::Biases::accel_bias_sigma_mps2},
            {"wheel_scale_sigma", &O::Biases::wheel_scale_sigma},
            {"compass_bias_sigma_rad", &O::Biases::compass_bias_sigma_rad}});
  read_map(reader, "initial", o.initial,
           {{"position", &O::Initial::position},
            {"yaw", &O::Initial::yaw},
            {"speed_mps", &O::Initial::speed_mps},
            {"sigma_position_m", &O::Initial::sigma_position_m},
            {"sigma_yaw_rad", &O::Initial::sigma_yaw_rad},
            {"sigma_speed_mps", &O::Initial::sigma_speed_mps}});
  read_map(reader, "start", o.start,
           {{"window_s", &O::Start::window_s},
            {"station_step_m", &O::Start::station_step_m},
            {"lateral_step_m", &O::Start::lateral_step_m},
            {"commit_log_ratio", &O::Start::commit_log_ratio},
            {"min_time_s", &O::Start::min_time_s},
            {"prune_log_ratio", &O::Start::prune_log_ratio},
            {"separation_m", &O::Start::separation_m},
            {"max_wait_s", &O::Start::max_wait_s},
            {"max_wait_m", &O::Start::max_wait_m},
            {"extend_lead", &O::Start::extend_lead},
            {"extend_s", &O::Start::extend_s},
            {"basin_m", &O::Start::basin_m},
            {"max_hypotheses", &O::Start::max_hypotheses},
            {"widen_m", &O::Start::widen_m},
            {"scale_step", &O::Start::scale_step},
            {"reopen_scale_sigma", &O::Start::reopen_scale_sigma},
            {"reopen_heading_sigma_rad", &O::Start::reopen_heading_sigma_rad},
            {"committed_q_yaw_rad2ps", &O::Start::committed_q_yaw_rad2ps},
            {"reopen_every_commit", &O::Start::reopen_every_commit},
            {"fringe_averaging", &O::Start::fringe_averaging},
            {"fringe_variance", &O::Start::fringe_variance},
            {"confirm_tags", &O::Start::confirm_tags},
            {"scale_bank_step", &O::Start::scale_bank_step},
            {"offset_bank_m", &O::Start::offset_bank_m},
            {"offset_bank_count", &O::Start::offset_bank_count},
            {"offset_bank_lateral_m", &O::Start::offset_bank_lateral_m},
            {"offset_bank_scale_step", &O::Start::offset_bank_scale_step}});
  read_map(reader, "road_constraint", o.road_constraint,
           {{"enabled", &O::RoadConstraint::enabled},
            {"margin_m", &O::RoadConstraint::margin_m},
            {"sigma_m", &O::RoadConstraint::sigma_m},
            {"heading_sigma_rad", &O::RoadConstraint::heading_sigma_rad},
            {"heading_release_radps", &O::RoadConstraint::heading_release_radps},
            {"heading_release_s", &O::RoadConstraint::heading_release_s},
            {"scored", &O::RoadConstraint::scored},
            {"truncated", &O::RoadConstraint::truncated}});
  read_map(reader, "self_calibration", o.self_calibration,
           {{"passes", &O::SelfCalibration::passes}});
  read_map(reader, "lock", o.lock,
           {{"max_gated", &O::Lock::max_gated},
            {"window_s", &O::Lock::window_s},
            {"search_m", &O::Lock::search_m},
            {"station_step_m", &O::Lock::station_step_m},
            {"lateral_step_m", &O::Lock::lateral_step_m},
            {"keep_held", &O::Lock::keep_held},
            {"held_until_beaten", &O::Lock::held_until_beaten},
            {"learn_outlier_share", &O::Lock::learn_outlier_share},
            {"scan_along_m", &O::Lock::scan_along_m},
            {"scan_regress", &O::Lock::scan_regress},
            {"scan_veto", &O::Lock::scan_veto},
            {"scan_above_m", &O::Lock::scan_above_m},
            {"scan_step_m", &O::Lock::scan_step_m},
            {"scan_lateral_m", &O::Lock::scan_lateral_m},
            {"scan_time_s", &O::Lock::scan_time_s},
            {"scan_log_ratio", &O::Lock::scan_log_ratio},
            {"scan_every", &O::Lock::scan_every},
            {"outage_s", &O::Lock::outage_s}});
  read_map(reader, "outliers", o.outliers,
           {{"packet_sigma", &O::Outliers::packet_sigma}, {"min_rows", &O::Outliers::min_rows}});
  read_map(reader, "correlated", o.correlated,
           {{"tag_sigma", &O::Correlated::tag_sigma},
            {"tag_decorrelation_m", &O::Correlated::tag_decorrelation_m},
            {"forget_m", &O::Correlated::forget_m},
            {"split", &O::Correlated::split},
            {"searching", &O::Correlated::searching}});
  read_map(reader, "compass_disturbance", o.compass_disturbance,
           {{"sigma_rad", &O::CompassDisturbance::sigma_rad},
            {"decorrelation_m", &O::CompassDisturbance::decorrelation_m}});
  read_map(reader, "lanes", o.lanes,
           {{"enabled", &O::Lanes::enabled},
            {"change_rate_per_s", &O::Lanes::change_rate_per_s},
            {"emission_exponent", &O::Lanes::emission_exponent}});
  reader.finish();
  o.validate();
  return o;
}

}  // namespace tagnav::estimators
