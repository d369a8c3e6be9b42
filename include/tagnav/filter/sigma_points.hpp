#pragma once
/// \file
/// Merwe's scaled sigma points ([vanDerMerwe04] §3.2; S eq. 21–23).
///
/// With n states and λ = α²(n + κ) − n:
///   χ_0 = x̄,  χ_i = x̄ ± (√((n + λ) P))_i,  i = 1..n,
///   W_0^m = λ/(n + λ),  W_0^c = λ/(n + λ) + (1 − α² + β),  W_i^m = W_i^c = 1/(2(n + λ)).
/// S eq. (21)–(23) write κ where this λ stands (with α = 1 the two coincide) and call
/// (√((n+κ)P))_i the i-th *row* of the matrix square root: it must be the i-th *column* of
/// the lower Cholesky factor L (P = L L^T), otherwise the points do not reproduce P
/// (SPEC §4.2 errata).
///
/// Defaults α = 1, β = 2, κ = 0 give λ = 0: points at ±√n σ, W_0^m = 0, W_0^c = 2 and
/// W_i = 1/(2n). Every covariance weight is then non-negative, so the propagated covariance
/// stays positive-semidefinite by construction, and β = 2 is optimal for Gaussian priors.
/// Small α (e.g. 1e-3, a common textbook value) makes W_0^c ≈ −1/α² and can cost
/// positive-definiteness with a strongly nonlinear model; it is allowed but not the default.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <type_traits>

#include "tagnav/filter/detail.hpp"
#include "tagnav/filter/types.hpp"

namespace tagnav::filter {
namespace detail {

/// Lower Cholesky factor L of a fixed-size SPD matrix (P = L L^T; the strict upper triangle of
/// L is zero). Only the lower triangle of P is read. Returns false (L unspecified) when a pivot
/// is not positive or not finite.
///
/// Evaluated as the LDL^T recurrence P = U D U^T (U unit lower triangular), then L = U √D:
/// each pivot D_j = P_jj − Σ_k U_jk² D_k needs only the reciprocals of the earlier pivots, so
/// the square roots are off the chain of dependent operations (at N = 5 the factorisation is
/// that chain: with a square root and a division per column it took about 80 ns). The same
/// factor as the Cholesky–Banachiewicz recurrence up to rounding. Every loop is unrolled at
/// compile time (unrolled_all); the operations and their order are those of the plain loops.
template <int N>
[[nodiscard]] bool cholesky_lower(const Matrix<N>& P, Matrix<N>& L) {
  // Eigen reads an std::integral_constant index as an indexed view: hence the plain ints.
#define TAGNAV_INDEX(name, constant) constexpr int name = decltype(constant)::value
  Matrix<N> E;  // E_ij = U_ij D_j (i > j): the unscaled columns
  const bool ok = unrolled_all<0, N>([&](auto jc) {
    TAGNAV_INDEX(j, jc);
    double pivot = P(j, j);
    unrolled_all<0, j>([&](auto kc) {
      TAGNAV_INDEX(k, kc);
      pivot -= L(j, k) * E(j, k);  // L holds U below the diagonal
      return true;
    });
    if (!(pivot > 0.0) || !std::isfinite(pivot)) return false;
    const double inv_pivot = 1.0 / pivot;
    L(j, j) = pivot;  // D_j until the final scaling
    unrolled_all<0, j>([&](auto ic) {
      TAGNAV_INDEX(i, ic);
      L(i, j) = 0.0;  // strict upper triangle
      return true;
    });
    unrolled_all<j + 1, N>([&](auto ic) {
      TAGNAV_INDEX(i, ic);
      double v = P(i, j);
      unrolled_all<0, j>([&](auto kc) {
        TAGNAV_INDEX(k, kc);
        v -= L(i, k) * E(j, k);
        return true;
      });
      E(i, j) = v;
      L(i, j) = v * inv_pivot;
      return true;
    });
    return true;
  });
  if (!ok) return false;
  unrolled_all<0, N>([&](auto jc) {
    TAGNAV_INDEX(j, jc);
    const double d = std::sqrt(L(j, j));
    L(j, j) = d;
    unrolled_all<j + 1, N>([&](auto ic) {
      TAGNAV_INDEX(i, ic);
      L(i, j) *= d;
      return true;
    });
    return true;
  });
#undef TAGNAV_INDEX
  return true;
}

}  // namespace detail

/// Merwe scaled sigma-point parameters (dimensionless).
struct MerweParameters {
  double alpha = 1.0;  ///< spread of the points, (0, 1]
  double beta = 2.0;   ///< prior-knowledge term, >= 0 (2 optimal for Gaussians)
  double kappa = 0.0;  ///< secondary scaling; n + κ > 0 required
  /// Throws tagnav::Error naming the field when out of range (state_dim for the n + κ check).
  void validate(int state_dim) const;
};

/// Sigma points and weights for an N-dimensional Gaussian.
template <int N>
class MerweSigmaPoints {
 public:
  static constexpr int kCount = 2 * N + 1;
  using Points = Eigen::Matrix<double, N, kCount>;
  using Weights = Eigen::Matrix<double, kCount, 1>;

  explicit MerweSigmaPoints(const MerweParameters& parameters = {}) : parameters_(parameters) {
    const double n = N;
    lambda_ = parameters.alpha * parameters.alpha * (n + parameters.kappa) - n;
    const double spread = n + lambda_;
    scale_ = std::sqrt(spread);
    wm_.setConstant(0.5 / spread);
    wc_.setConstant(0.5 / spread);
    wm_(0) = lambda_ / spread;  // S eq. (21)
    wc_(0) = lambda_ / spread + (1.0 - parameters.alpha * parameters.alpha + parameters.beta);
  }

  [[nodiscard]] const MerweParameters& parameters() const noexcept { return parameters_; }
  [[nodiscard]] double lambda() const noexcept { return lambda_; }
  /// √(n + λ): the points are x̄ ± scale() L_i (L the lower Cholesky factor of P).
  [[nodiscard]] double scale() const noexcept { return scale_; }
  [[nodiscard]] const Weights& mean_weights() const noexcept { return wm_; }
  [[nodiscard]] const Weights& covariance_weights() const noexcept { return wc_; }

  /// Writes the 2N + 1 points (columns) for mean x and covariance P. Returns false, leaving
  /// `points` unspecified, when P has no Cholesky factor (not symmetric positive-definite).
  [[nodiscard]] bool generate(const Vector<N>& x, const Matrix<N>& P, Points& points) const {
    Matrix<N> L;
    if (!detail::cholesky_lower(P, L)) return false;
    return generate_from_factor(x, L, points);
  }

  /// As generate(), from an existing lower Cholesky factor L of P (P = L L^T), e.g. the one
  /// a filter already computed to check its last update. Returns false when L is not finite.
  [[nodiscard]] bool generate_from_factor(const Vector<N>& x, const Matrix<N>& L_of_P,
                                          Points& points) const {
    const Matrix<N> L = scale_ * L_of_P;  // columns: S eq. (22) erratum
    if (!detail::all_finite(L)) return false;
    points.col(0) = x;
    for (int i = 0; i < N; ++i) {
      points.col(1 + i) = x + L.col(i);      // S eq. (22)
      points.col(1 + N + i) = x - L.col(i);  // S eq. (23)
    }
    return true;
  }

 private:
  MerweParameters parameters_;
  double lambda_ = 0.0;
  double scale_ = 1.0;
  Weights wm_;
  Weights wc_;
};

}  // namespace tagnav::filter
