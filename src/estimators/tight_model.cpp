#include "tagnav/estimators/tight_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::tight {

State propagate(const State& x, const ImuInput& u, double dt, StateMatrix* F) {
  const double w = u.yaw_rate_radps - x(kGyroBias);
  const double a = u.accel_x_mps2 - x(kAccelBias) - kGravity * std::sin(u.pitch_rad);
  // Midpoint speed and heading over the step: second order in dt, like the IMU itself.
  const double v_mid = x(kSpeed) + 0.5 * a * dt;
  const double yaw_mid = x(kYaw) + 0.5 * w * dt;
  const double c = std::cos(yaw_mid);
  const double s = std::sin(yaw_mid);
  State next = x;
  next(kPe) += v_mid * c * dt;
  next(kPn) += v_mid * s * dt;
  next(kSpeed) += a * dt;
  next(kYaw) = math::wrap_angle(x(kYaw) + w * dt);
  if (F != nullptr) {
    F->setIdentity();
    // ∂v_mid/∂v = 1, ∂v_mid/∂b_a = −dt/2; ∂ψ_mid/∂ψ = 1, ∂ψ_mid/∂b_g = −dt/2.
    (*F)(kPe, kSpeed) = c * dt;
    (*F)(kPe, kYaw) = -v_mid * s * dt;
    (*F)(kPe, kAccelBias) = -0.5 * dt * c * dt;
    (*F)(kPe, kGyroBias) = 0.5 * dt * v_mid * s * dt;
    (*F)(kPn, kSpeed) = s * dt;
    (*F)(kPn, kYaw) = v_mid * c * dt;
    (*F)(kPn, kAccelBias) = -0.5 * dt * s * dt;
    (*F)(kPn, kGyroBias) = -0.5 * dt * v_mid * c * dt;
    (*F)(kSpeed, kAccelBias) = -dt;
    (*F)(kYaw, kGyroBias) = -dt;
  }
  return next;
}

StateMatrix process_noise(const State& x, const ProcessNoise& noise, double dt) {
  StateMatrix Q = StateMatrix::Zero();
  if (!(dt > 0.0)) return Q;
  // Per-sample white noise σ at rate f has density σ²/f; over dt the increment of v (ψ) has
  // variance σ² dt / f. Speed and heading errors move the position through v and ψ.
  const double sample_s = 1.0 / noise.imu_rate_hz;
  const double q_v =
      noise.accel_sigma_mps2 * noise.accel_sigma_mps2 * sample_s + noise.q_speed_m2ps3;
  const double q_psi =
      noise.gyro_sigma_radps * noise.gyro_sigma_radps * sample_s + noise.q_yaw_rad2ps;
  const double c = std::cos(x(kYaw));
  const double s = std::sin(x(kYaw));
  const double v = x(kSpeed);
  // Continuous white noise on v̇ and ψ̇ integrated over dt (the constant-acceleration blocks):
  // Var(Δp_along) = q_v dt³/3, Cov(Δp_along, Δv) = q_v dt²/2, the same for the cross-track
  // direction with v² q_ψ.
  const double along = q_v * dt * dt * dt / 3.0;
  const double cross = v * v * q_psi * dt * dt * dt / 3.0;
  const double qp = noise.q_position_m2pm * std::abs(v) * dt;
  Q(kPe, kPe) = c * c * along + s * s * cross + qp;
  Q(kPn, kPn) = s * s * along + c * c * cross + qp;
  Q(kPe, kPn) = Q(kPn, kPe) = c * s * (along - cross);
  Q(kPe, kSpeed) = Q(kSpeed, kPe) = c * q_v * dt * dt / 2.0;
  Q(kPn, kSpeed) = Q(kSpeed, kPn) = s * q_v * dt * dt / 2.0;
  Q(kPe, kYaw) = Q(kYaw, kPe) = -s * v * q_psi * dt * dt / 2.0;
  Q(kPn, kYaw) = Q(kYaw, kPn) = c * v * q_psi * dt * dt / 2.0;
  Q(kSpeed, kSpeed) = q_v * dt;
  Q(kYaw, kYaw) = q_psi * dt;
  Q(kGyroBias, kGyroBias) = noise.gyro_bias_walk * noise.gyro_bias_walk * dt;
  Q(kAccelBias, kAccelBias) = noise.accel_bias_walk * noise.accel_bias_walk * dt;
  Q(kWheelScale, kWheelScale) = noise.wheel_scale_walk * noise.wheel_scale_walk * dt;
  Q(kCompassBias, kCompassBias) = noise.compass_bias_walk * noise.compass_bias_walk * dt;
  return Q;
}

void RssiLaw::evaluate(double distance_m, double r1_tag, double& h, double& dh_dd) const {
  const double d = std::max(distance_m, min_distance_m);
  if (table.empty()) {
    // h = r1 − 10 n log10 d  (T eq. 1 with exponent n, in the RSSI domain).
    const double k = 10.0 * exponent / std::numbers::ln10;
    h = r1_tag - k * std::log(d);
    dh_dd = -k / d;
    return;
  }
  const double u = (std::log10(d) - table_log10_d0) / table_step;
  const double last = static_cast<double>(table.size() - 1);
  const double clamped = std::clamp(u, 0.0, last - 1e-9);
  const auto i = static_cast<std::size_t>(clamped);
  const double f = clamped - static_cast<double>(i);
  const double slope = (table[i + 1] - table[i]) / table_step;  // per decade
  h = table[i] + f * (table[i + 1] - table[i]) + (r1_tag - r1);
  if (u > last) h += slope * (u - last) * table_step;  // linear beyond the table
  if (u < 0.0) h += slope * u * table_step;
  dh_dd = slope / (d * std::numbers::ln10);
}

double RssiLaw::implied_distance(double rssi, double r1_tag) const {
  if (table.empty()) return std::pow(10.0, (r1_tag - rssi) / (10.0 * exponent));
  // The table is non-increasing: the first entry at or below the reading.
  const double target = rssi - (r1_tag - r1);
  for (std::size_t i = 0; i + 1 < table.size(); ++i) {
    if (table[i + 1] <= target) {
      const double span = table[i] - table[i + 1];
      const double f = span > 0.0 ? std::clamp((table[i] - target) / span, 0.0, 1.0) : 0.0;
      return std::pow(10.0, table_log10_d0 + (static_cast<double>(i) + f) * table_step);
    }
  }
  return std::pow(10.0, table_log10_d0 + static_cast<double>(table.size() - 1) * table_step);
}

ScalarPrediction predict_rssi(const State& x, const RssiReading& reading, const RssiLaw& law) {
  const AntennaPosition antenna = antenna_position(x, reading);
  const Eigen::Vector3d delta = antenna.p_enu - reading.p_tag_enu;
  const double d = delta.norm();
  ScalarPrediction out;
  out.distance_m = std::max(d, law.min_distance_m);
  double dh_dd = 0.0;
  law.evaluate(d, reading.r1, out.value, dh_dd);
  if (d > law.min_distance_m) {
    // ∂h/∂p_antenna = h'(d) δ / d, times ∂p_antenna/∂ψ for the yaw.
    const double g = dh_dd / d;
    out.H(kPe) = g * delta.x();
    out.H(kPn) = g * delta.y();
    out.H(kYaw) = g * (delta.x() * antenna.d_dyaw.x() + delta.y() * antenna.d_dyaw.y());
  }
  return out;
}

ScalarPrediction predict_range(const State& x, const RssiReading& reading) {
  const AntennaPosition antenna = antenna_position(x, reading);
  const Eigen::Vector3d delta = antenna.p_enu - reading.p_tag_enu;
  ScalarPrediction out;
  out.value = delta.norm();
  out.distance_m = out.value;
  if (out.value > 1e-9) {
    // ∂d/∂p_antenna = δ / d, times ∂p_antenna/∂ψ for the yaw.
    out.H(kPe) = delta.x() / out.value;
    out.H(kPn) = delta.y() / out.value;
    out.H(kYaw) = (delta.x() * antenna.d_dyaw.x() + delta.y() * antenna.d_dyaw.y()) / out.value;
  }
  return out;
}

ScalarPrediction predict_wheel(const State& x) {
  ScalarPrediction out;
  out.value = (1.0 + x(kWheelScale)) * x(kSpeed);
  out.H(kSpeed) = 1.0 + x(kWheelScale);
  out.H(kWheelScale) = x(kSpeed);
  return out;
}

ScalarPrediction predict_compass(const State& x) {
  ScalarPrediction out;
  out.value = math::wrap_angle(x(kYaw) + x(kCompassBias));
  out.H(kYaw) = 1.0;
  out.H(kCompassBias) = 1.0;
  return out;
}

ScalarPrediction predict_speed(const State& x) {
  ScalarPrediction out;
  out.value = x(kSpeed);
  out.H(kSpeed) = 1.0;
  return out;
}

ScalarPrediction predict_gyro_bias(const State& x) {
  ScalarPrediction out;
  out.value = x(kGyroBias);
  out.H(kGyroBias) = 1.0;
  return out;
}

namespace {
constexpr double kMinTruncatedMass = 1e-9;
}  // namespace

std::optional<TruncationRow> truncation_row(double m, double variance, double limit) {
  if (!(variance > 0.0) || !std::isfinite(m) || !std::isfinite(variance)) return std::nullopt;
  const double s = std::sqrt(variance);
  // Mirrored so that the mean is on the upper side: the mass inside is then Φ(b) − Φ(a) with
  // Φ(a) the smaller term, without cancellation.
  const double sign = m < 0.0 ? -1.0 : 1.0;
  const double mean = sign * m;
  const double a = (-limit - mean) / s;
  const double b = (limit - mean) / s;
  if (b > kTruncationSigmas && a < -kTruncationSigmas) return std::nullopt;
  const auto pdf = [](double u) {
    return std::exp(-0.5 * u * u) / std::sqrt(2.0 * std::numbers::pi);
  };
  const auto cdf = [](double u) { return 0.5 * std::erfc(-u / std::numbers::sqrt2); };
  const double mass = cdf(b) - cdf(a);
  if (!(mass > kMinTruncatedMass)) return std::nullopt;
  const double ratio = (pdf(a) - pdf(b)) / mass;
  const double truncated_mean = mean + s * ratio;
  const double truncated_variance =
      variance * (1.0 + (a * pdf(a) - b * pdf(b)) / mass - ratio * ratio);
  if (!(truncated_variance > 0.0 && truncated_variance < variance)) return std::nullopt;
  const double r = variance * truncated_variance / (variance - truncated_variance);
  const double z = mean + (truncated_mean - mean) * (variance + r) / variance;
  return TruncationRow{sign * z, std::sqrt(r)};
}

}  // namespace tagnav::estimators::tight
