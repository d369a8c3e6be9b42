#pragma once
/// \file
/// Efficiency of a method: its RMS error as a multiple of the posterior Cramér–Rao bound of
/// the same drive (bound/pcrb.hpp, docs/bound.md), over the scored epochs the bound covers.
/// 1 is the best any unbiased estimator could do; the bound is interpolated to each epoch.

#include <cstddef>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/eval/metrics.hpp"

namespace tagnav::eval {

/// RMS error / RMS bound over the same epochs (the bound's σ² averaged like the errors²).
struct Efficiency {
  std::size_t epochs = 0;                  ///< scored epochs within the bound's time span
  double rms_horizontal_m = 0.0;           ///< RMS horizontal error over those epochs [m]
  double bound_horizontal_m = 0.0;         ///< RMS of the filtering bound's horizontal σ [m]
  double smooth_bound_horizontal_m = 0.0;  ///< same, smoothing bound [m]
  double ratio_horizontal = 0.0;           ///< rms_horizontal_m / bound_horizontal_m [-]
  double smooth_ratio_horizontal = 0.0;    ///< rms_horizontal_m / smooth_bound_horizontal_m
  std::size_t cross_epochs = 0;            ///< epochs with a lateral error (the dataset has a road)
  double rms_cross_m = 0.0;                ///< RMS lateral (cross-track) error [m]
  double bound_cross_m = 0.0;              ///< RMS of the filtering bound's cross-track σ [m]
  double ratio_cross = 0.0;                ///< rms_cross_m / bound_cross_m [-]
  [[nodiscard]] bool valid() const noexcept { return epochs > 0 && bound_horizontal_m > 0.0; }
};

/// Efficiency of the per-epoch errors of `metrics` against `bound`. Epochs outside the
/// bound's span are not counted; an empty result (epochs = 0) when nothing overlaps.
[[nodiscard]] Efficiency efficiency(const Metrics& metrics, const bound::BoundResult& bound);

}  // namespace tagnav::eval
