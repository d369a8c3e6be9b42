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

/// Optional fast path of a differentiable process model for the EKF time update: f(x) and,
/// from one evaluation of the shared terms (e.g. one sincos), F P F^T and Q(dt), so that a
/// sparse F need not go through two dense N x N products:
/// ```
/// State propagate(const State& x, const Input& u, double dt, const Matrix<N>& P,
///                 Matrix<N>& FPFt, Matrix<N>& Q) const;  // returns f(x, u, dt)
/// ```
/// It must equal predict(), jacobian() and noise() up to round-off.
template <typename M>
concept FusedPropagationModel = DifferentiableProcessModel<M> &&
    requires(const M& model, const typename M::State& x, const typename M::Input& u, double dt,
             const Matrix<M::kStateDim>& P, Matrix<M::kStateDim>& FPFt, Matrix<M::kStateDim>& Q) {
  { model.propagate(x, u, dt, P, FPFt, Q) } -> std::convertible_to<typename M::State>;
};

/// Optional fast path of a process model for the UKF time update (S eq. 24): every sigma
/// point (the columns of `points`, overwritten with f of each) in one call, so that terms
/// shared between points (e.g. the sincos of the ± pairs' angles) are evaluated once:
/// ```
/// void predict_points(Eigen::Matrix<double, N, Count>& points, const Input& u, double dt) const;
/// ```
/// It must equal predict() column by column up to round-off.
template <typename M, int Count>
concept BatchPropagationModel = ProcessModel<M> &&
    requires(const M& model, Eigen::Matrix<double, M::kStateDim, Count>& points,
             const typename M::Input& u, double dt) {
  model.predict_points(points, u, dt);
};

/// Optional closed form of a process model's unscented time update (S eq. 24–26) for a model
/// that is affine in most of its state (e.g. positions and velocities driven by a rotated
/// input, only the heading entering non-linearly): the weighted mean and covariance of f over
/// the Merwe points x, x ± c L_i (L the lower Cholesky factor of P, c = √(n + λ); weights
/// W_0^m, W_0^c and w = W_i^m = W_i^c = 1 / (2 c²) for i ≥ 1, MerweSigmaPoints' set),
/// without Q:
/// ```
/// bool unscented_transform(const State& x, const Matrix<N>& P, const Matrix<N>& L, double c,
///                          double w0_mean, double w0_cov, double w, const Input& u,
///                          double dt, State& mean, Matrix<N>& cov) const;
/// ```
/// It must equal the sigma-point recursion (predict() or predict_points() on the points, the
/// filter's weighted and angle means, the weighted sum of outer products) up to round-off,
/// and return false (outputs unspecified) where it cannot; the filter then propagates the
/// points.
template <typename M>
concept UnscentedTransformModel = ProcessModel<M> &&
    requires(const M& model, const typename M::State& x, const Matrix<M::kStateDim>& P,
             const typename M::Input& u, double scalar, typename M::State& mean,
             Matrix<M::kStateDim>& cov) {
  {
    model.unscented_transform(x, P, P, scalar, scalar, scalar, scalar, u, scalar, mean, cov)
    } -> std::convertible_to<bool>;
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

/// Largest stacked measurement the filters keep on the stack (fixed-maximum-size Eigen
/// temporaries, no heap allocation per update); larger stacks use heap-sized temporaries.
inline constexpr int kMaxStackRows = 16;

/// Optional allocation-free interface of a measurement model: the values of predict() and
/// noise() written into storage the filter provides, already sized size() (x size() rows):
/// ```
/// void predict_into(const State& x, Eigen::Ref<Eigen::VectorXd> z) const;  // h(x)
/// void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const;                     // R
/// ```
template <typename M, int N>
concept InPlaceMeasurementModel = MeasurementModel<M, N> &&
    requires(const M& model, const Vector<N>& x, Eigen::Ref<Eigen::VectorXd> z,
             Eigen::Ref<Eigen::MatrixXd> R) {
  model.predict_into(x, z);
  model.noise_into(R);
};

/// InPlaceMeasurementModel with the Jacobian written in place as well (EKF):
/// `void jacobian_into(const State& x, Eigen::Ref<MeasurementJacobian<N>> H) const;`
template <typename M, int N>
concept InPlaceDifferentiableMeasurementModel = InPlaceMeasurementModel<M, N> &&
    DifferentiableMeasurementModel<M, N> &&
    requires(const M& model, const Vector<N>& x, Eigen::Ref<MeasurementJacobian<N>> H) {
  model.jacobian_into(x, H);
};

/// Optional fast path of an in-place differentiable measurement model for the EKF: h(x) and
/// H = dh/dx from one evaluation of the terms they share (e.g. one sincos for all rows):
/// `void predict_jacobian_into(const State& x, Eigen::Ref<Eigen::VectorXd> z,
///  Eigen::Ref<MeasurementJacobian<N>> H) const;` with H zero-filled on entry (the filter
/// clears it at its compile-time size; only non-zero entries need writing). It must equal
/// predict_into() and jacobian_into().
template <typename M, int N>
concept FusedMeasurementModel = InPlaceDifferentiableMeasurementModel<M, N> &&
    requires(const M& model, const Vector<N>& x, Eigen::Ref<Eigen::VectorXd> z,
             Eigen::Ref<MeasurementJacobian<N>> H) {
  model.predict_jacobian_into(x, z, H);
};

/// Optional fast path of an in-place measurement model for the UKF (S eq. 27): h of every
/// sigma point (the columns of `points`, MerweSigmaPoints' layout) into the columns of Z, so
/// that terms shared between points (e.g. the sincos of the ± pairs' angles) are evaluated
/// once: `template <class DerivedZ> void predict_points_into(const Points& points,
/// Eigen::MatrixBase<DerivedZ>& Z) const;`. It must equal predict_into() column by column up
/// to round-off.
template <typename M, typename Points, typename Z>
concept BatchMeasurementModel = requires(const M& model, const Points& points, Z& out) {
  model.predict_points_into(points, out);
};

}  // namespace tagnav::filter
