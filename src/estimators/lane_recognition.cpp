#include "tagnav/estimators/lane_recognition.hpp"

#include <algorithm>
#include <cmath>

#include "tagnav/geo/road.hpp"

namespace tagnav::estimators {
namespace {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

}  // namespace

LaneRecognition recognise_lane(const geo::Road& road, const Eigen::Vector3d& p_enu,
                               double lateral_sigma_m, const LaneRecognitionOptions& options) {
  LaneRecognition result;
  if (!p_enu.allFinite()) return result;
  const geo::RoadCoordinates coordinates = road.project(p_enu);
  result.station_m = coordinates.station_m;
  result.offset_m = coordinates.offset_m;
  if (coordinates.station_m < -options.max_station_overrun_m ||
      coordinates.station_m > road.length_m() + options.max_station_overrun_m) {
    return result;
  }
  const double right_edge = road.boundary_offset_m(0);
  const double left_edge = road.boundary_offset_m(road.lane_count());
  double offset = coordinates.offset_m;
  if (options.clamp_to_road) offset = std::clamp(offset, right_edge, left_edge);
  result.lane = road.lane_at_offset(offset);
  if (result.lane < 0) return result;
  if (!(lateral_sigma_m > 0.0)) {
    result.probability = 1.0;
    return result;
  }
  // Mass of N(offset, sigma^2) between the lane's boundaries; the edge lanes extend to
  // infinity when clamping, as a car beyond an edge is taken to be in the edge lane.
  double low = road.boundary_offset_m(result.lane);
  double high = road.boundary_offset_m(result.lane + 1);
  if (options.clamp_to_road && result.lane == 0) low = -INFINITY;
  if (options.clamp_to_road && result.lane == road.lane_count() - 1) high = INFINITY;
  const double unclamped = coordinates.offset_m;
  result.probability = std::clamp(normal_cdf((high - unclamped) / lateral_sigma_m) -
                                      normal_cdf((low - unclamped) / lateral_sigma_m),
                                  0.0, 1.0);
  return result;
}

double lateral_sigma(const geo::Road& road, double station_m, const Eigen::Matrix2d& covariance) {
  const Eigen::Vector3d tangent = road.tangent_at(station_m);
  Eigen::Vector2d normal(-tangent.y(), tangent.x());  // left of travel
  if (normal.norm() == 0.0) return 0.0;
  normal.normalize();
  const double variance = normal.dot(covariance * normal);
  return variance > 0.0 ? std::sqrt(variance) : 0.0;
}

void apply_lane_recognition(const geo::Road& road, std::vector<Estimate>& estimates,
                            const LaneRecognitionOptions& options, bool overwrite) {
  for (Estimate& estimate : estimates) {
    if (!overwrite && estimate.lane >= 0) continue;
    double sigma = options.default_lateral_sigma_m;
    if (estimate.has_covariance && estimate.covariance.allFinite()) {
      const geo::RoadCoordinates coordinates = road.project(estimate.position);
      sigma = lateral_sigma(road, coordinates.station_m, estimate.covariance);
    }
    const LaneRecognition lane = recognise_lane(road, estimate.position, sigma, options);
    estimate.lane = lane.lane;
    estimate.lane_prob = lane.lane >= 0 ? lane.probability : 0.0;
  }
}

}  // namespace tagnav::estimators
