#pragma once
/// \file
/// Lane recognition for every estimator (T's purpose; SPEC §4.3 "lane recognition"): the
/// estimated position is map-matched to the road (geo::Road::project) and the lane is the one
/// containing the lateral offset (geo::Road::lane_at_offset). With a lateral uncertainty the
/// confidence is the Gaussian probability mass of that lane. docs/methods/lane-recognition.md.

#include <Eigen/Core>
#include <vector>

#include "tagnav/estimators/estimator.hpp"

namespace tagnav::geo {
class Road;
}

namespace tagnav::estimators {

/// Options of the lane recognition.
struct LaneRecognitionOptions {
  /// Map matching: an offset beyond a road edge is snapped onto that edge (the car is on the
  /// road), so it gets the edge lane; false: off-road positions get lane -1.
  bool clamp_to_road = true;
  /// Map matching stops here: a position more than this beyond a road edge is not on this
  /// road and gets lane -1 even when clamping [m], > 0. It also spares the projection of
  /// positions far from the road (a drifting dead-reckoned track), which costs a linear scan
  /// over the road's segments there.
  double max_offroad_m = 10.0;
  /// Positions whose foot point lies beyond the centreline ends by more than this get lane -1
  /// (not on this road) [m], >= 0.
  double max_station_overrun_m = 0.0;
  /// Lateral 1-sigma used when an estimate has no covariance [m], >= 0; 0 = crisp (prob 1).
  double default_lateral_sigma_m = 0.0;
};

/// One recognised lane.
struct LaneRecognition {
  int lane = -1;             ///< lane index (0 = rightmost), -1 = none
  double probability = 0.0;  ///< P(true lateral offset inside `lane`) in [0, 1]
  double station_m = 0.0;    ///< map-matched along-track position [m]
  double offset_m = 0.0;     ///< lateral offset, + left of travel [m] (not clamped)
};

/// Lane of an ENU position; `lateral_sigma_m` > 0 gives a Gaussian probability of the lane,
/// 0 gives probability 1 whenever a lane is found.
[[nodiscard]] LaneRecognition recognise_lane(const geo::Road& road, const Eigen::Vector3d& p_enu,
                                             double lateral_sigma_m = 0.0,
                                             const LaneRecognitionOptions& options = {});

/// Lateral 1-sigma [m] of a horizontal covariance along the road normal at `station_m`.
[[nodiscard]] double lateral_sigma(const geo::Road& road, double station_m,
                                   const Eigen::Matrix2d& covariance);

/// Sets lane and lane_prob of every estimate from its position (and covariance when it has
/// one). `overwrite` = false keeps lanes an estimator already reported (lane >= 0).
void apply_lane_recognition(const geo::Road& road, std::vector<Estimate>& estimates,
                            const LaneRecognitionOptions& options = {}, bool overwrite = true);

}  // namespace tagnav::estimators
