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
///    a tunnel) + white noise, wrapped to (-pi, pi].
/// Every option struct has defaults (a quiet sensor) and validate().

#include <cstdint>
#include <vector>

#include "tagnav/io/records.hpp"
#include "tagnav/sim/outage.hpp"
#include "tagnav/sim/trajectory.hpp"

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

/// All in-vehicle sensors.
struct SensorOptions {
  ImuOptions imu;
  WheelOptions wheel;
  CompassOptions compass;
  void validate() const;  ///< fields prefixed "imu.", "wheel.", "compass."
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

}  // namespace tagnav::sim
