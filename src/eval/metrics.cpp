#include "tagnav/eval/metrics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::eval {
namespace {

struct TruthAt {
  Eigen::Vector3d position;
  double yaw = 0.0;
  double speed = 0.0;
  int lane = -1;
};

// Truth at time t by linear interpolation (yaw along the shorter arc, lane of the nearer
// sample); false when t is outside the truth or between samples further apart than max_gap.
bool truth_at(const std::vector<io::GroundTruthRecord>& truth, double t, double max_gap,
              TruthAt& out) {
  if (truth.size() < 2 || t < truth.front().t || t > truth.back().t) return false;
  auto after = std::lower_bound(
      truth.begin(), truth.end(), t,
      [](const io::GroundTruthRecord& record, double time) { return record.t < time; });
  if (after == truth.begin()) after = std::next(after);
  const io::GroundTruthRecord& b = *after;
  const io::GroundTruthRecord& a = *std::prev(after);
  const double gap = b.t - a.t;
  if (gap > max_gap) return false;
  const double fraction = gap > 0.0 ? (t - a.t) / gap : 0.0;
  out.position = a.position + fraction * (b.position - a.position);
  out.yaw = math::wrap_angle(a.yaw + fraction * math::angle_difference(b.yaw, a.yaw));
  out.speed = a.speed + fraction * (b.speed - a.speed);
  out.lane = fraction <= 0.5 ? a.lane : b.lane;
  return true;
}

}  // namespace

void MetricsOptions::validate() const {
  if (window && !(window->first <= window->second)) {
    throw Error("", 0, "--window",
                "expected T0 <= T1, got " + std::to_string(window->first) + " > " +
                    std::to_string(window->second));
  }
  if (!(expected_interval_s >= 0.0) || !std::isfinite(expected_interval_s)) {
    throw Error("", 0, "expected_interval_s", "must be >= 0 [s] (0 = from the estimates)");
  }
  if (!(max_truth_gap_s > 0.0)) throw Error("", 0, "max_truth_gap_s", "must be > 0 [s]");
}

double percentile(std::vector<double> values, double q) {
  TAGNAV_CHECK(!values.empty(), "percentile of an empty set");
  std::sort(values.begin(), values.end());
  const double position = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lower = static_cast<std::size_t>(std::floor(position));
  const std::size_t upper = std::min(lower + 1, values.size() - 1);
  return values[lower] + (position - static_cast<double>(lower)) * (values[upper] - values[lower]);
}

ErrorStats error_stats(std::vector<double> errors) {
  ErrorStats stats;
  stats.count = errors.size();
  if (errors.empty()) return stats;
  double sum = 0.0;
  double sum_squares = 0.0;
  for (const double error : errors) {
    sum += error;
    sum_squares += error * error;
    stats.max = std::max(stats.max, error);
  }
  const double n = static_cast<double>(errors.size());
  stats.mean = sum / n;
  stats.rms = std::sqrt(sum_squares / n);
  stats.median = percentile(errors, 0.5);
  stats.p95 = percentile(std::move(errors), 0.95);
  return stats;
}

Metrics evaluate(const std::vector<estimators::Estimate>& estimates,
                 const std::vector<io::GroundTruthRecord>& truth, const geo::Road* road,
                 const MetricsOptions& options) {
  options.validate();
  Metrics metrics;
  metrics.estimates_total = estimates.size();

  // Estimates inside the window (all when none), then without the first and last (T §IV-A).
  std::vector<const estimators::Estimate*> selected;
  for (const auto& estimate : estimates) {
    if (options.window &&
        (estimate.t < options.window->first || estimate.t > options.window->second))
      continue;
    selected.push_back(&estimate);
  }
  std::size_t in_truth_span = 0;
  for (const auto* estimate : selected) {
    if (!truth.empty() && estimate->t >= truth.front().t && estimate->t <= truth.back().t)
      ++in_truth_span;
  }
  if (options.exclude_ends) {
    if (selected.size() <= 2) {
      selected.clear();
    } else {
      selected = std::vector<const estimators::Estimate*>(selected.begin() + 1, selected.end() - 1);
    }
  }

  std::vector<double> horizontal, lateral, along, speed, yaw, nees;
  double lateral_sum = 0.0;
  double along_sum = 0.0;
  std::size_t lane_correct = 0;
  for (const auto* estimate : selected) {
    TruthAt reference;
    if (!truth_at(truth, estimate->t, options.max_truth_gap_s, reference)) {
      ++metrics.outside_truth;
      continue;
    }
    EpochError epoch;
    epoch.t = estimate->t;
    epoch.signals_used = estimate->signals_used;
    epoch.horizontal_m = (estimate->position - reference.position).head<2>().norm();
    horizontal.push_back(epoch.horizontal_m);
    if (estimate->signals_used == 0) ++metrics.epochs_without_signal;
    if (estimate->has_covariance) {
      const Eigen::Matrix2d& P = estimate->covariance;
      const Eigen::LLT<Eigen::Matrix2d> llt(P);
      const bool spd = P.allFinite() && std::abs(P(0, 1) - P(1, 0)) <= 1e-9 * P.norm() &&
                       llt.info() == Eigen::Success;
      if (spd) {
        const Eigen::Vector2d e = (estimate->position - reference.position).head<2>();
        epoch.has_covariance = true;
        epoch.nees = e.dot(llt.solve(e));  // solve, don't invert
        nees.push_back(epoch.nees);
      } else {
        ++metrics.consistency.non_pd;
      }
    }
    if (road != nullptr) {
      const geo::RoadCoordinates at_estimate = road->project(estimate->position);
      const geo::RoadCoordinates at_truth = road->project(reference.position);
      epoch.has_road = true;
      epoch.lateral_m = at_estimate.offset_m - at_truth.offset_m;
      epoch.along_m = at_estimate.station_m - at_truth.station_m;
      lateral.push_back(std::abs(epoch.lateral_m));
      along.push_back(std::abs(epoch.along_m));
      lateral_sum += epoch.lateral_m;
      along_sum += epoch.along_m;
      epoch.lane_estimated = estimate->lane >= 0
                                 ? estimate->lane
                                 : estimators::recognise_lane(*road, estimate->position).lane;
      epoch.lane_true = reference.lane;
      if (epoch.lane_true >= 0) {
        ++metrics.lane_epochs;
        if (epoch.lane_estimated == epoch.lane_true) ++lane_correct;
      }
    }
    if (estimate->has_velocity) {
      epoch.has_speed = true;
      epoch.speed_error_mps = estimate->velocity.norm() - reference.speed;
      speed.push_back(std::abs(epoch.speed_error_mps));
    }
    if (estimate->has_yaw) {
      epoch.has_yaw = true;
      epoch.yaw_error_rad = math::angle_difference(estimate->yaw, reference.yaw);
      yaw.push_back(std::abs(epoch.yaw_error_rad));
    }
    metrics.per_epoch.push_back(epoch);
  }
  metrics.epochs_scored = metrics.per_epoch.size();
  if (!lateral.empty()) {
    metrics.lateral_bias_m = lateral_sum / static_cast<double>(lateral.size());
    metrics.along_bias_m = along_sum / static_cast<double>(along.size());
  }
  if (metrics.lane_epochs > 0) {
    metrics.lane_rate =
        static_cast<double>(lane_correct) / static_cast<double>(metrics.lane_epochs);
  }
  std::vector<double> sorted = horizontal;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    metrics.cdf.emplace_back(sorted[i],
                             static_cast<double>(i + 1) / static_cast<double>(sorted.size()));
  }
  if (!nees.empty()) {
    Consistency& c = metrics.consistency;
    c.epochs = nees.size();
    const auto inside =
        std::count_if(nees.begin(), nees.end(), [](double value) { return value <= kNees95; });
    c.coverage_95 = static_cast<double>(inside) / static_cast<double>(nees.size());
    c.nees_mean = std::accumulate(nees.begin(), nees.end(), 0.0) / static_cast<double>(nees.size());
    c.nees_median = percentile(std::move(nees), 0.5);
  }
  metrics.horizontal = error_stats(std::move(horizontal));
  metrics.lateral_abs = error_stats(std::move(lateral));
  metrics.along_abs = error_stats(std::move(along));
  metrics.speed_abs = error_stats(std::move(speed));
  metrics.yaw_abs = error_stats(std::move(yaw));

  if (metrics.per_epoch.size() >= 2) {
    const double span = metrics.per_epoch.back().t - metrics.per_epoch.front().t;
    if (span > 0.0)
      metrics.output_rate_hz = static_cast<double>(metrics.per_epoch.size() - 1) / span;
  }
  // Availability: estimates over the output epochs the scored time span should hold. The span
  // is the truth's, cut to the window, so missing fixes at the start and end count too.
  double interval = options.expected_interval_s;
  if (interval == 0.0 && estimates.size() >= 2) {
    std::vector<double> gaps;
    for (std::size_t i = 1; i < estimates.size(); ++i)
      gaps.push_back(estimates[i].t - estimates[i - 1].t);
    interval = percentile(gaps, 0.5);
  }
  metrics.expected_interval_s = interval;
  if (interval > 0.0 && truth.size() >= 2) {
    double start = truth.front().t;
    double end = truth.back().t;
    if (options.window) {
      start = std::max(start, options.window->first);
      end = std::min(end, options.window->second);
    }
    if (end > start) {
      // 1e-9 relative guards floor() against a span that is a whole number of intervals.
      metrics.expected_epochs =
          static_cast<std::size_t>(std::floor((end - start) / interval * (1.0 + 1e-9)));
      if (metrics.expected_epochs > 0) {
        metrics.fix_availability = std::min(
            1.0, static_cast<double>(in_truth_span) / static_cast<double>(metrics.expected_epochs));
      }
    }
  }
  return metrics;
}

}  // namespace tagnav::eval
