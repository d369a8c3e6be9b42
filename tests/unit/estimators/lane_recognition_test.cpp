#include "tagnav/estimators/lane_recognition.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "tagnav/geo/road.hpp"

namespace tagnav::estimators {
namespace {

// A straight two-lane road east along y = 0, 200 m long, lanes 3.5 m wide: the edges lie at
// offsets boundary_offset_m(0) (right) and boundary_offset_m(2) (left).
geo::Road two_lane_road() {
  geo::RoadSpec spec;
  for (int i = 0; i <= 20; ++i) spec.centreline.emplace_back(10.0 * i, 0.0, 0.0);
  spec.lane_widths_m = {3.5, 3.5};
  return geo::Road(spec);
}

// Left of travel is +y on an eastbound road.
Eigen::Vector3d at_offset(const geo::Road& road, double station_m, double offset_m) {
  return road.point_at(station_m, offset_m);
}

TEST(LaneRecognition, LaneCentresAreRecognisedWithCertainty) {
  const geo::Road road = two_lane_road();
  for (int lane = 0; lane < 2; ++lane) {
    const LaneRecognition r =
        recognise_lane(road, at_offset(road, 50.0, road.lane_centre_offset_m(lane)));
    EXPECT_EQ(r.lane, lane);
    EXPECT_DOUBLE_EQ(r.probability, 1.0);
    EXPECT_NEAR(r.station_m, 50.0, 1e-9);
  }
}

TEST(LaneRecognition, MapMatchingSnapsNearOffRoadPositionsButNotFarOnes) {
  const geo::Road road = two_lane_road();
  LaneRecognitionOptions options;  // clamp_to_road, max_offroad_m = 10 m
  const double right = road.boundary_offset_m(0);
  const double left = road.boundary_offset_m(2);
  EXPECT_EQ(recognise_lane(road, at_offset(road, 80.0, right - 9.9), 0.0, options).lane, 0);
  EXPECT_EQ(recognise_lane(road, at_offset(road, 80.0, left + 9.9), 0.0, options).lane, 1);
  EXPECT_EQ(recognise_lane(road, at_offset(road, 80.0, right - 10.1), 0.0, options).lane, -1);
  EXPECT_EQ(recognise_lane(road, at_offset(road, 80.0, left + 10.1), 0.0, options).lane, -1);
  // Kilometres away (a drifting dead-reckoned track): no lane, without projecting.
  EXPECT_EQ(recognise_lane(road, Eigen::Vector3d(3000.0, -2500.0, 0.0), 0.0, options).lane, -1);
  options.clamp_to_road = false;
  EXPECT_EQ(recognise_lane(road, at_offset(road, 80.0, right - 1.0), 0.0, options).lane, -1);
}

TEST(LaneRecognition, ProbabilityIsTheGaussianMassInsideTheLane) {
  const geo::Road road = two_lane_road();
  // On the boundary between the lanes with sigma 1 m: half the mass on either side.
  const double middle = road.boundary_offset_m(1);
  const LaneRecognition r = recognise_lane(road, at_offset(road, 30.0, middle + 1e-9), 1.0);
  EXPECT_EQ(r.lane, 1);
  EXPECT_NEAR(r.probability, 0.5, 1e-6);
}

TEST(LaneRecognition, AppliedToEstimatesUsesTheirCovarianceAndMarksFarOnesNone) {
  const geo::Road road = two_lane_road();
  std::vector<Estimate> estimates(3);
  estimates[0].position = at_offset(road, 20.0, road.lane_centre_offset_m(0));
  estimates[0].has_covariance = true;
  estimates[0].covariance = Eigen::Matrix2d::Identity() * 4.0;  // 2 m lateral sigma
  estimates[1].position = at_offset(road, 40.0, road.lane_centre_offset_m(1));
  estimates[2].position = Eigen::Vector3d(-5000.0, 7000.0, 0.0);
  estimates[2].lane = 1;  // overwritten: the position is far off the road
  apply_lane_recognition(road, estimates, {}, /*overwrite=*/true);
  EXPECT_EQ(estimates[0].lane, 0);
  // Lane 0 extends to -inf (clamping); its left boundary is 1.75 m = 0.875 sigma away.
  EXPECT_NEAR(estimates[0].lane_prob, 0.8092, 1e-3);
  EXPECT_EQ(estimates[1].lane, 1);
  EXPECT_DOUBLE_EQ(estimates[1].lane_prob, 1.0);
  EXPECT_EQ(estimates[2].lane, -1);
  EXPECT_DOUBLE_EQ(estimates[2].lane_prob, 0.0);
}

}  // namespace
}  // namespace tagnav::estimators
