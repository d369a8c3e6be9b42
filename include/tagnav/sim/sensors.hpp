#pragma once
/// \file
/// In-vehicle sensor models of the simulator (docs/simulator.md), one per sensor with its
/// own rate (PX4-ECL sensor_simulator style):
///  - IMU: specific force incl. gravity and angular rate in body axes, from the closed-form
///    trajectory, plus white noise, a turn-on bias and a bias random walk per axis; optional
///    outages (no samples);
///  - wheel speed: |v| (1 + scale-factor error) + white noise, clamped at 0, exactly 0 at a
///    standstill (no wheel pulses);
///  - compass: yaw + fixed bias + disturbance (AR(1) in travelled distance, e.g. the steel of
///    a tunnel) + white noise, wrapped to (-pi, pi];
///  - ranging radio (UWB-like, dataset format v2 ranges.csv): distance from one vehicle
///    antenna to each tag / anchor in range + white noise + NLOS outliers (positive excess);
///  - GNSS (gnss.csv): vehicle-centre position + first-order Gauss-Markov error, no fix in
///    covered sections (tunnels) and outages, optional ground speed and course;
///  - odometry (odometry.csv): speed with scale-factor error and noise (exactly 0 at a
///    standstill) + body-z rate with bias and noise.
/// Every option struct has defaults (a quiet sensor; the format-v2 sensors off) and
/// validate().

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tagnav/io/records.hpp"
#include "tagnav/sim/outage.hpp"
#include "tagnav/sim/trajectory.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::sim {

/// IMU model. Noise figures are 1-sigma per sample at the given rate.
struct ImuOptions {
  bool present = true;
  double rate_hz = 100.0;                        ///< (0, 10000]
  double accel_noise_mps2 = 0.0;                 ///< white noise per axis [m/s^2]
  double gyro_noise_radps = 0.0;                 ///< white noise per axis [rad/s]
  double accel_bias_mps2 = 0.0;                  ///< 1-sigma turn-on bias per axis [m/s^2]
  double accel_bias_walk_mps2_per_sqrt_s = 0.0;  ///< bias random walk density
  double gyro_bias_radps = 0.0;                  ///< 1-sigma turn-on bias per axis [rad/s]
  double gyro_bias_walk_radps_per_sqrt_s = 0.0;  ///< bias random walk density
  /// Intervals without IMU samples (fault injection); the biases keep walking through them.
  std::vector<Outage> outages;
  void validate() const;  ///< throws tagnav::Error naming the field
};

/// Wheel-speed (odometer) model.
struct WheelOptions {
  bool present = true;
  double rate_hz = 100.0;
  double noise_mps = 0.0;           ///< white noise [m/s]
  double scale_factor_error = 0.0;  ///< fixed fractional error (0.01 = reads 1 % high)
  double scale_factor_sigma = 0.0;  ///< 1-sigma random per-run scale-factor error, added
  void validate() const;
};

/// Electronic compass model.
struct CompassOptions {
  bool present = true;
  double rate_hz = 10.0;
  double noise_rad = 0.0;                     ///< white noise [rad]
  double bias_rad = 0.0;                      ///< fixed bias [rad]
  double bias_sigma_rad = 0.0;                ///< 1-sigma random per-run bias [rad], added
  double disturbance_sigma_rad = 0.0;         ///< magnetic disturbance 1-sigma [rad]
  double disturbance_decorrelation_m = 10.0;  ///< its decorrelation distance [m], > 0
  void validate() const;
};

/// A ranging radio (UWB two-way ranging, Wi-Fi/BLE RTT) on one vehicle antenna measuring the
/// distance to every tag of the scenario (the anchors) within max_range_m, once per epoch at
/// rate_hz. Off by default.
struct RangesOptions {
  bool present = false;
  double rate_hz = 10.0;             ///< epochs per second, (0, 10000]
  int antenna = 0;                   ///< vehicle antenna carrying the radio (its lever arm), >= 0
  double noise_m = 0.0;              ///< white range noise, 1-sigma [m], >= 0
  double max_range_m = 50.0;         ///< no range to a tag farther than this (3-D) [m], > 0
  double dropout_probability = 0.0;  ///< a range lost, per range, in [0, 1)
  /// Non-line-of-sight readings, per range, in [0, 1]: the signal took a longer path, so the
  /// range reads long by an exponential excess of mean nlos_bias_mean_m (never short).
  double nlos_probability = 0.0;
  double nlos_bias_mean_m = 1.0;  ///< [m], > 0
  /// Write range_sigma_m = noise_m (a radio that reports it); nothing when noise_m is 0.
  bool write_sigma = true;
  std::vector<Outage> outages;  ///< intervals without ranges
  void validate() const;        ///< throws tagnav::Error naming the field
};

/// A stretch of road without sky view (tunnel, covered section): no GNSS fix while the
/// vehicle centre's station lies in [start_station_m, end_station_m).
struct CoveredSection {
  double start_station_m = 0.0;  ///< [m], >= 0
  double end_station_m = 0.0;    ///< [m], > start
};

/// GNSS receiver: fixes of the vehicle centre (ENU) at rate_hz. Off by default.
struct GnssOptions {
  bool present = false;
  double rate_hz = 1.0;    ///< (0, 10000]
  double noise_h_m = 0.0;  ///< position error 1-sigma per horizontal axis [m], >= 0
  double noise_v_m = 0.0;  ///< vertical 1-sigma [m], >= 0
  bool height = true;      ///< 3-D fixes (z, sigma_v_m); false = 2-D fixes
  /// Time constant of the first-order Gauss-Markov position error [s], >= 0; 0 = white.
  /// Receiver errors (multipath, atmosphere) are correlated over tens of seconds.
  double correlation_time_s = 0.0;
  /// Reported 1-sigma when the noise is 0 [m] (a fix must state a sigma > 0).
  double min_reported_sigma_m = 0.01;
  bool velocity = false;                ///< write speed_mps and course_rad
  double speed_noise_mps = 0.0;         ///< ground-speed white noise [m/s], >= 0
  double course_noise_rad = 0.0;        ///< course white noise [rad], >= 0
  double course_min_speed_mps = 0.5;    ///< no course below this true ground speed [m/s], >= 0
  std::vector<CoveredSection> covered;  ///< no fix inside these station ranges
  std::vector<Outage> outages;          ///< no fix inside these time intervals
  void validate() const;
};

/// Odometry: speed along body x and rate of turn about body z (a robot's differential drive,
/// a car's CAN speed + yaw-rate sensor). Off by default.
struct OdometryOptions {
  bool present = false;
  double rate_hz = 50.0;                  ///< (0, 10000]
  double speed_noise_mps = 0.0;           ///< white noise [m/s], >= 0
  double speed_scale_factor_error = 0.0;  ///< fixed fractional error, in (-0.5, 0.5)
  double yaw_rate_noise_radps = 0.0;      ///< white noise [rad/s], >= 0
  double yaw_rate_bias_radps = 0.0;       ///< fixed bias [rad/s], |b| < 1
  void validate() const;
};

/// All in-vehicle sensors.
struct SensorOptions {
  ImuOptions imu;
  WheelOptions wheel;
  CompassOptions compass;
  RangesOptions ranges;
  GnssOptions gnss;
  OdometryOptions odometry;
  /// Fields prefixed "imu.", "wheel.", "compass.", "ranges.", "gnss.", "odometry.".
  void validate() const;
};

/// Sample times k / rate for k = 0.. while <= duration (exact multiples, no drift).
[[nodiscard]] std::vector<double> sample_times(double rate_hz, double duration_s);

/// IMU records at options.rate_hz over the trajectory; noise from the kImu stream of `seed`.
[[nodiscard]] std::vector<io::ImuRecord> simulate_imu(const Trajectory& trajectory,
                                                      const ImuOptions& options,
                                                      std::uint64_t seed);
/// Wheel-speed records; noise from the kWheel stream.
[[nodiscard]] std::vector<io::WheelRecord> simulate_wheel(const Trajectory& trajectory,
                                                          const WheelOptions& options,
                                                          std::uint64_t seed);
/// Compass records; noise from the kCompass stream.
[[nodiscard]] std::vector<io::CompassRecord> simulate_compass(const Trajectory& trajectory,
                                                              const CompassOptions& options,
                                                              std::uint64_t seed);
/// Ranges from the antenna options.antenna (lever arm antennas_body[antenna]) to every tag
/// within options.max_range_m, at each epoch in tag-id order; noise from the kRanges stream.
/// Throws tagnav::Error (field "ranges.antenna") when the antenna does not exist.
[[nodiscard]] std::vector<io::RangeRecord> simulate_ranges(
    const Trajectory& trajectory, const site::TagDatabase& tags,
    const std::vector<Eigen::Vector3d>& antennas_body, const RangesOptions& options,
    std::uint64_t seed);
/// GNSS fixes; error from the kGnss stream.
[[nodiscard]] std::vector<io::GnssRecord> simulate_gnss(const Trajectory& trajectory,
                                                        const GnssOptions& options,
                                                        std::uint64_t seed);
/// Odometry records; noise from the kOdometry stream.
[[nodiscard]] std::vector<io::OdometryRecord> simulate_odometry(const Trajectory& trajectory,
                                                                const OdometryOptions& options,
                                                                std::uint64_t seed);

}  // namespace tagnav::sim
