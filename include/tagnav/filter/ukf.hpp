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
/// paper prints +; evaluated as P⁻ − W^T W with W = L^-1 P_XZ^T, P_ZZ = L L^T, the same
/// matrix, on its lower triangle and mirrored, so exactly symmetric).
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
#include "tagnav/filter/update_rows.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/math/covariance.hpp"

namespace tagnav::filter {

/// UKF options.
struct UkfOptions {
  MerweParameters sigma;          ///< α, β, κ (defaults 1, 2, 0; see sigma_points.hpp)
  double gate_probability = 0.0;  ///< chi-square gate probability in (0, 1); 0 = off
  /// true: every update's UpdateResult carries the NIS, the innovation and P_ZZ (two heap
  /// copies per update, in UpdateResult::diagnostics); false: the NIS only when the gate
  /// is on, no diagnostics.
  bool diagnostics = false;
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

/// Weighted mean of one row of sigma-point angles θ_0 … θ_2n (the layout of
/// MerweSigmaPoints: χ_0, then +L columns, then −L columns) with the circular-mean semantics
/// of circular_mean(), without trigonometry in the common case. When every pair is symmetric
/// about θ_0, d_{1+j} = −d_{1+n+j} with d_i = wrap(θ_i − θ_0) (up to kSymmetry: true for any
/// angle that the model moves by a constant, e.g. ψ + ωz T, and for an identity measurement
/// of it), the weighted sine sum Σ w_i sin d_i vanishes pairwise; and with the equal positive
/// W_i (i ≥ 1) of the Merwe set and Σ W = 1 the resultant Σ w_i cos d_i ≥ 1 − Σ_{i≥1} w_i
/// d_i²/2 is positive when Σ_{i≥1} w_i d_i² < 2. atan2 then returns θ_0 + Σ w_i d_i (which
/// is θ_0 up to round-off): that sum is used. Otherwise the full circular mean.
template <typename DerivedRow, typename DerivedW>
[[nodiscard]] double sigma_angle_mean(const Eigen::MatrixBase<DerivedRow>& angles,
                                      const Eigen::MatrixBase<DerivedW>& weights) {
  // Pairs equal to this (radians) are symmetric; an asymmetry e changes the circular mean by
  // O(e d²), far below 1e-9 rad for round-off-level e.
  constexpr double kSymmetry = 1e-12;
  const Eigen::Index n = (angles.size() - 1) / 2;
  const double theta0 = angles(0);
  double mean_offset = 0.0;
  double spread = 0.0;  // Σ_{i≥1} w_i d_i²
  for (Eigen::Index j = 0; j < n; ++j) {
    const double d_plus = wrap(angles(1 + j) - theta0);
    const double d_minus = wrap(angles(1 + n + j) - theta0);
    const double w_plus = weights(1 + j);
    const double w_minus = weights(1 + n + j);
    if (!(std::abs(d_plus + d_minus) <= kSymmetry) || w_plus != w_minus || !(w_plus > 0.0)) {
      return circular_mean(angles, weights);
    }
    mean_offset += w_plus * d_plus + w_minus * d_minus;
    spread += w_plus * d_plus * d_plus + w_minus * d_minus * d_minus;
  }
  if (!(spread < 2.0)) return circular_mean(angles, weights);
  return wrap(theta0 + mean_offset);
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
    factor_valid_ = false;
  }

  /// Multiplies the process noise Q by `scale` > 0 (federated information sharing, S eq. 34).
  void set_process_noise_scale(double scale) noexcept { noise_scale_ = scale; }
  [[nodiscard]] double process_noise_scale() const noexcept { return noise_scale_; }

  /// Time update over dt >= 0 seconds with input u (S eq. 24–26). dt = 0: no change.
  PredictResult predict(const Input& u, double dt) {
    if (!(dt >= 0.0) || !std::isfinite(dt)) return {PredictStatus::kNegativeDt};
    if (dt == 0.0) return {PredictStatus::kOk};
    State x;
    Covariance P = noise_scale_ * process_.noise(x_, u, dt);
    if (!closed_form_time_update(u, dt, x, P)) {
      typename SigmaPoints::Points points;
      if (!sigma_points_of_current(points)) return {PredictStatus::kCholeskyFailed};
      if constexpr (BatchPropagationModel<Process, kPoints>) {
        process_.predict_points(points, u, dt);
      } else {
        for (int i = 0; i < kPoints; ++i) points.col(i) = process_.predict(points.col(i), u, dt);
      }
      x = state_mean(points);
      add_weighted_outer_products(points, x, P);  // S eq. (26)
    }
    detail::symmetrise(P);  // Q from the model need not be exactly symmetric
    if (!detail::all_finite(x, P)) return {PredictStatus::kNotFinite};
    // With W_0^c >= 0 every term is PSD; only a negative W_0^c can break definiteness.
    Covariance L;
    const bool checked = sigma_.covariance_weights()(0) < 0.0;
    if (checked && !detail::cholesky_lower(P, L)) return {PredictStatus::kNotPositiveDefinite};
    x_ = x;
    P_ = P;
    factor_valid_ = checked;
    if (checked) L_ = L;
    return {PredictStatus::kOk};
  }

  /// Measurement update with measured values z (S eq. 27–33).
  template <MeasurementModel<kN> Measurement, typename DerivedZ>
  UpdateResult update(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    return detail::with_row_capacity<InPlaceMeasurementModel<Measurement, kN>>(
        model.size(), [&](auto rows, auto max_rows) {
          constexpr int kRows = decltype(rows)::value;
          if constexpr (detail::kRowsFit<kRows, DerivedZ>) {
            return update_impl<kRows, decltype(max_rows)::value>(model, z);
          } else {
            return detail::result_with(UpdateStatus::kDimensionMismatch);
          }
        });
  }

 private:
  // One update of `Rows` rows (exact, or Eigen::Dynamic with capacity MaxRows), see
  // update_rows.hpp: small fixed-size products, a Cholesky of P_ZZ and two substitutions.
  template <int Rows, int MaxRows, typename Measurement, typename DerivedZ>
  UpdateResult update_impl(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    using Types = detail::UpdateTypes<kN, Rows, MaxRows>;
    using RowVector = typename Types::RowVector;
    using RowMatrix = typename Types::RowMatrix;
    using RowPoints = typename Types::template RowsBy<kPoints>;
    using RowsByState = typename Types::template RowsBy<kN>;
    using Gain = typename Types::Gain;
    UpdateResult result;
    const Eigen::Index m = model.size();
    if (m == 0) return result;  // kEmpty
    typename SigmaPoints::Points points;
    if (!sigma_points_of_current(points)) {  // fresh points from the predicted state
      result.status = UpdateStatus::kCholeskyFailed;
      return result;
    }
    RowMatrix R;
    RowPoints Z(m, kPoints);
    if constexpr (MaxRows != Eigen::Dynamic) {
      R.resize(m, m);
      model.noise_into(R);
      if constexpr (BatchMeasurementModel<Measurement, typename SigmaPoints::Points, RowPoints>) {
        model.predict_points_into(points, Z);  // S eq. (27), all points in one call
      } else {
        for (int i = 0; i < kPoints; ++i) model.predict_into(points.col(i), Z.col(i));  // (27)
      }
    } else {
      R = model.noise();
      if (R.rows() == m && R.cols() == m) {
        for (int i = 0; i < kPoints; ++i) {
          const Eigen::VectorXd zi = model.predict(points.col(i));  // S eq. (27)
          if (zi.size() != m) {
            result.status = UpdateStatus::kDimensionMismatch;
            return result;
          }
          Z.col(i) = zi;
        }
      }
    }
    if (z.size() != m || R.rows() != m || R.cols() != m) {
      result.status = UpdateStatus::kDimensionMismatch;
      return result;
    }
    if (!detail::all_finite(z, R, Z)) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    const auto& wm = sigma_.mean_weights();
    const auto& wc = sigma_.covariance_weights();
    RowVector z_mean = Z * wm;  // S eq. (28)
    for (Eigen::Index row = 0; row < m; ++row) {
      if (model.is_angle(row)) z_mean(row) = detail::sigma_angle_mean(Z.row(row), wm);
    }
    // Deviations from the means, angle rows wrapped.
    Z.colwise() -= z_mean;
    for (Eigen::Index row = 0; row < m; ++row) {
      if (!model.is_angle(row)) continue;
      for (int i = 0; i < kPoints; ++i) Z(row, i) = detail::wrap(Z(row, i));
    }
    typename SigmaPoints::Points dX = points.colwise() - x_;
    detail::wrap_state_angle_rows<Process>(dX);
    // x_ is the mean of the fresh points exactly (χ_0 = x̄, symmetric pairs).
    const RowPoints Zw = Z * wc.asDiagonal();
    RowMatrix S = Zw * Z.transpose() + R;  // S eq. (29)
    detail::symmetrise(S);
    const Gain Pxz = dX * Zw.transpose();  // S eq. (30), corrected
    RowMatrix L = RowMatrix::Zero(m, m);
    RowVector inv_diag(m);
    const bool factored = detail::small_cholesky(S, L, inv_diag);
    if (!factored) {
      if (options_.diagnostics) {
        detail::copy_entries(result.diagnostics.emplace().innovation_covariance, S);
      }
      result.status = UpdateStatus::kInnovationNotPositiveDefinite;
      return result;
    }
    RowVector innovation = z - z_mean;
    detail::wrap_measurement_angles(model, innovation);
    if (options_.diagnostics) {
      UpdateDiagnostics& diagnostics = result.diagnostics.emplace();
      detail::copy_entries(diagnostics.innovation, innovation);
      detail::copy_entries(diagnostics.innovation_covariance, S);
    }
    RowVector w = innovation;
    detail::forward_substitute(L, inv_diag, w);  // L^-1 (z − z̄), P_ZZ = L L^T
    if (options_.diagnostics || gate_.enabled()) result.nis = w.squaredNorm();
    if (detail::gated(gate_, m, result)) return result;
    // With W = L^-1 P_XZ^T: K (z − z̄) = P_XZ P_ZZ^-1 (z − z̄) = W^T w (S eq. 31–32), and
    // K P_ZZ K^T = P_XZ P_ZZ^-1 P_XZ^T = W^T W (S eq. 33, corrected: P = P⁻ − K P_ZZ K^T),
    // evaluated on the lower triangle and mirrored (exactly symmetric).
    RowsByState W = Pxz.transpose();
    detail::forward_substitute(L, inv_diag, W);
    State x = x_;
    x.noalias() += W.transpose() * w;  // S eq. (32)
    Covariance P = P_;
    for (int j = 0; j < kN; ++j) {
      for (int i = j; i < kN; ++i) {
        double v = P(i, j);
        for (Eigen::Index r = 0; r < m; ++r) v -= W(r, i) * W(r, j);
        P(i, j) = v;
        P(j, i) = v;
      }
    }
    if (!detail::all_finite(x, P)) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    Covariance L_P;
    if (!detail::cholesky_lower(P, L_P)) {
      result.status = UpdateStatus::kCovarianceNotPositiveDefinite;
      return result;
    }
    detail::wrap_state_angles<Process>(x);
    x_ = x;
    P_ = P;
    L_ = L_P;  // the next predict draws its sigma points from this factor
    factor_valid_ = true;
    result.status = UpdateStatus::kOk;
    return result;
  }

  // S eq. (24)-(26) by the model's closed form of the unscented transform (concepts.hpp,
  // UnscentedTransformModel) on the points of (x_, P_): x = the mean, P += the covariance.
  // False (P unchanged) when the model has none or declines; the caller then propagates the
  // points. A failed factorisation of P_ also returns false: the caller reports it.
  bool closed_form_time_update(const Input& u, double dt, State& x, Covariance& P) const {
    if constexpr (UnscentedTransformModel<Process>) {
      Covariance L;
      if (factor_valid_) {
        L = L_;
      } else if (!detail::cholesky_lower(P_, L)) {
        return false;
      }
      Covariance cov;
      if (!process_.unscented_transform(x_, P_, L, sigma_.scale(), sigma_.mean_weights()(0),
                                        sigma_.covariance_weights()(0),
                                        sigma_.covariance_weights()(1), u, dt, x, cov)) {
        return false;
      }
      P += cov;
      return true;
    } else {
      static_cast<void>(u);
      static_cast<void>(dt);
      static_cast<void>(x);
      static_cast<void>(P);
      return false;
    }
  }

  // Sigma points of (x_, P_), from the cached factor of P_ when the last call computed one.
  [[nodiscard]] bool sigma_points_of_current(typename SigmaPoints::Points& points) const {
    if (factor_valid_) return sigma_.generate_from_factor(x_, L_, points);
    return sigma_.generate(x_, P_, points);
  }

  // Weighted mean of propagated points; circular mean for angle components (S eq. 25).
  [[nodiscard]] State state_mean(const typename SigmaPoints::Points& points) const {
    const auto& wm = sigma_.mean_weights();
    State x = points * wm;
    for (int i = 0; i < kN; ++i) {
      if (Process::is_angle(i)) x(i) = detail::sigma_angle_mean(points.row(i), wm);
    }
    return x;
  }

  // P += Σ_i W_i^c (χ_i − x)(χ_i − x)^T (S eq. 26), angle deviations wrapped. Only the lower
  // triangle is summed (15 dot products of length 2N + 1 for N = 5 instead of 2N + 1 rank-1
  // updates of the full matrix) and mirrored, so the sum is exactly symmetric. The deviations
  // are held transposed (one state component over all points per contiguous column), so each
  // dot product runs over contiguous memory in SIMD pairs; its summation order is Eigen's
  // vectorised reduction instead of i = 0 … 2N in turn (the same sum up to round-off).
  void add_weighted_outer_products(const typename SigmaPoints::Points& points, const State& x,
                                   Covariance& P) const {
    using Deviations = Eigen::Matrix<double, kPoints, kN>;  // column c: component c − x_c
    Deviations deviations;
    for (int c = 0; c < kN; ++c) {
      deviations.col(c) = points.row(c).transpose().array() - x(c);
      if (Process::is_angle(c)) {
        for (int i = 0; i < kPoints; ++i) deviations(i, c) = detail::wrap(deviations(i, c));
      }
    }
    const auto& wc = sigma_.covariance_weights();
    const Deviations weighted = wc.asDiagonal() * deviations;
    for (int j = 0; j < kN; ++j) {
      for (int i = j; i < kN; ++i) {
        const double sum = weighted.col(i).dot(deviations.col(j));
        P(i, j) += sum;
        if (i != j) P(j, i) += sum;
      }
    }
  }

  Process process_;
  State x_;
  Covariance P_;
  UkfOptions options_;
  SigmaPoints sigma_;
  ChiSquareGate gate_;
  double noise_scale_ = 1.0;
  Covariance L_ = Covariance::Zero();  ///< lower Cholesky factor of P_ when factor_valid_
  bool factor_valid_ = false;
};

}  // namespace tagnav::filter
