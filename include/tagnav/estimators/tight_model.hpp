#pragma once
/// \file
/// Models of the `tight` method (SPEC §4.3 "tight", docs/methods/tight.md): the 8-state
/// vehicle model propagated with each IMU sample, and the scalar measurement models — RSSI
/// of one reading at one antenna in its own (log-normal) domain, wheel speed, compass,
/// zero velocity and zero yaw rate. Pure functions of the state: no event loop, no options
/// parsing, so a later event pipeline can host them unchanged.

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <vector>

namespace tagnav::estimators::tight {

/// State order. Speed is along body x (non-holonomic by construction: the car does not
/// slide sideways), so the horizontal velocity is v [cos ψ, sin ψ].
enum StateIndex : int {
  kPe = 0,       ///< east position of the vehicle centre [m]
  kPn,           ///< north position [m]
  kSpeed,        ///< speed along body x [m/s]
  kYaw,          ///< ψ, body x from east, CCW [rad] (docs/conventions.md)
  kGyroBias,     ///< gyro z bias [rad/s]: ω_true = ω_measured − b_g
  kAccelBias,    ///< accelerometer x bias [m/s²]: a_true = f_x − b_a − g sin θ
  kWheelScale,   ///< wheel scale error s: wheel = (1 + s) v
  kCompassBias,  ///< compass bias [rad]: compass = ψ + b_c (+ d: TightOptions::compass_disturbance)
  kStateDim
};

using State = Eigen::Matrix<double, kStateDim, 1>;
using StateMatrix = Eigen::Matrix<double, kStateDim, kStateDim>;
using Row = Eigen::Matrix<double, 1, kStateDim>;

/// Standard gravity [m/s²].
inline constexpr double kGravity = 9.80665;

/// IMU input held over one propagation step.
struct ImuInput {
  double yaw_rate_radps = 0.0;  ///< gyro z, measured [rad/s]
  double accel_x_mps2 = 0.0;    ///< specific force along body x, measured [m/s²]
  double pitch_rad = 0.0;       ///< road pitch along body x (+ nose up) [rad]; 0 without a road
};

/// Process noise of the propagation (white over each step plus random walks).
struct ProcessNoise {
  double accel_sigma_mps2 = 0.1;     ///< accelerometer noise per sample, 1σ [m/s²]
  double gyro_sigma_radps = 0.0035;  ///< gyro noise per sample, 1σ [rad/s]
  double imu_rate_hz = 100.0;        ///< the rate the per-sample σ refers to [Hz], > 0
  double q_speed_m2ps3 = 0.05;       ///< model error on the speed [m²/s³]
  double q_yaw_rad2ps = 1e-5;        ///< model error on ψ [rad²/s]
  /// Model error on position per metre travelled (path vs. body x) [m²/m]: none when stopped.
  double q_position_m2pm = 1e-4;
  double gyro_bias_walk = 4e-5;     ///< gyro bias random walk [rad/s/√s]
  double accel_bias_walk = 1e-3;    ///< accel bias random walk [m/s²/√s]
  double wheel_scale_walk = 1e-5;   ///< wheel scale random walk [1/√s]
  double compass_bias_walk = 2e-3;  ///< compass bias random walk [rad/√s] (tunnel steel)
};

/// x' = f(x, u, dt): midpoint integration of ṗ = v [cos ψ, sin ψ], v̇ = f_x − b_a − g sin θ,
/// ψ̇ = ω − b_g; biases constant. `F` (optional) receives ∂f/∂x, analytic.
[[nodiscard]] State propagate(const State& x, const ImuInput& u, double dt,
                              StateMatrix* F = nullptr);

/// Q(dt) of the step, Q(0) = 0.
[[nodiscard]] StateMatrix process_noise(const State& x, const ProcessNoise& noise, double dt);

/// The RSSI the filter expects at a distance, in the dataset's RSSI unit. Either the
/// log-distance law h = r1 − 10 n log10 d (S's 0–255 scale is a linear map of dBm, so the
/// same form holds there with scaled r1 and n), or — when `table` is filled — a ranging
/// model's forward map h(d) tabulated on a log10 d grid (monotone, smoothed), with r1 its
/// value at 1 m. A tag's own r1 shifts either curve by (r1_tag − r1).
struct RssiLaw {
  double r1 = -70.0;            ///< RSSI at 1 m (T Table V: −70 dBm)
  double exponent = 2.0;        ///< n (T eq. 1: 2); unused with a table
  double min_distance_m = 0.1;  ///< distance floor (near field; keeps h and H finite) [m]
  std::vector<double> table;    ///< h at log10 d = table_log10_d0 + i · table_step
  double table_log10_d0 = -1.0;
  double table_step = 0.02;

  /// h(d) and dh/dd for a tag with RSSI `r1_tag` at 1 m.
  void evaluate(double distance_m, double r1_tag, double& h, double& dh_dd) const;
  /// The distance at which the law expects `rssi` (the inverse; clamped to the table).
  [[nodiscard]] double implied_distance(double rssi, double r1_tag) const;
};

/// One RSSI reading to update with.
struct RssiReading {
  Eigen::Vector3d p_tag_enu = Eigen::Vector3d::Zero();       ///< [m]
  Eigen::Vector3d p_antenna_body = Eigen::Vector3d::Zero();  ///< lever arm [m]
  double vehicle_height_m = 0.0;  ///< ENU z of the vehicle centre at the reading [m]
  double r1 = -70.0;              ///< this tag's RSSI at 1 m
  double rssi = 0.0;              ///< measured
};

/// A reading's antenna for state x: p = [pe, pn, vehicle height] + R_z(ψ) l (3-D, l the
/// lever arm), and ∂p/∂ψ of its horizontal part — one place for the RSSI, range and image
/// rows.
struct AntennaPosition {
  Eigen::Vector3d p_enu;   ///< [m]
  Eigen::Vector2d d_dyaw;  ///< ∂(pe, pn)/∂ψ = [−s lx − c ly, c lx − s ly] [m/rad]
};
[[nodiscard]] inline AntennaPosition antenna_position(const State& x, const RssiReading& r) {
  const double c = std::cos(x(kYaw));
  const double s = std::sin(x(kYaw));
  const Eigen::Vector3d& l = r.p_antenna_body;
  return {Eigen::Vector3d(x(kPe) + c * l.x() - s * l.y(), x(kPn) + s * l.x() + c * l.y(),
                          r.vehicle_height_m + l.z()),
          Eigen::Vector2d(-s * l.x() - c * l.y(), c * l.x() - s * l.y())};
}

/// Scalar measurement prediction with its Jacobian row.
struct ScalarPrediction {
  double value = 0.0;
  Row H = Row::Zero();
  double distance_m = 0.0;  ///< RSSI rows: tag–antenna 3-D distance [m]
  /// The prediction's own variance beyond H P Hᵀ (0 for a first-order prediction; the
  /// linearisation error of a statistical one, tight_linearisation.hpp). The filter adds it
  /// to the row's variance as it adds a shared error's.
  double variance = 0.0;
};

/// h = r1 − 10 n log10 |p_tag − (p + R(ψ) l)| with the antenna at [pe, pn, z] + R_z(ψ) l;
/// H has entries on pe, pn, ψ (the height is taken as known).
[[nodiscard]] ScalarPrediction predict_rssi(const State& x, const RssiReading& reading,
                                            const RssiLaw& law);
/// A measured tag–antenna distance (ranges.csv): d = |p_tag − (p + R(ψ) l)| with the antenna
/// at [pe, pn, z] + R_z(ψ) l; H on pe, pn, ψ. `reading.r1` / `rssi` are unused.
[[nodiscard]] ScalarPrediction predict_range(const State& x, const RssiReading& reading);
/// wheel = (1 + s) v.
[[nodiscard]] ScalarPrediction predict_wheel(const State& x);
/// compass = ψ + b_c (an angle: residuals wrapped).
[[nodiscard]] ScalarPrediction predict_compass(const State& x);
/// zero velocity: v (measured 0 when stopped).
[[nodiscard]] ScalarPrediction predict_speed(const State& x);
/// zero yaw rate when stopped: measured gyro z = b_g.
[[nodiscard]] ScalarPrediction predict_gyro_bias(const State& x);

/// The inequality |offset| <= limit on a scalar of the state (the road's lateral offset) as one
/// row: the scalar's Gaussian N(m, s²), s² = H P Hᵀ, truncated to [−limit, limit] (the "PDF
/// truncation" of D. Simon, "Kalman filtering with state constraints: a survey", IET Control
/// Theory Appl. 4(8), 2010): the doubly truncated normal's mean m_t and variance s_t², given as
/// the measurement z with noise σ = √R whose Kalman update yields them exactly:
/// R = s² s_t² / (s² − s_t²), z = m + (m_t − m)(s² + R) / s².
struct TruncationRow {
  double z = 0.0;
  double sigma = 0.0;
};
/// Rows only where a limit is within this many σ of the mean (elsewhere the truncation moves
/// the moments by less than ~1e-4 σ).
inline constexpr double kTruncationSigmas = 4.0;
/// Nullopt when both limits are beyond kTruncationSigmas, or when the Gaussian keeps less than
/// 1e-9 of its mass inside (the mean many σ outside: the moments lose their digits; the
/// caller then clamps), or for a non-finite mean or variance <= 0.
[[nodiscard]] std::optional<TruncationRow> truncation_row(double mean, double variance,
                                                          double limit);

}  // namespace tagnav::estimators::tight
