#pragma once
// What every estimate a method gives must satisfy, whatever its input (issue 15 "Done when":
// no NaN or inf, no position more than 10 km from the road), for the fuzz targets that run
// methods (locate_fuzz.cpp on files, follow_fuzz.cpp on live lines). A violation aborts with
// the method, what was wrong and the time, so libFuzzer keeps the input.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::fuzz {

inline constexpr double kMaxDistanceM = 10'000.0;

// Whether (x, y) lies farther than kMaxDistanceM from every tag and from the road (outside the
// centreline's bounding box grown by that distance: farther from every point of the road).
inline bool far_from_map(const site::TagDatabase& tags, const estimators::DatasetContext& c,
                         double x, double y) {
  for (const auto& tag : tags.tags()) {
    if (std::hypot(x - tag.position_enu.x(), y - tag.position_enu.y()) <= kMaxDistanceM) {
      return false;
    }
  }
  if (c.road() != nullptr) return !c.road()->near_centreline_box({x, y, 0.0}, kMaxDistanceM);
  return tags.empty() && std::hypot(x, y) > kMaxDistanceM;
}

[[noreturn]] inline void fail(const std::string& method, const char* what, double t) {
  std::fprintf(stderr, "fuzz: %s gave %s at t = %.17g\n", method.c_str(), what, t);
  std::abort();
}

inline void check_estimates(const std::string& method, const site::TagDatabase& tags,
                            const estimators::DatasetContext& context,
                            const std::vector<estimators::Estimate>& estimates) {
  for (const auto& e : estimates) {
    if (!e.position.allFinite()) fail(method, "a non-finite position", e.t);
    if (e.has_velocity && !e.velocity.allFinite()) fail(method, "a non-finite velocity", e.t);
    if (e.has_yaw && !std::isfinite(e.yaw)) fail(method, "a non-finite yaw", e.t);
    if (e.has_covariance) {
      const auto& p = e.covariance;
      if (!p.allFinite()) fail(method, "a non-finite covariance", e.t);
      if (p(0, 0) < 0.0 || p(1, 1) < 0.0) fail(method, "a negative variance", e.t);
      if (std::abs(p(0, 1) - p(1, 0)) > 1e-9 * (1.0 + std::abs(p(0, 1)))) {
        fail(method, "an asymmetric covariance", e.t);
      }
    }
    if (far_from_map(tags, context, e.position.x(), e.position.y())) {
      fail(method, "a position more than 10 km from the map", e.t);
    }
  }
}

}  // namespace tagnav::fuzz
