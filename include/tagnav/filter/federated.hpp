#pragma once
/// \file
/// Federated fusion of local filter estimates (Carlson's federated filter; S §5.4,
/// eq. 34–37) with no master share (β_m = 0, as in S).
///
/// Master fusion (S eq. 36–37):  P_g = (Σ_j P_j^-1)^-1,  X_g = P_g Σ_j P_j^-1 X_j.
/// Information sharing / reset (S eq. 34–35): Q_j = Q/β_j, P_j = P_g/β_j, X_j = X_g with
/// Σ_j β_j = 1 (β_m = 0). All inverses are Cholesky solves.
///
/// Angles: an information-weighted mean of raw angles is wrong across ±π (the mean of
/// 179° and −179° is 0°, not 180°). Each estimate's angle components are therefore first
/// unwrapped to the branch of the first estimate, x_j,i ← x_0,i + wrap(x_j,i − x_0,i), then
/// fused linearly, and the result is wrapped.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <span>

#include "tagnav/filter/types.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/math/covariance.hpp"

namespace tagnav::filter {

/// One local estimate offered to the master filter.
template <int N>
struct LocalEstimate {
  Vector<N> x;
  Matrix<N> P;
};

/// Outcome of a fusion.
enum class FusionStatus {
  kOk,
  kEmpty,                     ///< no estimates
  kLocalNotPositiveDefinite,  ///< some P_j has no Cholesky factor
  kFusedNotPositiveDefinite   ///< Σ P_j^-1 has no Cholesky factor
};

template <int N>
struct FusionResult {
  FusionStatus status = FusionStatus::kEmpty;
  Vector<N> x = Vector<N>::Zero();  ///< X_g
  Matrix<N> P = Matrix<N>::Zero();  ///< P_g
  [[nodiscard]] bool ok() const noexcept { return status == FusionStatus::kOk; }
};

/// Information-weighted fusion, S eq. (36)–(37). `is_angle(i)` tells which components are
/// angles (unwrapped to the first estimate's branch before fusing, see above).
template <int N, typename IsAngle>
[[nodiscard]] FusionResult<N> fuse_estimates(std::span<const LocalEstimate<N>> estimates,
                                             IsAngle is_angle) {
  FusionResult<N> result;
  if (estimates.empty()) return result;
  Matrix<N> information = Matrix<N>::Zero();        // Σ P_j^-1
  Vector<N> information_state = Vector<N>::Zero();  // Σ P_j^-1 X_j
  const Vector<N>& reference = estimates.front().x;
  for (const auto& local : estimates) {
    const Eigen::LLT<Matrix<N>> llt(local.P);
    if (llt.info() != Eigen::Success) {
      result.status = FusionStatus::kLocalNotPositiveDefinite;
      return result;
    }
    Vector<N> x = local.x;
    for (int i = 0; i < N; ++i) {
      if (is_angle(i)) x(i) = reference(i) + math::angle_difference(x(i), reference(i));
    }
    const Matrix<N> Y = llt.solve(Matrix<N>::Identity());  // P_j^-1
    information += Y;
    information_state += Y * x;
  }
  math::symmetrise(information);
  const Eigen::LLT<Matrix<N>> llt(information);
  if (llt.info() != Eigen::Success) {
    result.status = FusionStatus::kFusedNotPositiveDefinite;
    return result;
  }
  result.P = llt.solve(Matrix<N>::Identity());  // S eq. (36)
  math::symmetrise(result.P);
  result.x = llt.solve(information_state);  // S eq. (37): P_g Σ P_j^-1 X_j
  for (int i = 0; i < N; ++i) {
    if (is_angle(i)) result.x(i) = math::wrap_angle(result.x(i));
  }
  result.status = FusionStatus::kOk;
  return result;
}

/// Information-sharing coefficients β_j of S eq. (34)–(35) for the local filters, with the
/// master share β_m = 0. Each β_j in (0, 1], Σ β_j = 1.
struct InformationSharing {
  /// Covariance given back to local filter j: P_j = P_g / β_j (S eq. 34).
  template <int N>
  [[nodiscard]] static Matrix<N> local_covariance(const Matrix<N>& P_global, double beta) {
    return P_global / beta;
  }
  /// Process-noise scale of local filter j: Q_j = Q / β_j (S eq. 34).
  [[nodiscard]] static double process_noise_scale(double beta) { return 1.0 / beta; }
  /// True when every β_j is in (0, 1] and they sum to 1 within 1e-9 (S eq. 35, β_m = 0).
  [[nodiscard]] static bool valid(std::span<const double> betas) {
    double sum = 0.0;
    for (double beta : betas) {
      if (!(beta > 0.0 && beta <= 1.0)) return false;
      sum += beta;
    }
    constexpr double kSumTolerance = 1e-9;  // decimal fractions such as 0.05 + 0.95
    return std::abs(sum - 1.0) <= kSumTolerance;
  }
};

[[nodiscard]] inline const char* to_string(FusionStatus status) {
  switch (status) {
    case FusionStatus::kOk:
      return "ok";
    case FusionStatus::kEmpty:
      return "no local estimates";
    case FusionStatus::kLocalNotPositiveDefinite:
      return "local covariance not positive-definite";
    case FusionStatus::kFusedNotPositiveDefinite:
      return "fused information not positive-definite";
  }
  return "unknown";
}

}  // namespace tagnav::filter
