#pragma once
// Small models for the filter tests: a linear constant-velocity model (the filters must
// equal the Kalman filter on it) and a nonlinear unicycle with a range-and-heading sensor
// (angle handling, invariants). Plus a reference linear Kalman filter written out plainly.

#include <Eigen/Core>
#include <Eigen/Dense>
#include <cmath>

#include "tagnav/filter/types.hpp"

namespace tagnav::filter::testing {

// x = [p_x, p_y, v_x, v_y], u = acceleration [a_x, a_y]: x' = F x + G u, Q = G q G^T dt-scaled.
struct ConstantVelocity {
  static constexpr int kStateDim = 4;
  using State = Vector<4>;
  using Input = Eigen::Vector2d;
  double accel_sigma = 0.5;  // [m/s^2]

  static constexpr bool is_angle(int) { return false; }
  static Matrix<4> transition(double dt) {
    Matrix<4> F = Matrix<4>::Identity();
    F(0, 2) = dt;
    F(1, 3) = dt;
    return F;
  }
  static Eigen::Matrix<double, 4, 2> input_matrix(double dt) {
    Eigen::Matrix<double, 4, 2> G = Eigen::Matrix<double, 4, 2>::Zero();
    G(0, 0) = G(1, 1) = 0.5 * dt * dt;
    G(2, 0) = G(3, 1) = dt;
    return G;
  }
  State predict(const State& x, const Input& u, double dt) const {
    return transition(dt) * x + input_matrix(dt) * u;
  }
  Matrix<4> jacobian(const State&, const Input&, double dt) const { return transition(dt); }
  Matrix<4> noise(const State&, const Input&, double dt) const {
    const auto G = input_matrix(dt);
    return accel_sigma * accel_sigma * G * G.transpose() + 1e-6 * dt * Matrix<4>::Identity();
  }
};

// Linear measurement z = H x with noise R.
template <int N>
struct LinearMeasurement {
  MeasurementJacobian<N> H;
  Eigen::MatrixXd R;
  Eigen::Index size() const { return H.rows(); }
  bool is_angle(Eigen::Index) const { return false; }
  Eigen::VectorXd predict(const Vector<N>& x) const { return H * x; }
  Eigen::MatrixXd noise() const { return R; }
  MeasurementJacobian<N> jacobian(const Vector<N>&) const { return H; }
};

// x = [p_x, p_y, yaw], u = [speed, yaw rate]: unicycle, Euler step.
struct Unicycle {
  static constexpr int kStateDim = 3;
  using State = Vector<3>;
  using Input = Eigen::Vector2d;
  double speed_sigma = 0.2;      // [m/s]
  double yaw_rate_sigma = 0.05;  // [rad/s]

  static constexpr bool is_angle(int i) { return i == 2; }
  State predict(const State& x, const Input& u, double dt) const {
    return State(x(0) + u(0) * std::cos(x(2)) * dt, x(1) + u(0) * std::sin(x(2)) * dt,
                 x(2) + u(1) * dt);
  }
  Matrix<3> jacobian(const State& x, const Input& u, double dt) const {
    Matrix<3> F = Matrix<3>::Identity();
    F(0, 2) = -u(0) * std::sin(x(2)) * dt;
    F(1, 2) = u(0) * std::cos(x(2)) * dt;
    return F;
  }
  Matrix<3> noise(const State& x, const Input&, double dt) const {
    Eigen::Matrix<double, 3, 2> G;
    G << std::cos(x(2)) * dt, 0.0, std::sin(x(2)) * dt, 0.0, 0.0, dt;
    const Eigen::Vector2d variances(speed_sigma * speed_sigma, yaw_rate_sigma * yaw_rate_sigma);
    return G * variances.asDiagonal() * G.transpose() + 1e-9 * dt * Matrix<3>::Identity();
  }
};

// Range to a beacon plus a heading reading: z = [|p - b|, yaw].
struct RangeAndHeading {
  Eigen::Vector2d beacon = Eigen::Vector2d::Zero();
  double range_sigma = 0.5;
  double heading_sigma = 0.05;
  Eigen::Index size() const { return 2; }
  bool is_angle(Eigen::Index row) const { return row == 1; }
  Eigen::VectorXd predict(const Vector<3>& x) const {
    return Eigen::Vector2d((x.head<2>() - beacon).norm(), x(2));
  }
  Eigen::MatrixXd noise() const {
    return Eigen::Vector2d(range_sigma * range_sigma, heading_sigma * heading_sigma).asDiagonal();
  }
  MeasurementJacobian<3> jacobian(const Vector<3>& x) const {
    const Eigen::Vector2d d = x.head<2>() - beacon;
    MeasurementJacobian<3> H = MeasurementJacobian<3>::Zero(2, 3);
    H.block<1, 2>(0, 0) = d.transpose() / d.norm();
    H(1, 2) = 1.0;
    return H;
  }
};

// The linear Kalman filter, written out in its textbook form ([BarShalom01] eq. 5.2.3-x).
template <int N>
struct ReferenceKalman {
  Vector<N> x;
  Matrix<N> P;
  void predict(const Matrix<N>& F, const Vector<N>& bu, const Matrix<N>& Q) {
    x = F * x + bu;
    P = F * P * F.transpose() + Q;
  }
  void update(const Eigen::MatrixXd& H, const Eigen::MatrixXd& R, const Eigen::VectorXd& z) {
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    x = x + K * (z - H * x);
    P = (Matrix<N>::Identity() - K * H) * P;
  }
};

}  // namespace tagnav::filter::testing
