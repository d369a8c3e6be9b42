#pragma once
/// \file
/// Covariance hygiene shared by every filter (STYLE.md "one helper header"): symmetrise,
/// check symmetric positive-definiteness with a Cholesky (LLT) factorisation, and the
/// Mahalanobis form used for NIS/NEES and chi-square gating. Solve, don't invert.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace tagnav::math {

/// Outcome of a covariance check (tier-3 numerical status, never an exception).
enum class CovarianceStatus {
  kOk,                  ///< finite, symmetric and positive-definite
  kNotFinite,           ///< some entry is NaN or infinite
  kNotSymmetric,        ///< |P - P^T| exceeds the tolerance
  kNotPositiveDefinite  ///< the Cholesky factorisation failed
};

/// Default relative tolerance of the symmetry check: a few hundred ulps of the largest
/// entry, the asymmetry a handful of unsymmetrised products leaves behind.
inline constexpr double kSymmetryRelativeTolerance = 1e-10;

/// Replaces P by (P + P^T)/2 in place. P must be square.
template <typename Derived>
void symmetrise(Eigen::MatrixBase<Derived>& P) {
  P = (0.5 * (P + P.transpose())).eval();
}

/// (P + P^T)/2 as a new matrix.
template <typename Derived>
[[nodiscard]] typename Derived::PlainObject symmetrised(const Eigen::MatrixBase<Derived>& P) {
  return 0.5 * (P + P.transpose());
}

/// True when every entry is finite.
template <typename Derived>
[[nodiscard]] bool all_finite(const Eigen::MatrixBase<Derived>& M) {
  return M.allFinite();
}

/// True when max|P - P^T| <= relative_tolerance * max(1, max|P|).
template <typename Derived>
[[nodiscard]] bool is_symmetric(const Eigen::MatrixBase<Derived>& P,
                                double relative_tolerance = kSymmetryRelativeTolerance) {
  if (P.rows() != P.cols()) return false;
  const double scale = std::max(1.0, P.cwiseAbs().maxCoeff());
  return (P - P.transpose()).cwiseAbs().maxCoeff() <= relative_tolerance * scale;
}

/// Full check: finite, symmetric (relative tolerance) and positive-definite (LLT succeeds).
template <typename Derived>
[[nodiscard]] CovarianceStatus check_covariance(
    const Eigen::MatrixBase<Derived>& P, double relative_tolerance = kSymmetryRelativeTolerance) {
  if (!P.allFinite()) return CovarianceStatus::kNotFinite;
  if (!is_symmetric(P, relative_tolerance)) return CovarianceStatus::kNotSymmetric;
  const Eigen::LLT<typename Derived::PlainObject> llt(P);
  if (llt.info() != Eigen::Success) return CovarianceStatus::kNotPositiveDefinite;
  // Eigen's LLT only fails on a non-positive pivot; a zero-but-positive rounding pivot
  // passes, so also reject a factor whose diagonal is not strictly positive.
  const auto L = llt.matrixL();
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const double pivot = L(i, i);
    if (!(pivot > 0.0) || !std::isfinite(pivot)) return CovarianceStatus::kNotPositiveDefinite;
  }
  return CovarianceStatus::kOk;
}

/// True when check_covariance(P) == kOk.
template <typename Derived>
[[nodiscard]] bool is_symmetric_positive_definite(const Eigen::MatrixBase<Derived>& P) {
  return check_covariance(P) == CovarianceStatus::kOk;
}

/// Squared Mahalanobis norm r^T S^-1 r through an existing Cholesky factor of S (solve, not
/// invert). Used for NIS (innovation, innovation covariance) and NEES (error, covariance).
template <typename MatrixType, typename Derived>
[[nodiscard]] double mahalanobis_squared(const Eigen::LLT<MatrixType>& llt_of_S,
                                         const Eigen::MatrixBase<Derived>& r) {
  return r.dot(llt_of_S.solve(r));
}

/// Squared Mahalanobis norm r^T S^-1 r; returns NaN when S is not positive-definite.
template <typename DerivedS, typename DerivedR>
[[nodiscard]] double mahalanobis_squared(const Eigen::MatrixBase<DerivedS>& S,
                                         const Eigen::MatrixBase<DerivedR>& r) {
  const Eigen::LLT<typename DerivedS::PlainObject> llt(S);
  if (llt.info() != Eigen::Success) return std::nan("");
  return r.dot(llt.solve(r));
}

/// Human-readable name of a status ("ok", "not finite", ...), for run summaries.
[[nodiscard]] inline const char* to_string(CovarianceStatus status) {
  switch (status) {
    case CovarianceStatus::kOk:
      return "ok";
    case CovarianceStatus::kNotFinite:
      return "not finite";
    case CovarianceStatus::kNotSymmetric:
      return "not symmetric";
    case CovarianceStatus::kNotPositiveDefinite:
      return "not positive-definite";
  }
  return "unknown";
}

}  // namespace tagnav::math
