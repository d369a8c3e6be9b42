#pragma once
/// \file
/// Generic extended Kalman filter over a fixed-size state ([BarShalom01] §10.3; S eq. 11–15).
///
/// Time update: x = f(x, u, dt), P = F P F^T + Q (S eq. 11–12).
/// Measurement update (stacked rows, S eq. 13–15) in Joseph form
///   P = (I - K H) P (I - K H)^T + K R K^T,
/// which stays symmetric positive-semidefinite for any gain (S eq. 15's (I - K H) P does
/// not); it is evaluated as P - K H P - (K H P)^T + K S K^T, the same expression expanded
/// exactly, on the lower triangle and mirrored (exactly symmetric). K is computed by solving
/// with the Cholesky factor of S, never by inverting it. Angle components of the state and angle
/// rows of the measurement are wrapped. A failed factorisation or a non-finite result leaves the
/// filter unchanged and is reported in the result.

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
  /// copies per update, in UpdateResult::diagnostics); false: the NIS only when the gate
  /// is on, no diagnostics.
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
      if (noise_scale_ == 1.0) {
        P += Q;  // the same sum as 1.0 * Q, without the product
      } else {
        P += noise_scale_ * Q;
      }
    } else {
      const Covariance F = process_.jacobian(x_, u, dt);
      x = process_.predict(x_, u, dt);
      P.noalias() = F * P_ * F.transpose();
      P += noise_scale_ * process_.noise(x_, u, dt);
    }
    detail::symmetrise(P);
    if (!detail::all_finite(x, P)) return {PredictStatus::kNotFinite};
    detail::wrap_state_angles<Process>(x);
    x_ = x;
    P_ = P;
    return {PredictStatus::kOk};
  }

  /// Measurement update with measured values z (same row order as the model).
  template <DifferentiableMeasurementModel<kN> Measurement, typename DerivedZ>
  UpdateResult update(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    if constexpr (InPlaceDifferentiableMeasurementModel<Measurement, kN>) {
      if (model.size() == 1) {  // one row, whatever TAGNAV_FILTER_EXACT_ROWS says
        if constexpr (detail::kRowsFit<1, DerivedZ>) {
          return update_one_row(model, z);
        } else {
          return detail::result_with(UpdateStatus::kDimensionMismatch);
        }
      }
    }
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
  // The update of a single row (the wheel at every step of the Song filters), as the rank-1
  // algebra it is, on scalars and N-vectors only: with h^T the row of H, r = R and
  // ph = P h (= (h^T P)^T, P symmetric),
  //   s = h^T P h + r,  K = ph / s,  x + K y,  NIS = y² / s,
  //   simple form  P - K h^T P = P - K ph^T,
  //   Joseph form  (I - K h^T) P (I - K h^T)^T + K r K^T = P - K ph^T - ph K^T + s K K^T,
  // the last the Joseph product expanded exactly for any K (O(N²) work instead of two
  // N x N x N products). No factorisation, square root or substitution: one division. The
  // same results as update_impl<1, 1> up to round-off (which scales by 1 / sqrt(s) twice),
  // and equal to the full Joseph product (I - K H) P (I - K H)^T + K R K^T to round-off:
  // tests/unit/filter/ekf_rank_one_test.cpp.
  template <typename Measurement, typename DerivedZ>
  UpdateResult update_one_row(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    UpdateResult result;
    if (z.size() != 1) {
      result.status = UpdateStatus::kDimensionMismatch;
      return result;
    }
    Eigen::Matrix<double, 1, 1> z_hat;
    Eigen::Matrix<double, 1, kN, detail::kStorage<1, kN>> h;
    Eigen::Matrix<double, 1, 1> R;
    evaluate_into(model, z_hat, h, R);
    double y = z(0) - z_hat(0);  // S eq. (14); non-finite z or h(x) show here
    if (!std::isfinite(y)) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    if (model.is_angle(0)) y = detail::wrap(y);
    State ph;  // (h^T P)^T = P h
    detail::unrolled_all<0, kN>([&](auto ic) {
      constexpr int i = decltype(ic)::value;
      ph(i) = h.dot(P_.col(i));
      return true;
    });
    const double s = h.dot(ph) + R(0, 0);  // S eq. (13)
    if (options_.diagnostics) {
      UpdateDiagnostics& diagnostics = result.diagnostics.emplace();
      diagnostics.innovation.setConstant(1, y);
      diagnostics.innovation_covariance.setConstant(1, 1, s);
    }
    if (!(s > 0.0) || !std::isfinite(s)) {  // as a failed factorisation of S in update_impl
      result.status = detail::all_finite(h, R) ? UpdateStatus::kInnovationNotPositiveDefinite
                                               : UpdateStatus::kNotFinite;
      return result;
    }
    const double inv_s = 1.0 / s;
    if (options_.diagnostics || gate_.enabled()) result.nis = y * y * inv_s;
    if (detail::gated(gate_, 1, result)) return result;
    const State k = ph * inv_s;  // K = P h S^-1
    State x = x_ + k * y;        // S eq. (14)
    // Every entry, each grouped so that its value does not depend on the order of i and j
    // (a product of two factors commutes exactly): P is exactly symmetric without mirroring.
    // Unrolled at compile time (as Eigen column expressions GCC kept a call per column).
    Covariance P;
    if (options_.joseph_form) {  // S eq. (15) in Joseph form, rank 1 (see above)
      detail::unrolled_all<0, kN>([&](auto jc) {
        constexpr int j = decltype(jc)::value;
        return detail::unrolled_all<0, kN>([&](auto ic) {
          constexpr int i = decltype(ic)::value;
          P(i, j) = P_(i, j) - ((k(i) * ph(j) + ph(i) * k(j)) - s * (k(i) * k(j)));
          return true;
        });
      });
    } else {  // P - K ph^T = P - ph ph^T / s
      detail::unrolled_all<0, kN>([&](auto jc) {
        constexpr int j = decltype(jc)::value;
        return detail::unrolled_all<0, kN>([&](auto ic) {
          constexpr int i = decltype(ic)::value;
          P(i, j) = P_(i, j) - inv_s * (ph(i) * ph(j));
          return true;
        });
      });
    }
    commit(x, P, result);
    return result;
  }

  // One update of `Rows` rows (exact, or Eigen::Dynamic with capacity MaxRows), see
  // update_rows.hpp. The arithmetic is written for the small sizes it runs on, around the
  // Cholesky factor S = L L^T (a small unrolled factorisation, not Eigen's blocked LLT) and
  // W = L^-1 H P (m x N):
  //   K y = P H^T S^-1 y = W^T (L^-1 y),            NIS = |L^-1 y|^2,
  //   simple form  P - K H P = P - W^T W,
  //   Joseph form  (I - K H) P (I - K H)^T + K R K^T = P - K H P - (K H P)^T + K S K^T,
  // the last the Joseph product expanded exactly for any K (so a perturbed gain still has
  // only a second-order effect on P), with K^T = L^-T W. Both P updates are evaluated on the
  // lower triangle and mirrored: exactly symmetric without a separate symmetrisation, and
  // about half the products of the full N x N forms.
  template <int Rows, int MaxRows, typename Measurement, typename DerivedZ>
  UpdateResult update_impl(const Measurement& model, const Eigen::MatrixBase<DerivedZ>& z) {
    using Types = detail::UpdateTypes<kN, Rows, MaxRows>;
    using RowVector = typename Types::RowVector;
    using RowMatrix = typename Types::RowMatrix;
    using Jacobian = typename Types::template RowsBy<kN>;
    UpdateResult result;
    const Eigen::Index m = Rows == Eigen::Dynamic ? model.size() : Eigen::Index{Rows};
    if (m == 0) return result;  // kEmpty
    RowVector z_hat;
    Jacobian H;
    RowMatrix R;
    if constexpr (MaxRows != Eigen::Dynamic) {
      z_hat.resize(m);
      H.resize(m, kN);
      R.resize(m, m);
      evaluate_into(model, z_hat, H, R);
    } else {
      z_hat = model.predict(x_);
      H = model.jacobian(x_);
      R = model.noise();
    }
    if (z.size() != m || z_hat.size() != m || H.rows() != m || R.rows() != m || R.cols() != m) {
      result.status = UpdateStatus::kDimensionMismatch;
      return result;
    }
    // Non-finite z or h(x) shows in the innovation (inf − inf is NaN); non-finite H or R in S,
    // whose factorisation then fails (a NaN or inf entry reaches a pivot), and that failure is
    // reported as kNotFinite when they are the cause: one check of m values per update
    // instead of all of z, h, H, R.
    RowVector innovation = z - z_hat;  // S eq. (14)
    if (!detail::all_finite(innovation)) {
      result.status = UpdateStatus::kNotFinite;
      return result;
    }
    detail::wrap_measurement_angles(model, innovation);

    Jacobian W = H * P_;  // H P, then L^-1 H P
    // S eq. (13), bracket: S = H P H^T + R, symmetric (the lower triangle of H P H^T and
    // the symmetric part of R, as a symmetrisation of the full sum would give).
    RowMatrix S(m, m);
    for (Eigen::Index j = 0; j < m; ++j) {
      S(j, j) = W.row(j).dot(H.row(j)) + R(j, j);
      for (Eigen::Index i = j + 1; i < m; ++i) {
        S(i, j) = W.row(i).dot(H.row(j)) + 0.5 * (R(i, j) + R(j, i));
        S(j, i) = S(i, j);
      }
    }
    RowMatrix L = RowMatrix::Zero(m, m);
    RowVector inv_diag(m);
    const bool factored = detail::small_cholesky(S, L, inv_diag);
    if (options_.diagnostics) {
      UpdateDiagnostics& diagnostics = result.diagnostics.emplace();
      detail::copy_entries(diagnostics.innovation, innovation);
      detail::copy_entries(diagnostics.innovation_covariance, S);
    }
    if (!factored) {
      result.status = detail::all_finite(H, R) ? UpdateStatus::kInnovationNotPositiveDefinite
                                               : UpdateStatus::kNotFinite;
      return result;
    }
    RowVector w = innovation;
    detail::forward_substitute(L, inv_diag, w);  // L^-1 y
    if (options_.diagnostics || gate_.enabled()) result.nis = w.squaredNorm();
    if (detail::gated(gate_, m, result)) return result;
    const Jacobian HP = W;
    detail::forward_substitute(L, inv_diag, W);
    State x = x_;
    x.noalias() += W.transpose() * w;  // S eq. (14): x + K y
    Covariance P = P_;
    if (options_.joseph_form) {
      // S eq. (15) in Joseph form (see above): K^T = S^-1 H P, then S K^T for K S K^T.
      Jacobian Kt = W;
      detail::backward_substitute(L, inv_diag, Kt);
      const Jacobian SKt = S.lazyProduct(Kt);
      for (int j = 0; j < kN; ++j) {
        for (int i = j; i < kN; ++i) {
          double v = P(i, j);
          for (Eigen::Index r = 0; r < m; ++r) {
            v -= Kt(r, i) * HP(r, j) + Kt(r, j) * HP(r, i) - SKt(r, i) * Kt(r, j);
          }
          P(i, j) = v;
          P(j, i) = v;
        }
      }
    } else {
      for (int j = 0; j < kN; ++j) {  // P - W^T W
        for (int i = j; i < kN; ++i) {
          double v = P(i, j);
          for (Eigen::Index r = 0; r < m; ++r) v -= W(r, i) * W(r, j);
          P(i, j) = v;
          P(j, i) = v;
        }
      }
    }
    commit(x, P, result);
    return result;
  }

  // h(x), H and R of an in-place model into storage of its size (H zero-filled for the fused
  // call, which writes only the non-zero entries).
  template <typename Measurement, typename VecZ, typename MatH, typename MatR>
  void evaluate_into(const Measurement& model, VecZ& z_hat, MatH& H, MatR& R) const {
    if constexpr (FusedMeasurementModel<Measurement, kN>) {
      H.setZero();
      model.predict_jacobian_into(x_, z_hat, H);
    } else {
      model.predict_into(x_, z_hat);
      model.jacobian_into(x_, H);
    }
    model.noise_into(R);
  }

  // Applies an update's x and P (angles wrapped) when both are finite; the result's status.
  void commit(State& x, const Covariance& P, UpdateResult& result) {
    if (!detail::all_finite(x, P)) {
      result.status = UpdateStatus::kNotFinite;
      return;
    }
    detail::wrap_state_angles<Process>(x);
    x_ = x;
    P_ = P;
    result.status = UpdateStatus::kOk;
  }

  Process process_;
  State x_;
  Covariance P_;
  EkfOptions options_;
  ChiSquareGate gate_;
  double noise_scale_ = 1.0;
};

}  // namespace tagnav::filter
