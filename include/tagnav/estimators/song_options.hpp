#pragma once
/// \file
/// Options every Song method shares (docs/methods/fusion-ekf.md "Options"): output rate and
/// update scheme, ranging, geometry, the start state and the sensor switches. Plain structs
/// with defaults and validate(); YAML is read by song_option_reader.hpp.

#include <Eigen/Core>
#include <optional>

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/song_measurements.hpp"
#include "tagnav/estimators/song_ranging.hpp"
#include "tagnav/estimators/togashi_standstill.hpp"

namespace tagnav::estimators::song {

/// Where a filter without a configured `initial.position` takes its first state from.
enum class StartSource {
  kAuto,    ///< the first GNSS fix or the first multilateration fix, whichever comes first
  kGnss,    ///< the first GNSS fix only (`start: gnss`)
  kRanges,  ///< the first multilateration fix only (`start: ranges`)
};

/// Initial state; an absent position means "initialise from the first fix" (`start`).
struct InitialState {
  /// Start time [s]: events before it are ignored ("before initial.time_s"). Unset: the
  /// first event.
  std::optional<double> time_s;
  StartSource start = StartSource::kAuto;              ///< YAML `start: auto | gnss | ranges`
  std::optional<Eigen::Vector2d> position;             ///< [m]
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< [m/s]; auto: wheel speed along ψ
  std::optional<double> yaw;  ///< [rad]; auto: GNSS course, else latest compass, else 0
  double sigma_position_m = 3.0;
  double sigma_velocity_mps = 2.0;
  double sigma_yaw_rad = 0.3;  ///< used when the yaw is given or comes from a sensor
  double init_window_s = 1.0;  ///< auto-init: ranges received within this window
  void validate() const;
};

/// Options every Song method shares.
struct CommonOptions {
  double output_rate_hz = 10.0;     ///< estimate epochs per second (> 0)
  bool sequential_updates = false;  ///< false: one stacked update per timestamp (S eq. 17, 19)
  double gate_probability = 0.0;    ///< χ² gate probability in [0, 1); 0 = off (S has none)
  /// χ² gate probability of GNSS position fixes (2 degrees of freedom) in [0, 1); 0 = off.
  /// 0.999: a fix more than 3.7 σ (Mahalanobis) from the prediction is rejected
  /// ("gnss fix gated"), as a multipath fix at a tunnel portal would be.
  double gnss_gate_probability = 0.999;
  /// 1σ per horizontal axis [m] of a GNSS fix whose row states none (sigma_h_m = 0).
  double gnss_sigma_m = 3.0;
  double imu_timeout_s = 0.2;  ///< older IMU / odometry input is replaced by zero
  /// Late readings held back and re-ordered [s] (PipelineOptions::reorder_window_s); 0 = off.
  double reorder_window_s = 0.0;
  /// Coasting limit [s] (PipelineOptions::max_coast_s): epochs this long after the last input
  /// of any kind are without fix until a tag reading, range or GNSS fix arrives; > 0.
  double max_coast_s = 10.0;
  RangingOptions ranging;
  RangeGeometry geometry;
  InitialState initial;
  void validate() const;
  /// The pipeline settings these options imply.
  [[nodiscard]] PipelineOptions pipeline() const;
};

/// Sensor switches of the fusion methods (fusion-ekf, ukf, fukf, dr): false = the sensor's
/// events are counted as ignored ("<sensor> not used by configuration").
struct SensorSwitches {
  bool use_ranges = true;   ///< RFID and radio ranges as updates (dr: only for the start)
  bool use_wheel = true;    ///< wheel.csv and odometry.csv speeds
  bool use_compass = true;  ///< compass headings
  bool use_imu = true;      ///< IMU as the motion input (false: odometry yaw rate or none)
  bool use_gnss = true;     ///< GNSS fixes as updates (the start may still use them)
};

/// Zero-velocity hold of the 5-state filter methods (issue 15 item 3; not in S: S's drives
/// never stop): while togashi's detector (togashi_standstill.hpp — the wheel at 0 over
/// `detector.window_s`, or without a wheel a still IMU at a low speed) says the car stands,
/// every event adds the pseudo-measurement "velocity = 0" (along and across ψ, σ `sigma_mps`),
/// so the IMU's noise and bias cannot move the position. YAML map `standstill:` with enabled,
/// window_s, wheel_limit_mps, gyro_limit_rad_s, accel_sigma_mps2, accel_bias_mps2,
/// max_speed_mps, sigma_mps. docs/methods/fusion-ekf.md "Standstill".
struct StandstillHold {
  /// On by default since session 10 (not in S, whose drives never stop; the detector never
  /// engages on them): a parked car is held — zero speed, no dead-reckoning drift — at a
  /// whole-drive RMS that is better on some stop presets and worse on others
  /// (docs/methods/fusion-ekf.md "Standstill"). `standstill: {enabled: false}` = S's model.
  togashi::StandstillOptions detector;
  double sigma_mps = 0.01;  ///< 1σ of each zero-velocity row [m/s], > 0
  /// Ranges (RFID, radio) while stopped are ignored ("ranges while stopped (position
  /// held)"): a standing link keeps its shadowing, so its repeated readings are one draw,
  /// not independent evidence, and as updates they walk the held position (tight's
  /// zero_velocity.hold_rssi). false: used as at any other time.
  bool hold_ranges = false;
  /// Not in S (session 9): the hold never leaves the filter more certain of its position
  /// than at the stop's start. The position covariance of the first held epoch is kept as a
  /// floor and, while stopped, after every zero-velocity update the position block is raised
  /// back to it where it fell below (the PSD part of floor - P_pos is added): 20 s of one
  /// standing link's readings share one shadowing and are not 20 s of evidence. false: the
  /// zero-velocity rows and ranges shrink P as at any other time (session 8).
  bool keep_position_covariance = true;
  /// Throws tagnav::Error naming the field.
  void validate() const;
};

/// Checks the in-vehicle sensor noise of the 5-state filters (wheel σ > 0 [m/s], compass
/// σ > 0 [rad], non-holonomic σ >= 0 [m/s], 0 = off); throws tagnav::Error naming the key.
void validate_sensor_noise(double wheel_sigma_mps, double compass_sigma_rad,
                           double nonholonomic_sigma_mps);

}  // namespace tagnav::estimators::song
