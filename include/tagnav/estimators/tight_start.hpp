#pragma once
/// \file
/// The start search of `tight` (docs/methods/tight.md "Start"): the hypotheses a bank of
/// filters is started from when no initial state is given. On a known road: stations around
/// the strongest readings' tags × lateral positions across every lane × both directions of
/// travel (or the compass's) [× speeds without a wheel]; without a road: a square grid around
/// those tags × eight headings. The bank scores them by the RSSI likelihood of the readings
/// that follow (TightFilter::log_likelihood) and commits when one dominates.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "tagnav/estimators/tight.hpp"

namespace tagnav::geo {
class Road;
}
namespace tagnav::site {
class TagDatabase;
}

namespace tagnav::estimators::tight {

/// A reading of the gathering window: the tag position and the law-implied distance.
struct SeedReading {
  Eigen::Vector3d p_tag_enu = Eigen::Vector3d::Zero();
  double implied_distance_m = 0.0;
};

/// One seed per tag read in the window (in the order first read), its distance the upper
/// median of that tag's readings' implied distances (for two readings the larger: a single
/// too-strong reading, one antenna's multipath spike, does not make a far tag look near).
[[nodiscard]] std::vector<SeedReading> per_tag_median(const std::vector<SeedReading>& readings);

/// What the other sensors say at the start.
struct StartPriors {
  std::optional<double> wheel_speed_mps;
  std::optional<double> compass_yaw_rad;
};

/// One hypothesis on [pe, pn, v, ψ] with its covariance.
struct StartHypothesis {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
};

/// The hypotheses (empty without seed readings). At most options.max_hypotheses: the
/// station / grid step is widened to fit.
[[nodiscard]] std::vector<StartHypothesis> lay_hypotheses(
    const geo::Road* road, const site::TagDatabase& tags, const std::vector<SeedReading>& seeds,
    const StartPriors& priors, const TightOptions::Start& options, double max_range_m);

}  // namespace tagnav::estimators::tight
