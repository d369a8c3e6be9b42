#include "tagnav/eval/gnss_gaps.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tagnav/core/error.hpp"

namespace tagnav::eval {

void GnssGapOptions::validate() const {
  if (!(min_gap_s > 0.0) || !std::isfinite(min_gap_s))
    throw Error("", 0, "min_gap_s", "expected a positive time [s]");
  if (!(min_distance_m > 0.0) || !std::isfinite(min_distance_m))
    throw Error("", 0, "min_distance_m", "expected a positive distance [m]");
}

namespace {

// Horizontal path length of the truth from its first sample, at every sample.
std::vector<double> path_length(const std::vector<io::GroundTruthRecord>& truth) {
  std::vector<double> s(truth.size(), 0.0);
  for (std::size_t i = 1; i < truth.size(); ++i) {
    s[i] = s[i - 1] + (truth[i].position - truth[i - 1].position).head<2>().norm();
  }
  return s;
}

// Path length at time t, linear between the samples around it (clamped to the span).
double path_at(const std::vector<io::GroundTruthRecord>& truth, const std::vector<double>& s,
               double t) {
  const auto after =
      std::lower_bound(truth.begin(), truth.end(), t,
                       [](const io::GroundTruthRecord& r, double v) { return r.t < v; });
  if (after == truth.begin()) return s.front();
  if (after == truth.end()) return s.back();
  const auto i = static_cast<std::size_t>(after - truth.begin());
  const double span = truth[i].t - truth[i - 1].t;
  const double w = span > 0.0 ? (t - truth[i - 1].t) / span : 1.0;
  return s[i - 1] + w * (s[i] - s[i - 1]);
}

}  // namespace

std::vector<GnssGapDrift> gnss_gap_drift(const Metrics& metrics,
                                         const std::vector<io::GroundTruthRecord>& truth,
                                         const std::vector<io::GnssRecord>& gnss,
                                         const GnssGapOptions& options) {
  options.validate();
  std::vector<GnssGapDrift> gaps;
  if (truth.size() < 2 || gnss.size() < 2) return gaps;
  const std::vector<double> s = path_length(truth);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const auto& epochs = metrics.per_epoch;
  for (std::size_t k = 1; k < gnss.size(); ++k) {
    const double t0 = gnss[k - 1].t, t1 = gnss[k].t;
    if (!(t1 - t0 > options.min_gap_s) || t1 < truth.front().t || t0 > truth.back().t) continue;
    const auto first = std::lower_bound(epochs.begin(), epochs.end(), t0,
                                        [](const EpochError& e, double v) { return e.t < v; });
    const auto last = std::upper_bound(first, epochs.end(), t1,
                                       [](double v, const EpochError& e) { return v < e.t; });
    if (last - first < 2) continue;
    GnssGapDrift gap;
    gap.t_begin_s = t0;
    gap.t_end_s = t1;
    gap.distance_m = path_at(truth, s, t1) - path_at(truth, s, t0);
    gap.epochs = static_cast<std::size_t>(last - first);
    gap.error_begin_m = first->horizontal_m;
    gap.error_end_m = (last - 1)->horizontal_m;
    const double s_begin = path_at(truth, s, first->t);
    gap.worst_m_per_100m = kNaN;
    for (auto e = first; e != last; ++e) {
      gap.error_max_m = std::max(gap.error_max_m, e->horizontal_m);
      const double driven = path_at(truth, s, e->t) - s_begin;
      if (driven < options.min_distance_m) continue;
      const double rate = (e->horizontal_m - gap.error_begin_m) / (driven / 100.0);
      if (std::isnan(gap.worst_m_per_100m) || rate > gap.worst_m_per_100m)
        gap.worst_m_per_100m = rate;
    }
    const double driven = path_at(truth, s, (last - 1)->t) - s_begin;
    gap.growth_m_per_100m = driven >= options.min_distance_m
                                ? (gap.error_end_m - gap.error_begin_m) / (driven / 100.0)
                                : kNaN;
    gaps.push_back(gap);
  }
  return gaps;
}

}  // namespace tagnav::eval
