#pragma once
/// \file
/// Multilateration from ranges (S eq. 38, squares corrected): the solver behind the
/// `multilateration` method and the automatic start of every Song filter.

#include <Eigen/Core>
#include <vector>

#include "tagnav/estimators/song_measurements.hpp"

namespace tagnav::estimators::song {

/// Multilateration (S eq. 38, squares corrected: r_i² = (x − x_i)² + (y − y_i)²).
struct MultilaterationOptions {
  int max_iterations = 10;    ///< Gauss–Newton iterations after the linear start (0: linear only)
  double tolerance_m = 1e-6;  ///< stop when the step is below this [m]
  /// true: no fix when the solution lies farther from every tag than its longest range
  /// + 3σ (it cannot explain the ranges). Not in S: S's plain eq. (38) (max_iterations 0,
  /// this false) keeps such wild fixes.
  bool reject_wild_fixes = true;
  void validate() const;
};
struct MultilaterationResult {
  bool ok = false;  ///< false: < 3 ranges, degenerate geometry or no convergence
  Eigen::Vector2d position = Eigen::Vector2d::Zero();    ///< vehicle centre [m]
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< (J^T W J)^-1 [m²]
  int iterations = 0;
  double rms_residual_m = 0.0;
};
/// Linear least squares (differences of the squared-range equations against their mean)
/// for a start, then weighted Gauss–Newton on the ranges. Needs >= 3 ranges from distinct
/// non-collinear tags. `yaw_rad` rotates the lever arms.
[[nodiscard]] MultilaterationResult multilaterate(const std::vector<RangeObservation>& ranges,
                                                  const RangeGeometry& geometry, double yaw_rad,
                                                  const MultilaterationOptions& options);

}  // namespace tagnav::estimators::song
