#pragma once
/// \file
/// Generic unscented Kalman filter with additive noise over a fixed-size state (S §5.3,
/// eq. 18–33; [vanDerMerwe04]).
///
/// Predict: sigma points from (x, P), propagated through f (S eq. 24), weighted mean (eq. 25)
/// and covariance + Q (eq. 26). Update: *fresh* sigma points drawn from the predicted (x, P)
/// (so the update sees the full predicted covariance including Q), Z_i = h(χ_i) (eq. 27),
/// z̄ (eq. 28), P_ZZ (eq. 29), P_XZ = Σ W_i^c (χ_i − x̄)(Z_i − z̄)^T (eq. 30 as corrected —
/// the paper prints the product of two state sums), K = P_XZ P_ZZ^-1 by a Cholesky solve
/// (eq. 31), x = x̄ + K (z − z̄) (eq. 32), P = P⁻ − K P_ZZ K^T (eq. 33 as corrected — the
/// paper prints +), symmetrised.
///
/// Angles: the mean of angle components (state or measurement rows) is the weighted
/// circular mean atan2(Σ W sin, Σ W cos); deviations from the mean and the innovation are
/// wrapped to (−π, π]. For the symmetric point sets of a linear map the circular mean equals
/// the arithmetic one, so the filter stays exact in the linear-Gaussian case.
///
/// Failures (no Cholesky factor, non-finite values, a non-SPD result) leave the filter
/// unchanged and are reported in the result.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <utility>

#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/detail.hpp"
#include "tagnav/filter/gating.hpp"
#include "tagnav/filter/sigma_points.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/math/covariance.hpp"

namespace tagnav::filter {

/// UKF options.
struct UkfOptions {
  MerweParameters sigma;          ///< α, β, κ (defaults 1, 2, 0; see sigma_points.hpp)
  double gate_probability = 0.0;  ///< chi-square gate probability in (0, 1); 0 = off
  /// Throws tagnav::Error naming the field when out of range.
  void validate(int state_dim) const;
};

namespace detail {

/// Weighted circular mean atan2(Σ w sin θ, Σ w cos θ) of one row of angles; falls back to the
/// first point plus the weighted mean of wrapped deviations when the resultant vanishes.
template <typename DerivedRow, typename DerivedW>
[[nodiscard]] double circular_mean(const Eigen::MatrixBase<DerivedRow>& angles,
                                   const Eigen::MatrixBase<DerivedW>& weights) {
  double s = 0.0;
  double c = 0.0;
  for (Eigen::Index i = 0; i < angles.size(); ++i) {
    s += weights(i) * std::sin(angles(i));
    c += weights(i) * std::cos(angles(i));
  }
  constexpr double kMinResultant = 1e-12;  // below this atan2 is meaningless
  if (std::hypot(s, c) > kMinResultant) return std::atan2(s, c);
  double offset = 0.0;
  for (Eigen::Index i = 0; i < angles.size(); ++i) {
    offset += weights(i) * math::angle_difference(angles(i), angles(0));
  }
  return math::wrap_angle(angles(0) + offset);
}

}  // namespace detail

/// Unscented Kalman filter for a process model `Process` (see concepts.hpp).
template <ProcessModel Process>
class Ukf {
 public:
  static constexpr int kN = Process::kStateDim;
  using State = typename Process::State;
  using Covariance = Matrix<kN>;
  using Input = typename Process::Input;
  using SigmaPoints = MerweSigmaPoints<kN>;
  static constexpr int kPoints = SigmaPoints::kCount;

  Ukf(Process process, const State& x0, const Covariance& P0, UkfOptions options = {})
      : process_(std::move(process)),
        x_(x0),
        P_(P0),
        options_(options),
        sigma_(options.sigma),
        gate_(options.gate_probability) {
    detail::wrap_state_angles<Process>(x_);
    math::symmetrise(P_);
  }

  [[nodiscard]] const State& state() const noexcept { return x_; }
  [[nodiscard]] const Covariance& covariance() const noexcept { return P_; }
  [[nodiscard]] const Process& process_model() const noexcept { return process_; }
  [[nodiscard]] Process& process_model() noexcept { return process_; }
  [[nodiscard]] const SigmaPoints& sigma_points() const noexcept { return sigma_; }
  [[nodiscard]] const UkfOptions& options() const noexcept { return options_; }

  /// Replaces state and covariance (re-initialisation, federated reset S eq. 34).
  void reset(const State& x, const Covariance& P) {
    x_ = x;
    detail::wrap_state_angles<Process>(x_);
    P_ = math::symmetrised(P);
  }

  /// Multiplies the process noise Q by `scale` > 0 (federated information sharing, S eq. 34).
  void set_process_noise_scale(double scale) noexcept { noise_scale_ = scale; }
  [[nodiscard]] double process_noise_scale() const noexcept { return noise_scale_; }

  /// Time update over dt >= 0 seconds with input u (S eq. 24–26). dt = 0: no change.
  PredictResult predict(const Input& u, double dt) {
    if (!(dt >= 0.0) || !std::isfinite(dt)) return {PredictStatus::kNegativeDt};
    if (dt == 0.0) return {PredictStatus::kOk};
    typename SigmaPoints::Points points;
    if (!sigma_.generate(x_, P_, points)) return {PredictStatus::kCholeskyFailed};
    for (int i = 0; i < kPoints; ++i) points.col(i) = process_.predict(points.col(i), u, dt);
    const State x = state_mean(points);
    Covariance P = noise_scale_ * process_.noise(x_, u, dt);
    const auto& wc = sigma_.covariance_weights();
    for (int i = 0; i < kPoints; ++i) {
      const State d = detail::state_difference<Process>(points.col(i), x);
      P.noalias() += wc(i) * d * d.transpose();  // S eq. (26)
    }
    math::symmetrise(P);
    if (!x.allFinite() || !P.allFinite()) return {PredictStatus::kNotFinite};
    // With W_0^c >= 0 every term is PSD; only a negative W_0^c can break definiteness.
    if (wc(0) < 0.0 && Eigen::LLT<Covariance>(P).info() != Eigen::Success) {
      return {PredictStatus::kNotPositiveDefinite};
    }
    x_ = x;
    P_ = P;
    return {PredictStatus::kOk};
  }

  /// Measurement update with measured values z (S eq. 27–33).
  template <MeasurementModel<kN> Measurement>
  UpdateResult update(const Measurement& model, const Eigen::VectorXd& z) {
    UpdateResult result;
    const Eigen::Index m = model.size();
    if (m == 0) return result;  // kEmpty
    typename SigmaPoints::Points points;
    if (!sigma_.generate(x_, P_, points)) {  // fresh points from the predicted state
      result.status = UpdateStatus::kCholeskyFailed;
      return result;
    }
    const Eigen::MatrixXd R = model.noise();
    if (z.size() != m || R.rows() != m || R.cols() != m) {
      result.status = UpdateStatus::kDimensionMismatch;
      return result;
    }
    Eigen::Matrix<double, Eigen::Dynamic, kPoints> Z(m, kPoints);
    for (int i = 0; i < kPoints; ++i) {
      const Eigen::VectorXd zi = model.predict(points.col(i));  // S eq. (27)
      if (zi.size() != m) {
        result.status = UpdateStatus::kDimensionMismatch;
        return result;
      }
      Z.col(i) = zi;
    }
    if (!z.allFinite() || !R.allFinite() || !Z.allFinite()) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    const auto& wm = sigma_.mean_weights();
    const auto& wc = sigma_.covariance_weights();
    Eigen::VectorXd z_mean = Z * wm;  // S eq. (28)
    for (Eigen::Index row = 0; row < m; ++row) {
      if (model.is_angle(row)) z_mean(row) = detail::circular_mean(Z.row(row), wm);
    }
    // Deviations from the means, angle rows wrapped.
    for (int i = 0; i < kPoints; ++i) {
      Eigen::VectorXd dz = Z.col(i) - z_mean;
      detail::wrap_measurement_angles(model, dz);
      Z.col(i) = dz;
    }
    typename SigmaPoints::Points dX;
    for (int i = 0; i < kPoints; ++i) {
      dX.col(i) = detail::state_difference<Process>(points.col(i), x_);
    }
    // x_ is the mean of the fresh points exactly (χ_0 = x̄, symmetric pairs).
    result.innovation_covariance = Z * wc.asDiagonal() * Z.transpose() + R;  // S eq. (29)
    math::symmetrise(result.innovation_covariance);
    const Eigen::Matrix<double, kN, Eigen::Dynamic> Pxz =
        dX * wc.asDiagonal() * Z.transpose();  // S eq. (30), corrected
    const Eigen::LLT<Eigen::MatrixXd> llt(result.innovation_covariance);
    if (llt.info() != Eigen::Success) {
      result.status = UpdateStatus::kInnovationNotPositiveDefinite;
      return result;
    }
    result.innovation = z - z_mean;
    detail::wrap_measurement_angles(model, result.innovation);
    result.nis = math::mahalanobis_squared(llt, result.innovation);
    if (gate_.enabled()) {
      result.gate_threshold = gate_.threshold(static_cast<int>(m));
      if (result.nis > result.gate_threshold) {
        result.status = UpdateStatus::kGated;
        return result;
      }
    }
    // K = P_XZ P_ZZ^-1 = (P_ZZ^-1 P_XZ^T)^T (S eq. 31), P_ZZ symmetric.
    const Eigen::Matrix<double, kN, Eigen::Dynamic> K = llt.solve(Pxz.transpose()).transpose();
    State x = x_ + K * result.innovation;                                  // S eq. (32)
    Covariance P = P_ - K * result.innovation_covariance * K.transpose();  // S eq. (33), corrected
    math::symmetrise(P);
    if (!x.allFinite() || !P.allFinite()) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    if (Eigen::LLT<Covariance>(P).info() != Eigen::Success) {
      result.status = UpdateStatus::kCovarianceNotPositiveDefinite;
      return result;
    }
    detail::wrap_state_angles<Process>(x);
    x_ = x;
    P_ = P;
    result.status = UpdateStatus::kOk;
    return result;
  }

 private:
  // Weighted mean of propagated points; circular mean for angle components (S eq. 25).
  [[nodiscard]] State state_mean(const typename SigmaPoints::Points& points) const {
    const auto& wm = sigma_.mean_weights();
    State x = points * wm;
    for (int i = 0; i < kN; ++i) {
      if (Process::is_angle(i)) x(i) = detail::circular_mean(points.row(i), wm);
    }
    return x;
  }

  Process process_;
  State x_;
  Covariance P_;
  UkfOptions options_;
  SigmaPoints sigma_;
  ChiSquareGate gate_;
  double noise_scale_ = 1.0;
};

}  // namespace tagnav::filter
