#include "tagnav/eval/efficiency.hpp"

#include <cmath>

namespace tagnav::eval {

Efficiency efficiency(const Metrics& metrics, const bound::BoundResult& bound) {
  Efficiency e;
  double error2 = 0.0, bound2 = 0.0, smooth2 = 0.0;
  double cross_error2 = 0.0, cross_bound2 = 0.0;
  for (const EpochError& epoch : metrics.per_epoch) {
    const std::optional<bound::EpochBound> b = bound.at(epoch.t);
    if (!b) continue;
    ++e.epochs;
    error2 += epoch.horizontal_m * epoch.horizontal_m;
    bound2 += b->horizontal_m * b->horizontal_m;
    smooth2 += b->smooth_horizontal_m * b->smooth_horizontal_m;
    if (epoch.has_road) {
      ++e.cross_epochs;
      cross_error2 += epoch.lateral_m * epoch.lateral_m;
      cross_bound2 += b->cross_m * b->cross_m;
    }
  }
  if (e.epochs == 0) return e;
  const auto n = static_cast<double>(e.epochs);
  e.rms_horizontal_m = std::sqrt(error2 / n);
  e.bound_horizontal_m = std::sqrt(bound2 / n);
  e.smooth_bound_horizontal_m = std::sqrt(smooth2 / n);
  e.ratio_horizontal = e.bound_horizontal_m > 0.0 ? e.rms_horizontal_m / e.bound_horizontal_m : 0.0;
  e.smooth_ratio_horizontal =
      e.smooth_bound_horizontal_m > 0.0 ? e.rms_horizontal_m / e.smooth_bound_horizontal_m : 0.0;
  if (e.cross_epochs > 0) {
    const auto m = static_cast<double>(e.cross_epochs);
    e.rms_cross_m = std::sqrt(cross_error2 / m);
    e.bound_cross_m = std::sqrt(cross_bound2 / m);
    e.ratio_cross = e.bound_cross_m > 0.0 ? e.rms_cross_m / e.bound_cross_m : 0.0;
  }
  return e;
}

}  // namespace tagnav::eval
