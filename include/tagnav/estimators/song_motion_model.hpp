#pragma once
/// \file
/// The 5-state vehicle motion model of the Song methods (S eq. 16, last row corrected), used
/// by fusion-ekf, ukf, fukf and dr (docs/methods/fusion-ekf.md). Everything is inline: the
/// filters call it once per IMU sample (issue 17: out of line, its sincos was 13 % of the
/// reference step and could not be shared between f, F and Q).

#include <Eigen/Core>
#include <cmath>

#include "tagnav/filter/cos_sin.hpp"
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

/// cos, sin of ψ0 + δ and ψ0 − δ from c0 = cos ψ0, s0 = sin ψ0 for a small δ (|δ| ≤ 0.5 rad):
/// cos δ, sin δ from their Taylor polynomials, then angle addition — equal to the sincos
/// values up to a few ulps (the first omitted terms, δ^15/15! and δ^16/16!, are below
/// 2.4e-17 |δ| and 7e-19 there: under half an ulp). pair_cos_sin_small_delta checks the range.
[[nodiscard]] TAGNAV_FILTER_INLINE PairCosSin pair_cos_sin_of_delta(double c0, double s0,
                                                                    double delta) {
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

/// Largest half-spread |δ| [rad] of a sigma pair whose cos, sin come from the polynomials of
/// pair_cos_sin_of_delta (the sigma points of any heading σ below ~0.2 rad).
inline constexpr double kMaxPolynomialDeltaRad = 0.5;

/// pair_cos_sin() without any sincos for a symmetric pair of small half-spread
/// δ = ψ+ − ψ0 (|δ| ≤ kMaxPolynomialDeltaRad): pair_cos_sin_of_delta. Wider or asymmetric
/// pairs: pair_cos_sin(). Used by the time update (MotionModel::predict_points), where it
/// replaces 5 of its 6 sincos.
[[nodiscard]] TAGNAV_FILTER_INLINE PairCosSin pair_cos_sin_small_delta(double psi0, double c0,
                                                                       double s0, double psi_plus,
                                                                       double psi_minus) {
  constexpr double kPairSymmetryRad = 1e-9;  // as pair_cos_sin()
  const double delta = psi_plus - psi0;
  if (!(std::abs(psi_plus + psi_minus - 2.0 * psi0) <= kPairSymmetryRad) ||
      !(std::abs(delta) <= kMaxPolynomialDeltaRad)) {
    return pair_cos_sin(psi0, c0, s0, psi_plus, psi_minus);
  }
  return pair_cos_sin_of_delta(c0, s0, delta);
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
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    return predict_with(x, cos_sin_yaw.c, cos_sin_yaw.s, u, dt);
  }

  /// F = ∂f/∂x, analytic.
  [[nodiscard]] StateMatrix jacobian(const State& x, const Input& u, double dt) const {
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    const double c = cos_sin_yaw.c;
    const double s = cos_sin_yaw.s;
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
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    const double c = cos_sin_yaw.c;
    const double s = cos_sin_yaw.s;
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
    const double qp = sa2 * h * h + noise_options.q_position_m2ps * dt;
    const double qpv = sa2 * h * dt;
    const double qv = sa2 * dt * dt + noise_options.q_velocity_m2ps3 * dt;
    const double qy = sg2 * dt * dt + noise_options.q_yaw_rad2ps * dt;
    // Every entry written (StateMatrix::Zero() and then the entries compiled to a `rep stos`,
    // 4 % of an EKF step). Order pe, pn, ve, vn, ψ.
    StateMatrix Q;
    Q << qp, 0.0, qpv, 0.0, 0.0,  //
        0.0, qp, 0.0, qpv, 0.0,   //
        qpv, 0.0, qv, 0.0, 0.0,   //
        0.0, qpv, 0.0, qv, 0.0,   //
        0.0, 0.0, 0.0, 0.0, qy;
    return Q;
  }

  /// The EKF time update in one pass (filter::FusedPropagationModel): returns f(x) and writes
  /// F P F^T (F applied through its sparsity: identity plus six entries) and Q, evaluating
  /// cos ψ, sin ψ once instead of once each in f, F and Q.
  [[nodiscard]] TAGNAV_FILTER_INLINE State propagate(const State& x, const Input& u, double dt,
                                                     const StateMatrix& P, StateMatrix& FPFt,
                                                     StateMatrix& Q) const {
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    const double c = cos_sin_yaw.c;
    const double s = cos_sin_yaw.s;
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
    // F applied to the 5 values v(0..4) of one column of P (F P) or one row of F P
    // ((F P) F^T), written into out(0..4): entry by entry (the same sums as the matrix
    // products; as Eigen column expressions GCC kept a call per column).
    const auto apply_f = [&](auto v, auto out) {
      out(kPe) = v(kPe) + dt * v(kVe) + f_pe * v(kYaw);
      out(kPn) = v(kPn) + dt * v(kVn) + f_pn * v(kYaw);
      out(kVe) = v(kVe) + f_ve * v(kYaw);
      out(kVn) = v(kVn) + f_vn * v(kYaw);
      out(kYaw) = v(kYaw);
    };
    StateMatrix FP;
    for (int j = 0; j < kStateDim; ++j) {  // F P column by column (no strided row access)
      apply_f([&](int k) { return P(k, j); }, [&](int k) -> double& { return FP(k, j); });
    }
    for (int i = 0; i < kStateDim; ++i) {  // (F P) F^T: F on each row of F P
      apply_f([&](int k) { return FP(i, k); }, [&](int k) -> double& { return FPFt(i, k); });
    }
    Q = noise(x, u, dt);
    return next;
  }

  /// The UKF time update in closed form (filter::UnscentedTransformModel), S eq. (24)-(26)
  /// without Q. f is affine but for the heading: f(χ) = A χ + M a(ψ_χ) + ωz T e_ψ with
  /// A = I + T (e_pe e_ve^T + e_pn e_vn^T), a(ψ) = [ax c − ay s, ax s + ay c] and
  /// M = [T²/2 I₂; T I₂; 0] (5 × 2). On the Merwe points χ_0 = x, χ_±j = x ± c L_j
  /// (deviations Δ_i with Σ W_i^m Δ_i = 0 and Σ W_i^c Δ_i Δ_i^T = P, since w c² = 1/2):
  ///   mean = A x + M ā,  ā = Σ W_i^m a_i,                                  (S eq. 25)
  ///   cov  = A P A^T + A C M^T + (A C M^T)^T + M D M^T,                    (S eq. 26)
  ///   C = Σ W_i^c Δ_i (a_i − ā)^T = w c Σ_j L_j (a_+j − a_−j)^T,  D = Σ W_i^c (a_i − ā)(a_i −
  ///   ā)^T:
  /// the weighted sums over the propagated points, expanded (equal up to round-off), with
  /// only a(ψ_i) evaluated per point (cos, sin of ψ_0 ± δ_j, δ_j = c L_ψj, from χ_0's by
  /// pair_cos_sin_of_delta: 1 sincos). The heading's mean is ψ + ωz T (every point's heading
  /// moves by that constant; the filter's sigma_angle_mean gives the same up to round-off).
  /// False when a |δ_j| exceeds kMaxPolynomialDeltaRad or Σ w δ² is not below 1 (where the
  /// filter's circular mean is no longer that arithmetic mean): the filter then propagates
  /// the points.
  [[nodiscard]] bool unscented_transform(const State& x, const StateMatrix& P, const StateMatrix& L,
                                         double c, double w0_mean, double w0_cov, double w,
                                         const Input& u, double dt, State& mean,
                                         StateMatrix& cov) const {
    // Scalar code throughout: as small Eigen products (outer products, 5 × 2 × 5) GCC kept
    // them as out-of-line calls, more than the arithmetic itself.
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    const double c0 = cos_sin_yaw.c;
    const double s0 = cos_sin_yaw.s;
    const double a0e = u(0) * c0 - u(1) * s0;  // a(ψ) at χ0, as predict_with
    const double a0n = u(0) * s0 + u(1) * c0;
    double ape[kStateDim], apn[kStateDim], ame[kStateDim], amn[kStateDim];  // a(ψ0 ± δ_j)
    double spread = 0.0;                                                    // Σ_j δ_j²
    double sum_e = 0.0;
    double sum_n = 0.0;
    for (int j = 0; j < kStateDim; ++j) {
      const double delta = c * L(kYaw, j);
      if (!(std::abs(delta) <= kMaxPolynomialDeltaRad)) return false;
      spread += delta * delta;
      const PairCosSin cs = pair_cos_sin_of_delta(c0, s0, delta);
      ape[j] = u(0) * cs.c_plus - u(1) * cs.s_plus;
      apn[j] = u(0) * cs.s_plus + u(1) * cs.c_plus;
      ame[j] = u(0) * cs.c_minus - u(1) * cs.s_minus;
      amn[j] = u(0) * cs.s_minus + u(1) * cs.c_minus;
      sum_e += ape[j] + ame[j];
      sum_n += apn[j] + amn[j];
    }
    // filter::detail::sigma_angle_mean's condition for its arithmetic mean: Σ W_i d_i² < 2.
    if (!(2.0 * w * spread < 2.0)) return false;
    const double mean_e = w0_mean * a0e + w * sum_e;  // ā
    const double mean_n = w0_mean * a0n + w * sum_n;
    double d_ee = w0_cov * (a0e - mean_e) * (a0e - mean_e);  // D
    double d_en = w0_cov * (a0e - mean_e) * (a0n - mean_n);
    double d_nn = w0_cov * (a0n - mean_n) * (a0n - mean_n);
    double C[kStateDim][2] = {};  // C / (w c)
    for (int j = 0; j < kStateDim; ++j) {
      const double pe = ape[j] - mean_e, pn = apn[j] - mean_n;
      const double me = ame[j] - mean_e, mn = amn[j] - mean_n;
      d_ee += w * (pe * pe + me * me);
      d_en += w * (pe * pn + me * mn);
      d_nn += w * (pn * pn + mn * mn);
      const double diff_e = ape[j] - ame[j];
      const double diff_n = apn[j] - amn[j];
      for (int r = j; r < kStateDim; ++r) {  // L is lower triangular
        C[r][0] += L(r, j) * diff_e;
        C[r][1] += L(r, j) * diff_n;
      }
    }
    const double wc = w * c;
    for (auto& row : C) {
      row[0] *= wc;
      row[1] *= wc;
    }
    mean(kPe) = x(kPe) + x(kVe) * dt + 0.5 * mean_e * dt * dt;  // as predict_with
    mean(kPn) = x(kPn) + x(kVn) * dt + 0.5 * mean_n * dt * dt;
    mean(kVe) = x(kVe) + mean_e * dt;
    mean(kVn) = x(kVn) + mean_n * dt;
    mean(kYaw) = filter::detail::wrap(x(kYaw) + u(2) * dt);
    // M's rows: coefficient m_k on component axis_k of a (0 for ψ).
    const double h = 0.5 * dt * dt;
    const double m[kStateDim] = {h, h, dt, dt, 0.0};
    constexpr int axis[kStateDim] = {0, 1, 0, 1, 0};
    const double D[2][2] = {{d_ee, d_en}, {d_en, d_nn}};
    // A C: rows pe, pn gain T times rows ve, vn.
    double AC[kStateDim][2];
    for (int a = 0; a < 2; ++a) {
      AC[kPe][a] = C[kPe][a] + dt * C[kVe][a];
      AC[kPn][a] = C[kPn][a] + dt * C[kVn][a];
      AC[kVe][a] = C[kVe][a];
      AC[kVn][a] = C[kVn][a];
      AC[kYaw][a] = C[kYaw][a];
    }
    // A P A^T, rows then columns (A = I + T (e_pe e_ve^T + e_pn e_vn^T)).
    StateMatrix AP = P;
    for (int k = 0; k < kStateDim; ++k) {
      AP(kPe, k) += dt * P(kVe, k);
      AP(kPn, k) += dt * P(kVn, k);
    }
    // Column by column, unrolled at compile time (every index and axis a constant).
    filter::detail::unrolled_all<0, kStateDim>([&](auto kc) {
      constexpr int k = decltype(kc)::value;
      return filter::detail::unrolled_all<0, kStateDim>([&](auto ic) {
        constexpr int i = decltype(ic)::value;
        double v = AP(i, k);
        if constexpr (k == kPe) v += dt * AP(i, kVe);
        if constexpr (k == kPn) v += dt * AP(i, kVn);
        // + A C M^T + (A C M^T)^T + M D M^T
        v += m[k] * AC[i][axis[k]] + m[i] * AC[k][axis[i]] + m[i] * m[k] * D[axis[i]][axis[k]];
        cov(i, k) = v;
        return true;
      });
    });
    return true;
  }

  /// The UKF time update of all 2n + 1 Merwe points at once (filter::BatchPropagationModel):
  /// for the pairs χ0 ± δ_i both points' cos ψ, sin ψ follow from χ0's by angle addition with
  /// cos δ_i, sin δ_i (pair_cos_sin_small_delta: polynomials for |δ_i| ≤ 0.5 rad, else one
  /// sincos per pair), so 1 sincos instead of 11. A pair that is not symmetric in ψ (to
  /// 1e-9 rad) is evaluated directly.
  void predict_points(Eigen::Matrix<double, kStateDim, 2 * kStateDim + 1>& points, const Input& u,
                      double dt) const {
    const double psi0 = points(kYaw, 0);
    const filter::CosSin cos_sin_yaw = filter::cos_sin(psi0);
    const double c0 = cos_sin_yaw.c;
    const double s0 = cos_sin_yaw.s;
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
