#pragma once
// Private: the vehicle state of the bound and its linearisation along the true trajectory
// (docs/bound.md "State and models").

#include <Eigen/Core>
#include <vector>

#include "tagnav/io/records.hpp"

namespace tagnav::bound::detail {

/// State of the bound: horizontal position, horizontal speed along the heading, heading,
/// and the nuisance states the sensors' bias models add.
enum : int {
  kPe,                  ///< east [m]
  kPn,                  ///< north [m]
  kSpeed,               ///< horizontal speed [m/s]
  kYaw,                 ///< heading [rad]
  kGyroBias,            ///< yaw-rate bias [rad/s]
  kAccelBias,           ///< longitudinal accelerometer bias [m/s^2]
  kWheelScale,          ///< wheel scale-factor error [-]
  kCompassBias,         ///< constant compass bias [rad]
  kCompassDisturbance,  ///< AR(1) compass disturbance (in travelled distance) [rad]
  kGnssErrorEast,       ///< first-order Gauss–Markov GNSS position error, east [m]
  kGnssErrorNorth,      ///< and north [m]
  kDim
};

using Matrix = Eigen::Matrix<double, kDim, kDim>;
using Vector = Eigen::Matrix<double, kDim, 1>;

/// Ground truth at one instant (interpolated).
struct TruthSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< ENU [m], vehicle centre
  double yaw = 0.0;                                    ///< [rad] (unwrapped)
  double speed = 0.0;                                  ///< [m/s]
};

/// Linear interpolation of groundtruth.csv (yaw unwrapped), clamped at the ends.
class TruthTrack {
 public:
  explicit TruthTrack(const std::vector<io::GroundTruthRecord>& records);
  [[nodiscard]] TruthSample at(double t) const;
  [[nodiscard]] double start() const { return t_.front(); }
  [[nodiscard]] double end() const { return t_.back(); }

 private:
  std::vector<double> t_;
  std::vector<Eigen::Vector3d> position_;
  std::vector<double> yaw_;
  std::vector<double> speed_;
};

/// Continuous-time noise of the motion model (densities, per state).
struct MotionNoise {
  double speed_psd = 0.0;       ///< [(m/s^2)^2 / Hz]: accelerometer white noise, or no-IMU model
  double yaw_psd = 0.0;         ///< [(rad/s)^2 / Hz]: gyro white noise, or no-IMU model
  double gyro_bias_psd = 0.0;   ///< bias random walk [(rad/s)^2 / s]
  double accel_bias_psd = 0.0;  ///< [(m/s^2)^2 / s]
  bool gyro_bias = false;       ///< the IMU drives speed and yaw (bias states coupled)
  bool accel_bias = false;
  double disturbance_sigma_rad = 0.0;    ///< compass disturbance stationary σ [rad]
  double disturbance_length_m = 1.0;     ///< its decorrelation distance [m]
  double gnss_error_sigma_m = 0.0;       ///< GNSS error stationary σ per axis [m]; 0 = white
  double gnss_correlation_time_s = 0.0;  ///< its time constant [s] (with a σ > 0)
};

/// Continuous-time Jacobian A of the motion model at the truth (dx/dt = A x + noise).
[[nodiscard]] Matrix continuous_jacobian(const TruthSample& truth, const MotionNoise& noise);

/// Discrete transition F and noise Q over [t, t + dt] linearised at the truth at mid-step
/// (second-order series in dt: dt <= BoundOptions::max_step_s keeps the error ~ (A dt)^3).
void transition(const TruthSample& truth, const MotionNoise& noise, double dt, Matrix& F,
                Matrix& Q);

}  // namespace tagnav::bound::detail
