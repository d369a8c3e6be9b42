#pragma once
/// \file
/// Generic extended Kalman filter over a fixed-size state ([BarShalom01] §10.3; S eq. 11–15).
///
/// Time update: x = f(x, u, dt), P = F P F^T + Q (S eq. 11–12).
/// Measurement update (stacked rows, S eq. 13–15) in Joseph form
///   P = (I - K H) P (I - K H)^T + K R K^T,
/// which stays symmetric positive-semidefinite for any gain (S eq. 15's (I - K H) P does
/// not), followed by symmetrisation; it is evaluated as (I - K H) P + (K R - (I - K H) P H^T) K^T,
/// the same expression expanded, with N x m products only. K is computed by solving with the
/// Cholesky factor of S, never by inverting it. Angle components of the state and angle rows of the
/// measurement are wrapped. A failed factorisation or a non-finite result leaves the filter
/// unchanged and is reported in the result.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <utility>

#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/detail.hpp"
#include "tagnav/filter/gating.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/filter/update_rows.hpp"
#include "tagnav/math/covariance.hpp"

namespace tagnav::filter {

/// EKF options.
struct EkfOptions {
  /// Chi-square gate probability in (0, 1) for whole stacked updates; 0 = no gating.
  double gate_probability = 0.0;
  /// true: Joseph-form covariance update; false: P - K S K^T (cheaper, symmetrised).
  bool joseph_form = true;
  /// true: every update's UpdateResult carries the NIS, the innovation and S (two heap
  /// copies per update); false: the NIS only when the gate is on, innovation and S empty.
  bool diagnostics = false;
  /// Throws tagnav::Error naming the field when a value is out of range.
  void validate() const;
};

/// Extended Kalman filter for a process model `Process` (see concepts.hpp).
template <DifferentiableProcessModel Process>
class Ekf {
 public:
  static constexpr int kN = Process::kStateDim;
  using State = typename Process::State;
  using Covariance = Matrix<kN>;
  using Input = typename Process::Input;

  Ekf(Process process, const State& x0, const Covariance& P0, EkfOptions options = {})
      : process_(std::move(process)),
        x_(x0),
        P_(P0),
        options_(options),
        gate_(options.gate_probability) {
    detail::wrap_state_angles<Process>(x_);
    math::symmetrise(P_);
  }

  [[nodiscard]] const State& state() const noexcept { return x_; }
  [[nodiscard]] const Covariance& covariance() const noexcept { return P_; }
  [[nodiscard]] const Process& process_model() const noexcept { return process_; }
  [[nodiscard]] Process& process_model() noexcept { return process_; }
  [[nodiscard]] const EkfOptions& options() const noexcept { return options_; }

  /// Replaces state and covariance (e.g. re-initialisation).
  void reset(const State& x, const Covariance& P) {
    x_ = x;
    detail::wrap_state_angles<Process>(x_);
    P_ = math::symmetrised(P);
  }

  /// Multiplies the process noise Q by `scale` > 0 (federated information sharing, S eq. 34).
  void set_process_noise_scale(double scale) noexcept { noise_scale_ = scale; }
  [[nodiscard]] double process_noise_scale() const noexcept { return noise_scale_; }

  /// Time update over dt >= 0 seconds with input u. dt = 0 leaves the filter unchanged.
  PredictResult predict(const Input& u, double dt) {
    if (!(dt >= 0.0) || !std::isfinite(dt)) return {PredictStatus::kNegativeDt};
    if (dt == 0.0) return {PredictStatus::kOk};
    State x;
    Covariance P;
    if constexpr (FusedPropagationModel<Process>) {
      Covariance Q;
      x = process_.propagate(x_, u, dt, P_, P, Q);
      P += noise_scale_ * Q;
    } else {
      const Covariance F = process_.jacobian(x_, u, dt);
      x = process_.predict(x_, u, dt);
      P.noalias() = F * P_ * F.transpose();
      P += noise_scale_ * process_.noise(x_, u, dt);
    }
    detail::symmetrise(P);
    if (!x.allFinite() || !P.allFinite()) return {PredictStatus::kNotFinite};
    detail::wrap_state_angles<Process>(x);
    x_ = x;
    P_ = P;
    return {PredictStatus::kOk};
  }

  /// Measurement update with measured values z (same row order as the model).
  template <DifferentiableMeasurementModel<kN> Measurement, typename DerivedZ>
  UpdateResult update(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    return detail::with_row_capacity<InPlaceDifferentiableMeasurementModel<Measurement, kN>>(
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
  // update_rows.hpp. The arithmetic is written for the small sizes it runs on: a Cholesky of
  // S and two substitutions instead of Eigen's blocked LLT, and the Joseph form expanded so
  // that no N x N product with I - K H is formed (see the comment there).
  template <int Rows, int MaxRows, typename Measurement, typename DerivedZ>
  UpdateResult update_impl(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    using Types = detail::UpdateTypes<kN, Rows, MaxRows>;
    using RowVector = typename Types::RowVector;
    using RowMatrix = typename Types::RowMatrix;
    using Jacobian = typename Types::template RowsBy<kN>;
    using Gain = typename Types::Gain;
    UpdateResult result;
    const Eigen::Index m = model.size();
    if (m == 0) return result;  // kEmpty
    RowVector z_hat;
    Jacobian H;
    RowMatrix R;
    if constexpr (MaxRows != Eigen::Dynamic) {
      z_hat.resize(m);
      H.resize(m, kN);
      R.resize(m, m);
      model.predict_into(x_, z_hat);
      model.jacobian_into(x_, H);
      model.noise_into(R);
    } else {
      z_hat = model.predict(x_);
      H = model.jacobian(x_);
      R = model.noise();
    }
    if (z.size() != m || z_hat.size() != m || H.rows() != m || R.rows() != m || R.cols() != m) {
      result.status = UpdateStatus::kDimensionMismatch;
      return result;
    }
    if (!z.allFinite() || !z_hat.allFinite() || !H.allFinite() || !R.allFinite()) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    RowVector innovation = z - z_hat;  // S eq. (14)
    detail::wrap_measurement_angles(model, innovation);

    const Jacobian HP = H * P_;
    RowMatrix S = HP * H.transpose() + R;  // S eq. (13), bracket
    detail::symmetrise(S);
    RowMatrix L(m, m);
    const bool factored = detail::small_cholesky(S, L);
    const bool want_nis = options_.diagnostics || gate_.enabled();
    if (factored && want_nis) result.nis = detail::small_mahalanobis_squared(L, innovation);
    if (options_.diagnostics) {
      result.innovation = innovation;
      result.innovation_covariance = S;
    }
    if (!factored) {
      result.status = UpdateStatus::kInnovationNotPositiveDefinite;
      return result;
    }
    if (detail::gated(gate_, m, result)) return result;
    // K^T = S^-1 H P (S eq. 13, K = P H^T S^-1 with P, S symmetric), by the two triangular
    // solves with the factor of S.
    Jacobian Kt = HP;
    detail::forward_substitute(L, Kt);
    detail::backward_substitute(L, Kt);
    const Gain K = Kt.transpose();
    State x = x_ + K * innovation;  // S eq. (14)
    Covariance P = P_;
    P.noalias() -= K * HP;  // (I - K H) P = P - K S K^T: the simple form
    if (options_.joseph_form) {
      // Joseph form of S eq. (15), (I - K H) P (I - K H)^T + K R K^T, expanded exactly (for
      // any K) around A P = (I - K H) P, already in P:
      //   A P A^T + K R K^T = A P - (A P) H^T K^T + K R K^T = A P + (K R - (A P) H^T) K^T,
      // N x m products only. With the optimal K the bracket vanishes (the simple form); for
      // a perturbed K its first-order effect on P cancels, which is why Joseph is kept.
      Gain B = K * R;
      B.noalias() -= P * H.transpose();
      P.noalias() += B * K.transpose();
    }
    detail::symmetrise(P);
    if (!x.allFinite() || !P.allFinite()) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    detail::wrap_state_angles<Process>(x);
    x_ = x;
    P_ = P;
    result.status = UpdateStatus::kOk;
    return result;
  }

  Process process_;
  State x_;
  Covariance P_;
  EkfOptions options_;
  ChiSquareGate gate_;
  double noise_scale_ = 1.0;
};

}  // namespace tagnav::filter
