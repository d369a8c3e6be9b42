#include "vehicle_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tagnav/core/error.hpp"

namespace tagnav::bound::detail {

TruthTrack::TruthTrack(const std::vector<io::GroundTruthRecord>& records) {
  TAGNAV_CHECK(!records.empty(), "empty ground truth");
  t_.reserve(records.size());
  double previous = records.front().yaw;
  double unwrapped = previous;
  for (const auto& r : records) {
    // Unwrap so that interpolation across +-pi is continuous.
    double step = r.yaw - previous;
    step -= 2.0 * std::numbers::pi * std::round(step / (2.0 * std::numbers::pi));
    unwrapped += step;
    previous = r.yaw;
    t_.push_back(r.t);
    position_.push_back(r.position);
    yaw_.push_back(unwrapped);
    speed_.push_back(r.speed);
  }
}

TruthSample TruthTrack::at(double t) const {
  if (t_.size() == 1 || t <= t_.front()) return {position_.front(), yaw_.front(), speed_.front()};
  if (t >= t_.back()) return {position_.back(), yaw_.back(), speed_.back()};
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const auto i = static_cast<std::size_t>(it - t_.begin()) - 1;
  const double span = t_[i + 1] - t_[i];
  const double w = span > 0.0 ? (t - t_[i]) / span : 0.0;
  return {(1.0 - w) * position_[i] + w * position_[i + 1], (1.0 - w) * yaw_[i] + w * yaw_[i + 1],
          (1.0 - w) * speed_[i] + w * speed_[i + 1]};
}

Matrix continuous_jacobian(const TruthSample& truth, const MotionNoise& noise) {
  const double c = std::cos(truth.yaw), s = std::sin(truth.yaw), v = truth.speed;
  Matrix A = Matrix::Zero();
  A(kPe, kSpeed) = c;
  A(kPe, kYaw) = -v * s;
  A(kPn, kSpeed) = s;
  A(kPn, kYaw) = v * c;
  if (noise.gyro_bias) A(kYaw, kGyroBias) = -1.0;
  if (noise.accel_bias) A(kSpeed, kAccelBias) = -1.0;
  if (noise.disturbance_sigma_rad > 0.0) {
    A(kCompassDisturbance, kCompassDisturbance) = -std::abs(v) / noise.disturbance_length_m;
  }
  if (noise.gnss_error_sigma_m > 0.0) {
    A(kGnssErrorEast, kGnssErrorEast) = A(kGnssErrorNorth, kGnssErrorNorth) =
        -1.0 / noise.gnss_correlation_time_s;
  }
  return A;
}

void transition(const TruthSample& truth, const MotionNoise& noise, double dt, Matrix& F,
                Matrix& Q) {
  // Continuous model along the truth (docs/bound.md): p' = v (cos ψ, sin ψ),
  // v' = a_imu - b_a - n_a, ψ' = ω_imu - b_g - n_g, biases random walks, wheel scale and
  // compass bias constant, compass disturbance d' = -(v/L) d + sqrt(2 v / L) σ_d w
  // (Gudmundson-type AR(1) in travelled distance, as the simulator's compass), GNSS errors
  // first-order Gauss–Markov in time when the receiver's are.
  const double c = std::cos(truth.yaw), s = std::sin(truth.yaw), v = truth.speed;
  Matrix A = Matrix::Zero();
  A(kPe, kSpeed) = c;
  A(kPe, kYaw) = -v * s;
  A(kPn, kSpeed) = s;
  A(kPn, kYaw) = v * c;
  Vector qc = Vector::Zero();
  qc(kSpeed) = noise.speed_psd;
  qc(kYaw) = noise.yaw_psd;
  if (noise.gyro_bias) {
    A(kYaw, kGyroBias) = -1.0;
    qc(kGyroBias) = noise.gyro_bias_psd;
  }
  if (noise.accel_bias) {
    A(kSpeed, kAccelBias) = -1.0;
    qc(kAccelBias) = noise.accel_bias_psd;
  }
  if (noise.disturbance_sigma_rad > 0.0) {
    const double rate = std::abs(v) / noise.disturbance_length_m;
    A(kCompassDisturbance, kCompassDisturbance) = -rate;
    qc(kCompassDisturbance) =
        2.0 * rate * noise.disturbance_sigma_rad * noise.disturbance_sigma_rad;
  }
  if (noise.gnss_error_sigma_m > 0.0) {
    // The simulator's receiver error (sim/gnss.cpp): e' = -e / τ + sqrt(2 / τ) σ w per axis.
    const double rate = 1.0 / noise.gnss_correlation_time_s;
    const double q = 2.0 * rate * noise.gnss_error_sigma_m * noise.gnss_error_sigma_m;
    A(kGnssErrorEast, kGnssErrorEast) = A(kGnssErrorNorth, kGnssErrorNorth) = -rate;
    qc(kGnssErrorEast) = qc(kGnssErrorNorth) = q;
  }
  // F = exp(A dt) and Q = ∫ exp(A τ) Qc exp(A τ)^T dτ to second / third order in dt.
  const Matrix Adt = A * dt;
  F = Matrix::Identity() + Adt + 0.5 * Adt.lazyProduct(Adt);
  const Matrix AQ = A * qc.asDiagonal();
  Q = Matrix(qc.asDiagonal()) * dt + 0.5 * (AQ + AQ.transpose()) * dt * dt +
      AQ.lazyProduct(A.transpose()) * (dt * dt * dt / 3.0);
  Q = (0.5 * (Q + Q.transpose())).eval();
}

}  // namespace tagnav::bound::detail
