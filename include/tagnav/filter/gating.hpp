#pragma once
/// \file
/// Chi-square innovation gate: an update whose NIS exceeds the `probability` quantile of
/// chi-square(m) (m = number of stacked rows) is rejected and reported as kGated.

#include <array>
#include <cmath>

#include "tagnav/math/chi_square.hpp"

namespace tagnav::filter {

/// Chi-square gate with thresholds cached per degree of freedom.
class ChiSquareGate {
 public:
  /// Largest stacked size whose threshold is cached; larger sizes are computed per call.
  static constexpr int kCachedDof = 64;

  ChiSquareGate() = default;
  /// `probability` in (0, 1) enables the gate (e.g. 0.997); 0 disables it.
  explicit ChiSquareGate(double probability) : probability_(probability) { thresholds_.fill(0.0); }

  [[nodiscard]] bool enabled() const noexcept { return probability_ > 0.0; }
  [[nodiscard]] double probability() const noexcept { return probability_; }

  /// Threshold on the NIS for `dof` rows (+infinity when the gate is off).
  [[nodiscard]] double threshold(int dof) const {
    if (!enabled() || dof <= 0) return INFINITY;
    if (dof > kCachedDof) return math::chi_square_quantile(probability_, dof);
    double& cached = thresholds_[static_cast<std::size_t>(dof - 1)];
    if (cached == 0.0) cached = math::chi_square_quantile(probability_, dof);
    return cached;
  }

 private:
  double probability_ = 0.0;
  mutable std::array<double, kCachedDof> thresholds_{};
};

}  // namespace tagnav::filter
