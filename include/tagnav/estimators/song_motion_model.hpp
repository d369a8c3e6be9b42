#pragma once
/// \file
/// The 5-state vehicle motion model of the Song methods (S eq. 16, last row corrected), used
/// by fusion-ekf, ukf, fukf and dr (docs/methods/fusion-ekf.md). Everything is inline: the
/// filters call it once per IMU sample (issue 17: out of line, its sincos was 13 % of the
/// reference step and could not be shared between f, F and Q).

#include <Eigen/Core>
#include <cmath>

#include "tagnav/filter/detail.hpp"
#include "tagnav/filter/types.hpp"

namespace tagnav::estimators::song {

/// State order [pe, pn, ve, vn, ψ]: the order of S §4.3's text and §5.3 (eq. 16 prints the
/// rows as [pe, ve, pn, vn, ψ]; the equations are the same, only the order differs).
enum StateIndex : int { kPe = 0, kPn, kVe, kVn, kYaw, kStateDim };

using State = filter::Vector<kStateDim>;
using StateMatrix = filter::Matrix<kStateDim>;

/// IMU input U = [ax, ay, ωz] (S eq. 16): body-frame longitudinal and lateral specific force
/// [m/s²] and yaw rate [rad/s].
using MotionInput = Eigen::Vector3d;

/// cos ψ, sin ψ of the two points of a sigma pair χ0 ± δ.
struct PairCosSin {
  double c_plus, s_plus, c_minus, s_minus;
};

/// cos, sin of a sigma pair's angles ψ+ = ψ0 + δ and ψ− = ψ0 − δ given c0 = cos ψ0,
/// s0 = sin ψ0: one sincos for ψ+, and ψ− from cos δ, sin δ by angle subtraction and addition
/// (exact up to round-off, ~1e-16). A pair that is not symmetric about ψ0 (to 1e-9 rad) gets
/// its own sincos. Shared by the UKF's time update (MotionModel::predict_points) and its
/// measurement prediction (FusionMeasurement::predict_points_into).
[[nodiscard]] inline PairCosSin pair_cos_sin(double psi0, double c0, double s0, double psi_plus,
                                             double psi_minus) {
  // A pair whose ψ is symmetric about χ0's to this [rad] takes the angle-addition path; the
  // ± of Merwe points (sigma_points.hpp) is exact up to one rounding of ψ0 ± δ (~1e-16 rad).
  constexpr double kPairSymmetryRad = 1e-9;
  PairCosSin cs{std::cos(psi_plus), std::sin(psi_plus), 0.0, 0.0};
  if (std::abs(psi_plus + psi_minus - 2.0 * psi0) <= kPairSymmetryRad) {
    // δ = ψ+ − ψ0: cos δ, sin δ by angle subtraction, then ψ− = ψ0 − δ by angle addition.
    const double cd = cs.c_plus * c0 + cs.s_plus * s0;
    const double sd = cs.s_plus * c0 - cs.c_plus * s0;
    cs.c_minus = c0 * cd + s0 * sd;
    cs.s_minus = s0 * cd - c0 * sd;
  } else {
    cs.c_minus = std::cos(psi_minus);
    cs.s_minus = std::sin(psi_minus);
  }
  return cs;
}

/// pair_cos_sin() without any sincos for a symmetric pair of small half-spread
/// δ = ψ+ − ψ0 (|δ| ≤ 0.5 rad, the sigma points of any heading σ below ~0.2 rad): cos δ, sin δ
/// from their Taylor polynomials, then cos, sin of ψ0 ± δ by angle addition from c0, s0 —
/// equal to the sincos values up to a few ulps. Wider or asymmetric pairs: pair_cos_sin().
/// Used by the time update (MotionModel::predict_points), where it replaces 5 of its 6 sincos.
[[nodiscard]] inline PairCosSin pair_cos_sin_small_delta(double psi0, double c0, double s0,
                                                         double psi_plus, double psi_minus) {
  constexpr double kPairSymmetryRad = 1e-9;  // as pair_cos_sin()
  // Up to this |δ| [rad] the first omitted Taylor terms, δ^15/15! (sin) and δ^16/16! (cos),
  // are below 2.4e-17 |δ| and 7e-19: under half an ulp of the results.
  constexpr double kMaxDeltaRad = 0.5;
  const double delta = psi_plus - psi0;
  if (!(std::abs(psi_plus + psi_minus - 2.0 * psi0) <= kPairSymmetryRad) ||
      !(std::abs(delta) <= kMaxDeltaRad)) {
    return pair_cos_sin(psi0, c0, s0, psi_plus, psi_minus);
  }
  const double d2 = delta * delta;  // Horner forms of the Taylor series
  const double sd =
      delta * (1.0 + d2 * (-1.0 / 6.0 +
                           d2 * (1.0 / 120.0 +
                                 d2 * (-1.0 / 5040.0 +
                                       d2 * (1.0 / 362880.0 + d2 * (-1.0 / 39916800.0 +
                                                                    d2 * (1.0 / 6227020800.0)))))));
  const double cd =
      1.0 +
      d2 * (-0.5 + d2 * (1.0 / 24.0 +
                         d2 * (-1.0 / 720.0 +
                               d2 * (1.0 / 40320.0 + d2 * (-1.0 / 3628800.0 +
                                                           d2 * (1.0 / 479001600.0 +
                                                                 d2 * (-1.0 / 87178291200.0)))))));
  return {c0 * cd - s0 * sd, s0 * cd + c0 * sd, c0 * cd + s0 * sd, s0 * cd - c0 * sd};
}

/// Process noise of the motion model.
struct MotionNoise {
  double accel_sigma_mps2 = 0.1;  ///< 1σ of each accelerometer sample (S §6: 0.1 m/s²)
  double gyro_sigma_radps = 0.2 * 3.14159265358979323846 / 180.0;  ///< S §6: 0.2 °/s
  double q_position_m2ps = 0.01;   ///< extra white-noise density on pe, pn [m²/s]
  double q_velocity_m2ps3 = 0.05;  ///< extra density on ve, vn (bias, slope, model error) [m²/s³]
  double q_yaw_rad2ps = 1e-5;      ///< extra density on ψ (gyro bias) [rad²/s]
  /// Throws tagnav::Error naming the field (process_noise.*).
  void validate() const;
};

/// The improved vehicle motion model, S eq. (16), with the last row corrected to ψ + ωz T
/// (the paper prints ψ + ωz, dropping T). With c = cos ψ, s = sin ψ:
///   a_e = ax c − ay s,  a_n = ax s + ay c,
///   pe' = pe + ve T + a_e T²/2,  pn' = pn + vn T + a_n T²/2,
///   ve' = ve + a_e T,  vn' = vn + a_n T,  ψ' = ψ + ωz T.
/// Q = G diag(σa², σa², σω²) G^T + diag(q_p, q_p, q_v, q_v, q_ψ) T, G = ∂f/∂U (the
/// accelerometer and gyro noise held over the step) plus model-error densities.
/// Without an accelerometer (odometry only) the input is [0, v ωz, ωz] (SongDriver::input_at):
/// the velocity turns with the heading (no slip) at constant speed between wheel updates.
struct MotionModel {
  static constexpr int kStateDim = song::kStateDim;
  using State = song::State;
  using Input = MotionInput;
  MotionNoise noise_options;

  static constexpr bool is_angle(int i) { return i == kYaw; }

  [[nodiscard]] State predict(const State& x, const Input& u, double dt) const {
    return predict_with(x, std::cos(x(kYaw)), std::sin(x(kYaw)), u, dt);
  }

  /// F = ∂f/∂x, analytic.
  [[nodiscard]] StateMatrix jacobian(const State& x, const Input& u, double dt) const {
    const double c = std::cos(x(kYaw));
    const double s = std::sin(x(kYaw));
    const double ae = u(0) * c - u(1) * s;
    const double an = u(0) * s + u(1) * c;  // ∂ae/∂ψ = −an, ∂an/∂ψ = ae
    StateMatrix F = StateMatrix::Identity();
    F(kPe, kVe) = dt;
    F(kPn, kVn) = dt;
    F(kPe, kYaw) = -0.5 * an * dt * dt;
    F(kPn, kYaw) = 0.5 * ae * dt * dt;
    F(kVe, kYaw) = -an * dt;
    F(kVn, kYaw) = ae * dt;
    return F;
  }

  /// G = ∂f/∂U (5 × 3), analytic.
  [[nodiscard]] Eigen::Matrix<double, 5, 3> input_jacobian(const State& x, double dt) const {
    const double c = std::cos(x(kYaw));
    const double s = std::sin(x(kYaw));
    Eigen::Matrix<double, 5, 3> G = Eigen::Matrix<double, 5, 3>::Zero();
    const double h = 0.5 * dt * dt;
    G(kPe, 0) = h * c;
    G(kPe, 1) = -h * s;
    G(kPn, 0) = h * s;
    G(kPn, 1) = h * c;
    G(kVe, 0) = dt * c;
    G(kVe, 1) = -dt * s;
    G(kVn, 0) = dt * s;
    G(kVn, 1) = dt * c;
    G(kYaw, 2) = dt;
    return G;
  }

  /// Q(dt); Q(0) = 0. G Σ G^T does not depend on ψ (the rotation cancels: the two
  /// accelerometer axes have the same σ), so Q is evaluated in closed form without trig.
  [[nodiscard]] StateMatrix noise(const State&, const Input&, double dt) const {
    // G diag(σa², σa², σω²) G^T with G = ∂f/∂U (input_jacobian): the ψ-rotation of the two
    // equal-σ accelerometer axes cancels (c² + s² = 1), leaving per axis the constant-
    // acceleration block σa² [h², h T; h T, T²], h = T²/2, and σω² T² on ψ.
    const double sa2 = noise_options.accel_sigma_mps2 * noise_options.accel_sigma_mps2;
    const double sg2 = noise_options.gyro_sigma_radps * noise_options.gyro_sigma_radps;
    const double h = 0.5 * dt * dt;
    StateMatrix Q = StateMatrix::Zero();
    Q(kPe, kPe) = Q(kPn, kPn) = sa2 * h * h + noise_options.q_position_m2ps * dt;
    Q(kPe, kVe) = Q(kVe, kPe) = Q(kPn, kVn) = Q(kVn, kPn) = sa2 * h * dt;
    Q(kVe, kVe) = Q(kVn, kVn) = sa2 * dt * dt + noise_options.q_velocity_m2ps3 * dt;
    Q(kYaw, kYaw) = sg2 * dt * dt + noise_options.q_yaw_rad2ps * dt;
    return Q;
  }

  /// The EKF time update in one pass (filter::FusedPropagationModel): returns f(x) and writes
  /// F P F^T (F applied through its sparsity: identity plus six entries) and Q, evaluating
  /// cos ψ, sin ψ once instead of once each in f, F and Q.
  [[nodiscard]] State propagate(const State& x, const Input& u, double dt, const StateMatrix& P,
                                StateMatrix& FPFt, StateMatrix& Q) const {
    const double c = std::cos(x(kYaw));
    const double s = std::sin(x(kYaw));
    const double ae = u(0) * c - u(1) * s;
    const double an = u(0) * s + u(1) * c;
    State next;  // as predict()
    next(kPe) = x(kPe) + x(kVe) * dt + 0.5 * ae * dt * dt;
    next(kPn) = x(kPn) + x(kVn) * dt + 0.5 * an * dt * dt;
    next(kVe) = x(kVe) + ae * dt;
    next(kVn) = x(kVn) + an * dt;
    next(kYaw) = filter::detail::wrap(x(kYaw) + u(2) * dt);
    // F = I + dt (e_pe e_ve^T + e_pn e_vn^T) + f e_ψ^T (jacobian()): rows then columns.
    const double f_pe = -0.5 * an * dt * dt;
    const double f_pn = 0.5 * ae * dt * dt;
    const double f_ve = -an * dt;
    const double f_vn = ae * dt;
    // F P column by column (the same sums as row by row, without strided row access).
    StateMatrix FP;
    for (int j = 0; j < kStateDim; ++j) {
      FP(kPe, j) = P(kPe, j) + dt * P(kVe, j) + f_pe * P(kYaw, j);
      FP(kPn, j) = P(kPn, j) + dt * P(kVn, j) + f_pn * P(kYaw, j);
      FP(kVe, j) = P(kVe, j) + f_ve * P(kYaw, j);
      FP(kVn, j) = P(kVn, j) + f_vn * P(kYaw, j);
      FP(kYaw, j) = P(kYaw, j);
    }
    FPFt.col(kPe) = FP.col(kPe) + dt * FP.col(kVe) + f_pe * FP.col(kYaw);
    FPFt.col(kPn) = FP.col(kPn) + dt * FP.col(kVn) + f_pn * FP.col(kYaw);
    FPFt.col(kVe) = FP.col(kVe) + f_ve * FP.col(kYaw);
    FPFt.col(kVn) = FP.col(kVn) + f_vn * FP.col(kYaw);
    FPFt.col(kYaw) = FP.col(kYaw);
    Q = noise(x, u, dt);
    return next;
  }

  /// The UKF time update of all 2n + 1 Merwe points at once (filter::BatchPropagationModel):
  /// for the pairs χ0 ± δ_i both points' cos ψ, sin ψ follow from χ0's by angle addition with
  /// cos δ_i, sin δ_i (pair_cos_sin_small_delta: polynomials for |δ_i| ≤ 0.5 rad, else one
  /// sincos per pair), so 1 sincos instead of 11. A pair that is not symmetric in ψ (to
  /// 1e-9 rad) is evaluated directly.
  void predict_points(Eigen::Matrix<double, kStateDim, 2 * kStateDim + 1>& points, const Input& u,
                      double dt) const {
    const double psi0 = points(kYaw, 0);
    const double c0 = std::cos(psi0);
    const double s0 = std::sin(psi0);
    for (int i = 0; i < kStateDim; ++i) {
      const int plus = 1 + i;
      const int minus = 1 + kStateDim + i;
      const PairCosSin cs =
          pair_cos_sin_small_delta(psi0, c0, s0, points(kYaw, plus), points(kYaw, minus));
      points.col(plus) = predict_with(points.col(plus), cs.c_plus, cs.s_plus, u, dt);
      points.col(minus) = predict_with(points.col(minus), cs.c_minus, cs.s_minus, u, dt);
    }
    points.col(0) = predict_with(points.col(0), c0, s0, u, dt);
  }

 private:
  [[nodiscard]] static State predict_with(const State& x, double c, double s, const Input& u,
                                          double dt) {
    const double ae = u(0) * c - u(1) * s;  // body -> ENU acceleration
    const double an = u(0) * s + u(1) * c;
    State next;
    next(kPe) = x(kPe) + x(kVe) * dt + 0.5 * ae * dt * dt;
    next(kPn) = x(kPn) + x(kVn) * dt + 0.5 * an * dt * dt;
    next(kVe) = x(kVe) + ae * dt;
    next(kVn) = x(kVn) + an * dt;
    next(kYaw) = filter::detail::wrap(x(kYaw) + u(2) * dt);  // ψ + ωz T (erratum: S prints ψ + ωz)
    return next;
  }
};

}  // namespace tagnav::estimators::song
