#include "tagnav/estimators/tight_start.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <utility>

#include "tagnav/geo/road.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators::tight {
namespace {

// Seeds: the readings with the smallest implied distance, up to this many distinct tags.
constexpr std::size_t kSeedTags = 3;
// Search radius about a seed tag: its implied distance times this (shadowing of ~2σ at n = 2
// doubles a distance) plus a margin, capped by max_range_m [m].
constexpr double kRadiusFactor = 2.5;
constexpr double kRadiusMarginM = 4.0;
// A uniform spread over a cell of width w has σ = w/√12; the hypotheses' σ is this many times
// that so neighbouring basins overlap.
constexpr double kCellSigmaFactor = 1.5;
// Without a wheel, the speed is searched over these [m/s] (urban to rural).
constexpr double kSpeedsMps[] = {2.0, 7.0, 12.0};
constexpr double kSpeedCellMps = 5.0;
constexpr double kHeadingSigmaRad = 0.15;  // road heading vs. car heading at the start
constexpr double kWheelSpeedSigmaMps = 0.5;
constexpr int kFreeHeadings = 8;

struct Interval {
  double lo, hi;
};

}  // namespace

std::vector<SeedReading> per_tag_median(const std::vector<SeedReading>& readings) {
  // Readings grouped by tag position (sorted, then runs of one position: O(n log n) in a
  // window of any size), each group at its first reading's place in the window.
  std::vector<std::size_t> order(readings.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto position_less = [&](std::size_t i, std::size_t j) {
    const Eigen::Vector3d& a = readings[i].p_tag_enu;
    const Eigen::Vector3d& b = readings[j].p_tag_enu;
    if (a.x() != b.x()) return a.x() < b.x();
    if (a.y() != b.y()) return a.y() < b.y();
    if (a.z() != b.z()) return a.z() < b.z();
    return i < j;
  };
  std::sort(order.begin(), order.end(), position_less);
  std::vector<std::pair<std::size_t, SeedReading>> tags;  // (first reading, seed)
  std::vector<double> distances;
  for (std::size_t begin = 0; begin < order.size();) {
    const Eigen::Vector3d& p = readings[order[begin]].p_tag_enu;
    std::size_t end = begin;
    distances.clear();
    while (end < order.size() && readings[order[end]].p_tag_enu == p) {
      distances.push_back(readings[order[end]].implied_distance_m);
      ++end;
    }
    const auto upper = distances.begin() + static_cast<std::ptrdiff_t>(distances.size() / 2);
    std::nth_element(distances.begin(), upper, distances.end());
    tags.push_back({order[begin], {p, *upper}});
    begin = end;
  }
  std::sort(tags.begin(), tags.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<SeedReading> out;
  out.reserve(tags.size());
  for (const auto& [first, seed] : tags) out.push_back(seed);
  return out;
}

std::vector<StartHypothesis> lay_hypotheses(const geo::Road* road, const site::TagDatabase& tags,
                                            const std::vector<SeedReading>& seeds,
                                            const StartPriors& priors,
                                            const TightOptions::Start& options,
                                            double max_range_m) {
  static_cast<void>(tags);
  std::vector<StartHypothesis> out;
  if (seeds.empty()) return out;
  // Each tag's distance is the upper median of its readings' implied distances (the weaker
  // of the middle two): a multipath spike is one antenna's reading of one packet, and one
  // 20 dB too strong implies a tag ten times nearer than it is; as the strongest reading of
  // the window it chose the seeds (docs/methods/tight.md "Session 16"). A tag read once
  // keeps that reading, as before.
  std::vector<SeedReading> chosen = per_tag_median(seeds);
  std::sort(chosen.begin(), chosen.end(), [](const SeedReading& a, const SeedReading& b) {
    return a.implied_distance_m < b.implied_distance_m;
  });
  if (chosen.size() > kSeedTags) chosen.resize(kSeedTags);
  auto radius_of = [&](const SeedReading& s) {
    return std::min(kRadiusFactor * s.implied_distance_m + kRadiusMarginM, max_range_m);
  };
  std::vector<double> speeds;
  double sigma_speed = kWheelSpeedSigmaMps;
  if (priors.wheel_speed_mps) {
    speeds.push_back(*priors.wheel_speed_mps);
  } else {
    speeds.assign(std::begin(kSpeedsMps), std::end(kSpeedsMps));
    sigma_speed = kCellSigmaFactor * kSpeedCellMps / std::sqrt(12.0);
  }
  auto add = [&](const Eigen::Vector2d& p, double yaw, double speed, double sigma_along,
                 double sigma_across, double sigma_yaw) {
    StartHypothesis h;
    h.x << p.x(), p.y(), speed, math::wrap_angle(yaw);
    const Eigen::Vector2d along(std::cos(yaw), std::sin(yaw));
    const Eigen::Vector2d across(-along.y(), along.x());
    h.P.setZero();
    h.P.topLeftCorner<2, 2>() = sigma_along * sigma_along * along * along.transpose() +
                                sigma_across * sigma_across * across * across.transpose();
    h.P(2, 2) = sigma_speed * sigma_speed;
    h.P(3, 3) = sigma_yaw * sigma_yaw;
    out.push_back(h);
  };
  auto direction_ok = [&](double yaw) {
    return !priors.compass_yaw_rad ||
           std::abs(math::angle_difference(yaw, *priors.compass_yaw_rad)) < 0.5 * std::numbers::pi;
  };

  if (road != nullptr) {
    // Station intervals about the seed tags, merged.
    std::vector<Interval> intervals;
    for (const SeedReading& s : chosen) {
      const double station = road->project(s.p_tag_enu).station_m;
      const double r = radius_of(s);
      intervals.push_back({std::max(station - r, 0.0), std::min(station + r, road->length_m())});
    }
    std::sort(intervals.begin(), intervals.end(),
              [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
    std::vector<Interval> merged;
    for (const Interval& i : intervals) {
      if (i.hi < i.lo) continue;
      if (!merged.empty() && i.lo <= merged.back().hi) {
        merged.back().hi = std::max(merged.back().hi, i.hi);
      } else {
        merged.push_back(i);
      }
    }
    double span = 0.0;
    for (const Interval& i : merged) span += i.hi - i.lo;
    // Lateral positions: each lane split into parts no wider than lateral_step_m.
    std::vector<std::pair<double, double>> laterals;  // offset, cell width
    for (int lane = 0; lane < road->lane_count(); ++lane) {
      const double lo = road->boundary_offset_m(lane);
      const double hi = road->boundary_offset_m(lane + 1);
      const int parts =
          std::max(1, static_cast<int>(std::ceil((hi - lo) / options.lateral_step_m)));
      for (int k = 0; k < parts; ++k) {
        laterals.emplace_back(lo + (hi - lo) * (k + 0.5) / parts, (hi - lo) / parts);
      }
    }
    const double per_station = static_cast<double>(laterals.size() * speeds.size() * 2);
    double step = options.station_step_m;
    const double budget = static_cast<double>(options.max_hypotheses);
    if ((span / step + merged.size()) * per_station > budget) {
      step = span / std::max(budget / per_station - merged.size(), 1.0);
    }
    const double sigma_along = kCellSigmaFactor * step / std::sqrt(12.0);
    for (const Interval& i : merged) {
      for (double station = i.lo; station <= i.hi + 1e-9; station += step) {
        const double heading = road->heading_at(station);
        for (const auto& [offset, width] : laterals) {
          const Eigen::Vector2d p = road->point_at(station, offset).head<2>();
          const double sigma_across = kCellSigmaFactor * width / std::sqrt(12.0);
          for (const double direction : {0.0, std::numbers::pi}) {
            const double yaw = heading + direction;
            if (!direction_ok(yaw)) continue;
            for (const double speed : speeds) {
              add(p, yaw, speed, sigma_along, sigma_across, kHeadingSigmaRad);
            }
          }
        }
      }
    }
    return out;
  }

  // No road: a square grid about each seed tag (horizontal), eight headings.
  const int headings = priors.compass_yaw_rad ? 1 : kFreeHeadings;
  const double sigma_yaw = priors.compass_yaw_rad ? 0.3 : std::numbers::pi / kFreeHeadings;
  for (const SeedReading& s : chosen) {
    const double r = radius_of(s);
    double step = options.station_step_m;
    const double per_point = static_cast<double>(headings * speeds.size() * chosen.size());
    const double points = std::pow(2.0 * r / step + 1.0, 2.0);
    if (points * per_point > options.max_hypotheses) {
      step = 2.0 * r / (std::sqrt(options.max_hypotheses / per_point) - 1.0 + 1e-9);
    }
    const double sigma = kCellSigmaFactor * step / std::sqrt(12.0);
    for (double dx = -r; dx <= r + 1e-9; dx += step) {
      for (double dy = -r; dy <= r + 1e-9; dy += step) {
        if (dx * dx + dy * dy > r * r) continue;
        const Eigen::Vector2d p = s.p_tag_enu.head<2>() + Eigen::Vector2d(dx, dy);
        for (int k = 0; k < headings; ++k) {
          const double yaw = priors.compass_yaw_rad
                                 ? *priors.compass_yaw_rad
                                 : -std::numbers::pi + 2.0 * std::numbers::pi * k / headings;
          for (const double speed : speeds) add(p, yaw, speed, sigma, sigma, sigma_yaw);
        }
      }
    }
  }
  return out;
}

}  // namespace tagnav::estimators::tight
