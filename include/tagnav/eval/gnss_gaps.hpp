#pragma once
/// \file
/// Dead-reckoning drift through the gaps of a dataset's GNSS fixes (tunnels, covered roads,
/// outages): for each gap, the estimates' horizontal error when the last fix was lost, at the
/// first fix after it and at worst, and its growth per 100 m driven — the figure dead
/// reckoning is judged by (issue 14: "<= 1 m per 100 m through a GNSS outage").

#include <cstddef>
#include <vector>

#include "tagnav/eval/metrics.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::eval {

/// Which gaps are scored.
struct GnssGapOptions {
  /// A gap is two consecutive fixes further apart than this [s], > 0.
  double min_gap_s = 5.0;
  /// Growth is stated only past this distance into the gap [m], > 0: the error at the first
  /// metres divided by a few metres says nothing.
  double min_distance_m = 100.0;
  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
};

/// One gap of the GNSS fixes.
struct GnssGapDrift {
  double t_begin_s = 0.0;      ///< the last fix before the gap [s]
  double t_end_s = 0.0;        ///< the first fix after it [s]
  double distance_m = 0.0;     ///< driven from t_begin_s to t_end_s (ground-truth path) [m]
  std::size_t epochs = 0;      ///< scored estimates with t_begin_s <= t <= t_end_s
  double error_begin_m = 0.0;  ///< horizontal error of the first of them [m]
  double error_end_m = 0.0;    ///< ... of the last of them [m]
  double error_max_m = 0.0;    ///< ... largest among them [m]
  /// (error_end − error_begin) per 100 m between those two estimates [m / 100 m]; NaN when
  /// they are less than min_distance_m apart.
  double growth_m_per_100m = 0.0;
  /// Largest (error − error_begin) per 100 m over the estimates at least min_distance_m
  /// into the gap [m / 100 m]; NaN when there is none.
  double worst_m_per_100m = 0.0;
};

/// The gaps of `gnss` (time-ordered) inside the ground truth's time span that hold at least
/// two of `metrics.per_epoch`'s scored epochs, in time order. Distances come from `truth`
/// (time-ordered, horizontal path length, interpolated in time).
[[nodiscard]] std::vector<GnssGapDrift> gnss_gap_drift(
    const Metrics& metrics, const std::vector<io::GroundTruthRecord>& truth,
    const std::vector<io::GnssRecord>& gnss, const GnssGapOptions& options = {});

}  // namespace tagnav::eval
