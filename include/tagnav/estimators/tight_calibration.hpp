#pragma once
/// \file
/// The M step of the `tight` self-calibration (docs/methods/tight.md, "Self-calibration"):
/// the RSSI law refitted to readings paired with antenna positions taken from a smoothed
/// track (no ground truth). Pure functions of the pairs, so they are testable on their own.

#include <cstddef>
#include <vector>

#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/estimators/tight_model.hpp"

namespace tagnav::estimators::tight {

/// One reading with the link geometry of the track it is paired with.
struct CalibrationPair {
  double rssi = 0.0;        ///< measured, dataset unit
  double r1_offset = 0.0;   ///< the tag's own r1 minus the law's (0 without tags.csv r1)
  double distance_m = 0.0;  ///< tag – antenna 3-D distance [m]
  ImageLink link;           ///< road coordinates of both ends (image law only)
};

/// What a fit found.
struct CalibrationFit {
  bool ok = false;
  std::size_t used = 0;  ///< pairs kept after trimming
  double sigma = 0.0;    ///< RMS residual of the kept pairs, dataset unit
};

/// Fewest pairs a fit accepts (below, the law is not refitted).
inline constexpr std::size_t kMinCalibrationPairs = 50;

/// Log-distance law h = r1 − 10 n log10 d by least squares, then once more without the
/// residuals beyond 3σ. Leaves `law` untouched unless ok (n > 0 and enough pairs).
CalibrationFit fit_log_distance(const std::vector<CalibrationPair>& pairs, RssiLaw& law);

/// Image law: r1 and the three reflection coefficients (geometry and carrier held) by a
/// coarse grid over the coefficients with r1 in closed form (scored on ≤ 600 of the pairs),
/// then Gauss–Newton with Huber
/// weights (k = 1.5σ) on all four; coefficients kept in [−0.95, 0.95]. At most
/// `max_pairs` pairs are used (evenly spaced through the list). Leaves `law` untouched
/// unless ok.
CalibrationFit fit_image(const std::vector<CalibrationPair>& pairs, ImageLaw& law,
                         std::size_t max_pairs = 3000);

}  // namespace tagnav::estimators::tight
