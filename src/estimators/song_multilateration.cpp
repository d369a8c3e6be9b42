#include "tagnav/estimators/song_multilateration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators::song {

void MultilaterationOptions::validate() const {
  if (max_iterations < 0 || max_iterations > 1000) {
    throw Error("", 0, "max_iterations", "expected 0..1000");
  }
  if (!(tolerance_m > 0.0) || !std::isfinite(tolerance_m)) {
    throw Error("", 0, "tolerance_m", "expected > 0");
  }
}

MultilaterationResult multilaterate(const std::vector<RangeObservation>& ranges,
                                    const RangeGeometry& geometry, double yaw_rad,
                                    const MultilaterationOptions& options) {
  MultilaterationResult result;
  const std::size_t n = ranges.size();
  if (n < 3) return result;
  // Horizontal "anchor" c_i = tag − rotated lever arm, and horizontal squared range ρ_i².
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  std::vector<Eigen::Vector2d> anchors(n);
  Eigen::VectorXd rho2(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& l = ranges[i].p_antenna_body;
    anchors[i] = ranges[i].p_tag_enu.head<2>() -
                 Eigen::Vector2d(c * l.x() - s * l.y(), s * l.x() + c * l.y());
    const double dz =
        geometry.horizontal ? 0.0 : geometry.vehicle_height_m + l.z() - ranges[i].p_tag_enu.z();
    rho2(static_cast<Eigen::Index>(i)) =
        std::max(0.0, ranges[i].range_m * ranges[i].range_m - dz * dz);
  }
  // ρ_i² = |p|² − 2 p·c_i + |c_i|²; subtracting the mean removes |p|²: a linear system in p.
  Eigen::Vector2d mean_anchor = Eigen::Vector2d::Zero();
  double mean_rho2 = 0.0;
  double mean_norm2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mean_anchor += anchors[i] / static_cast<double>(n);
    mean_rho2 += rho2(static_cast<Eigen::Index>(i)) / static_cast<double>(n);
    mean_norm2 += anchors[i].squaredNorm() / static_cast<double>(n);
  }
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd b(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    A.row(row) = -2.0 * (anchors[i] - mean_anchor).transpose();
    b(row) = rho2(row) - mean_rho2 - anchors[i].squaredNorm() + mean_norm2;
  }
  const Eigen::Matrix2d AtA = A.transpose() * A;
  // Collinear anchors (tags on one line) leave a mirror ambiguity: no fix.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(AtA);
  constexpr double kMinConditioning = 1e-6;  // smallest/largest eigenvalue of A^T A
  if (!(eigen.eigenvalues()(0) > kMinConditioning * eigen.eigenvalues()(1))) return result;
  Eigen::Vector2d p = AtA.ldlt().solve(A.transpose() * b);

  // Weighted Gauss–Newton on the (3-D) ranges.
  Eigen::MatrixXd J(n, 2);
  Eigen::VectorXd e(n);
  Eigen::VectorXd w(n);
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  for (int iteration = 0; iteration <= options.max_iterations; ++iteration) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto row = static_cast<Eigen::Index>(i);
      const RangePrediction prediction = predict_range(ranges[i], p.x(), p.y(), yaw_rad, geometry);
      J.row(row) = prediction.gradient.head<2>().transpose();
      e(row) = ranges[i].range_m - prediction.range_m;
      w(row) = 1.0 / (ranges[i].sigma_m * ranges[i].sigma_m);
    }
    normal = J.transpose() * w.asDiagonal() * J;
    result.iterations = iteration;
    if (iteration == options.max_iterations) break;
    const Eigen::LDLT<Eigen::Matrix2d> ldlt(normal);
    if (ldlt.info() != Eigen::Success) return result;
    const Eigen::Vector2d step = ldlt.solve(J.transpose() * w.asDiagonal() * e);
    if (!step.allFinite()) return result;
    p += step;
    if (step.norm() < options.tolerance_m) {
      // Refresh residuals and the normal matrix at the final point.
      for (std::size_t i = 0; i < n; ++i) {
        const auto row = static_cast<Eigen::Index>(i);
        const RangePrediction prediction =
            predict_range(ranges[i], p.x(), p.y(), yaw_rad, geometry);
        J.row(row) = prediction.gradient.head<2>().transpose();
        e(row) = ranges[i].range_m - prediction.range_m;
      }
      normal = J.transpose() * w.asDiagonal() * J;
      result.iterations = iteration + 1;
      break;
    }
  }
  const Eigen::LLT<Eigen::Matrix2d> llt(normal);
  if (llt.info() != Eigen::Success || !p.allFinite()) return result;
  // A point farther from every tag than the longest measured range (plus 3 sigma) cannot
  // explain the ranges: Gauss-Newton left the basin (outlier ranges, near-degenerate
  // geometry). Seen on the demo drive as an initial fix 1.5e8 m away. No fix, not a wild one.
  double longest_m = 0.0;
  double nearest_anchor_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    longest_m = std::max(longest_m, ranges[i].range_m + 3.0 * ranges[i].sigma_m);
    nearest_anchor_m = std::min(nearest_anchor_m, (p - anchors[i]).norm());
  }
  if (options.reject_wild_fixes && nearest_anchor_m > longest_m) return result;
  result.position = p;
  result.covariance = llt.solve(Eigen::Matrix2d::Identity());
  result.rms_residual_m = std::sqrt(e.squaredNorm() / static_cast<double>(n));
  result.ok = result.covariance.allFinite();
  return result;
}

}  // namespace tagnav::estimators::song
