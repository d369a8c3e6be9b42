#include "tagnav/estimators/lane_recognition.hpp"

#include <algorithm>
#include <cmath>

#include "tagnav/geo/road.hpp"

namespace tagnav::estimators {
namespace {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// The edges' largest distance from the centreline [m].
double widest_edge_m(const geo::Road& road) {
  return std::max(std::abs(road.boundary_offset_m(0)),
                  std::abs(road.boundary_offset_m(road.lane_count())));
}

// Lane of a projected position (the part of recognise_lane after the projection).
LaneRecognition lane_of(const geo::Road& road, const geo::RoadCoordinates& coordinates,
                        double lateral_sigma_m, const LaneRecognitionOptions& options) {
  LaneRecognition result;
  result.station_m = coordinates.station_m;
  result.offset_m = coordinates.offset_m;
  if (coordinates.station_m < -options.max_station_overrun_m ||
      coordinates.station_m > road.length_m() + options.max_station_overrun_m) {
    return result;
  }
  const double right_edge = road.boundary_offset_m(0);
  const double left_edge = road.boundary_offset_m(road.lane_count());
  if (coordinates.offset_m < right_edge - options.max_offroad_m ||
      coordinates.offset_m > left_edge + options.max_offroad_m) {
    return result;  // not on this road: no map matching
  }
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

// Whether p is certainly farther than max_offroad_m beyond the road edges (no projection).
bool far_off_road(const geo::Road& road, const Eigen::Vector3d& p_enu,
                  const LaneRecognitionOptions& options) {
  return !road.near_centreline_box(p_enu, widest_edge_m(road) + options.max_offroad_m);
}

}  // namespace

LaneRecognition recognise_lane(const geo::Road& road, const Eigen::Vector3d& p_enu,
                               double lateral_sigma_m, const LaneRecognitionOptions& options) {
  if (!p_enu.allFinite() || far_off_road(road, p_enu, options)) return {};
  return lane_of(road, road.project(p_enu), lateral_sigma_m, options);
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
    if (!estimate.position.allFinite() || far_off_road(road, estimate.position, options)) {
      estimate.lane = -1;
      estimate.lane_prob = 0.0;
      continue;
    }
    const geo::RoadCoordinates coordinates = road.project(estimate.position);
    double sigma = options.default_lateral_sigma_m;
    if (estimate.has_covariance && estimate.covariance.allFinite()) {
      sigma = lateral_sigma(road, coordinates.station_m, estimate.covariance);
    }
    const LaneRecognition lane = lane_of(road, coordinates, sigma, options);
    estimate.lane = lane.lane;
    estimate.lane_prob = lane.lane >= 0 ? lane.probability : 0.0;
  }
}

}  // namespace tagnav::estimators
