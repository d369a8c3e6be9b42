#pragma once
/// \file
/// What a model must provide to be plugged into the filters (C++20 concepts).
///
/// A process model has a fixed-size state and input:
/// ```
/// struct MyProcess {
///   static constexpr int kStateDim = 5;
///   using State = Eigen::Matrix<double, 5, 1>;
///   using Input = Eigen::Vector3d;                       // any copyable type
///   static constexpr bool is_angle(int i);               // component wrapped to (-pi, pi]?
///   State predict(const State& x, const Input& u, double dt) const;      // f(x, u, dt)
///   Matrix<5> noise(const State& x, const Input& u, double dt) const;     // Q(dt), Q(0) = 0
///   Matrix<5> jacobian(const State& x, const Input& u, double dt) const;  // F = df/dx (EKF)
/// };
/// ```
/// A measurement model describes one (possibly stacked) measurement of variable size m:
/// ```
/// struct MyMeasurement {
///   Eigen::Index size() const;                           // m >= 0
///   bool is_angle(Eigen::Index row) const;               // row is an angle (wrapped residual)
///   Eigen::VectorXd predict(const State& x) const;       // h(x), m rows
///   Eigen::MatrixXd noise() const;                       // R, m x m, SPD
///   MeasurementJacobian<N> jacobian(const State& x) const;  // H = dh/dx (EKF)
/// };
/// ```

#include <Eigen/Core>
#include <concepts>

#include "tagnav/filter/types.hpp"

namespace tagnav::filter {

/// A process model usable by the UKF (no Jacobian needed).
template <typename M>
concept ProcessModel = requires(const M& model, const typename M::State& x,
                                const typename M::Input& u, double dt, int index) {
  requires M::kStateDim >
  0;
  requires std::same_as<typename M::State, Vector<M::kStateDim>>;
  { M::is_angle(index) } -> std::convertible_to<bool>;
  { model.predict(x, u, dt) } -> std::convertible_to<typename M::State>;
  { model.noise(x, u, dt) } -> std::convertible_to<Matrix<M::kStateDim>>;
};

/// A process model with an analytic Jacobian F = df/dx (EKF).
template <typename M>
concept DifferentiableProcessModel = ProcessModel<M> &&
    requires(const M& model, const typename M::State& x, const typename M::Input& u, double dt) {
  { model.jacobian(x, u, dt) } -> std::convertible_to<Matrix<M::kStateDim>>;
};

/// A measurement model over an N-dimensional state (UKF).
template <typename M, int N>
concept MeasurementModel = requires(const M& model, const Vector<N>& x, Eigen::Index row) {
  { model.size() } -> std::convertible_to<Eigen::Index>;
  { model.is_angle(row) } -> std::convertible_to<bool>;
  { model.predict(x) } -> std::convertible_to<Eigen::VectorXd>;
  { model.noise() } -> std::convertible_to<Eigen::MatrixXd>;
};

/// A measurement model with an analytic Jacobian H = dh/dx (EKF).
template <typename M, int N>
concept DifferentiableMeasurementModel = MeasurementModel<M, N> &&
    requires(const M& model, const Vector<N>& x) {
  { model.jacobian(x) } -> std::convertible_to<MeasurementJacobian<N>>;
};

}  // namespace tagnav::filter
