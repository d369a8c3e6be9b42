#include "tagnav/geo/road.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road_builder.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::geo {
namespace {

constexpr double kPi = std::numbers::pi;
// Straight and sloped roads are exact up to round-off over a few hundred operations.
constexpr double kExactTol = 1e-9;

RoadSpec three_lane_straight() {
  // 100 m east, 3 lanes of 3.5 m: boundaries at -5.25, -1.75, 1.75, 5.25.
  return RoadSpec{{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 0, 0)}, {3.5, 3.5, 3.5}, 0.0};
}

TEST(RoadSpec, WidthIsTheSumOfLaneWidths) {
  EXPECT_DOUBLE_EQ(three_lane_straight().width_m(), 10.5);
  EXPECT_DOUBLE_EQ((RoadSpec{{}, {2.5, 3.0}, 0.0}).width_m(), 5.5);
}

TEST(Road, StraightRoadProjectsAnalytically) {
  const Road road(three_lane_straight());
  EXPECT_NEAR(road.length_m(), 100.0, kExactTol);
  const RoadCoordinates rc = road.project(Eigen::Vector3d(37.5, 2.0, 1.25));
  EXPECT_NEAR(rc.station_m, 37.5, kExactTol);
  EXPECT_NEAR(rc.offset_m, 2.0, kExactTol);  // north of an eastbound road is left
  EXPECT_NEAR(rc.height_m, 1.25, kExactTol);
  EXPECT_NEAR(road.project(Eigen::Vector3d(10.0, -3.0, 0.0)).offset_m, -3.0, kExactTol);
  EXPECT_NEAR(road.heading_at(50.0), 0.0, kExactTol);
  EXPECT_NEAR(road.gradient_at(50.0), 0.0, kExactTol);
  EXPECT_NEAR(road.curvature_at(50.0), 0.0, kExactTol);
  EXPECT_TRUE(road.tangent_at(50.0).isApprox(Eigen::Vector3d::UnitX(), kExactTol));
  EXPECT_TRUE(road.normal_at(50.0).isApprox(Eigen::Vector3d::UnitY(), kExactTol));
}

TEST(Road, EndSegmentsAreExtendedBeforeTheStartAndAfterTheEnd) {
  const Road road(three_lane_straight());
  const RoadCoordinates before = road.project(Eigen::Vector3d(-4.0, 1.0, 0.0));
  EXPECT_NEAR(before.station_m, -4.0, kExactTol);
  EXPECT_NEAR(before.offset_m, 1.0, kExactTol);
  const RoadCoordinates after = road.project(Eigen::Vector3d(107.0, -1.0, 0.0));
  EXPECT_NEAR(after.station_m, 107.0, kExactTol);
  EXPECT_NEAR(after.offset_m, -1.0, kExactTol);
  EXPECT_TRUE(road.point_at(-4.0, 1.0).isApprox(Eigen::Vector3d(-4.0, 1.0, 0.0), kExactTol));
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(-4.0, 0.0, 0.0)), -1);  // not on the road yet
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(107.0, 0.0, 0.0)), -1);
}

TEST(Road, BoundariesAndLaneCentresFollowTheConventions) {
  const Road road(three_lane_straight());
  ASSERT_EQ(road.lane_count(), 3);
  EXPECT_DOUBLE_EQ(road.boundary_offset_m(0), -5.25);  // right edge
  EXPECT_DOUBLE_EQ(road.boundary_offset_m(1), -1.75);
  EXPECT_DOUBLE_EQ(road.boundary_offset_m(2), 1.75);
  EXPECT_DOUBLE_EQ(road.boundary_offset_m(3), 5.25);  // left edge
  EXPECT_DOUBLE_EQ(road.lane_centre_offset_m(0), -3.5);
  EXPECT_DOUBLE_EQ(road.lane_centre_offset_m(1), 0.0);
  EXPECT_DOUBLE_EQ(road.lane_centre_offset_m(2), 3.5);
  EXPECT_THROW((void)road.boundary_offset_m(4), InternalError);
  EXPECT_THROW((void)road.lane_centre_offset_m(-1), InternalError);
}

TEST(Road, LaneIndexAtAndAroundBoundaries) {
  const Road road(three_lane_straight());
  constexpr double kEps = 1e-9;
  EXPECT_EQ(road.lane_at_offset(-5.25 - kEps), -1);  // just off the right edge
  EXPECT_EQ(road.lane_at_offset(-5.25), 0);          // the right edge belongs to lane 0
  EXPECT_EQ(road.lane_at_offset(-1.75 - kEps), 0);
  EXPECT_EQ(road.lane_at_offset(-1.75), 1);  // an inner boundary belongs to the lane on its left
  EXPECT_EQ(road.lane_at_offset(1.75 - kEps), 1);
  EXPECT_EQ(road.lane_at_offset(1.75), 2);
  EXPECT_EQ(road.lane_at_offset(5.25), 2);  // the left edge belongs to the leftmost lane
  EXPECT_EQ(road.lane_at_offset(5.25 + kEps), -1);
  EXPECT_EQ(road.lane_at_offset(std::nan("")), -1);
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(50.0, -3.5, 0.0)), 0);
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(50.0, 0.3, 1.0)), 1);
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(50.0, 4.0, 0.0)), 2);
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(50.0, 6.0, 0.0)), -1);
}

TEST(Road, SlopedRoadStationIsThreeDimensionalArcLength) {
  // A 3-4-5 slope: 40 m east rising 30 m, so station runs 5/4 as fast as east.
  const Road road(
      RoadSpec{{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(40, 0, 30)}, {3.0, 3.0}, 0.0});
  EXPECT_NEAR(road.length_m(), 50.0, kExactTol);
  EXPECT_NEAR(road.gradient_at(10.0), 0.75, kExactTol);
  EXPECT_TRUE(road.tangent_at(10.0).isApprox(Eigen::Vector3d(0.8, 0.0, 0.6), kExactTol));
  // 20 m east is half way: station 25 m, surface height 15 m; the point is 2 m above it.
  const RoadCoordinates rc = road.project(Eigen::Vector3d(20.0, -1.5, 17.0));
  EXPECT_NEAR(rc.station_m, 25.0, kExactTol);
  EXPECT_NEAR(rc.offset_m, -1.5, kExactTol);
  EXPECT_NEAR(rc.height_m, 2.0, kExactTol);
  EXPECT_TRUE(
      road.point_at(25.0, -1.5, 2.0).isApprox(Eigen::Vector3d(20.0, -1.5, 17.0), kExactTol));
  EXPECT_EQ(road.lane_at(Eigen::Vector3d(20.0, -1.5, 17.0)), 0);
}

TEST(Road, BuiltSlopedRoadMatchesTheGradient) {
  constexpr double kGrade = 0.05;  // 5 % over 200 m plan
  const Road road(make_straight_road(200.0, {3.5, 3.5}, kGrade, 0.5));
  EXPECT_NEAR(road.length_m(), 200.0 * std::sqrt(1.0 + kGrade * kGrade), kExactTol);
  const double s = 80.0 * std::sqrt(1.0 + kGrade * kGrade);
  const RoadCoordinates rc = road.project(Eigen::Vector3d(80.0, 1.0, 80.0 * kGrade + 0.5));
  EXPECT_NEAR(rc.station_m, s, kExactTol);
  EXPECT_NEAR(rc.offset_m, 1.0, kExactTol);
  EXPECT_NEAR(rc.height_m, 0.5, kExactTol);
  EXPECT_NEAR(road.gradient_at(s), kGrade, kExactTol);
}

// Circle of radius R about c = (0, R): a left turn from the origin heading east.
class CircleRoad : public ::testing::Test {
 protected:
  static constexpr double kRadius = 20.0;
  static constexpr double kStep = 0.5;
  // The polyline chords sit inside the circle by at most the sagitta step^2 / (8 R); offsets
  // are measured from the chords, so they carry that error, scaled by (R + o) / R at most.
  static constexpr double kSagitta = kStep * kStep / (8.0 * kRadius);
  const Road road_{make_arc_road(kRadius, kPi, {3.0, 3.0}, 0.0, kStep)};
  const Eigen::Vector2d centre_{0.0, kRadius};
};

TEST_F(CircleRoad, OffsetIsRadiusMinusDistanceToCentre) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0.05, kPi - 0.05);
  std::uniform_real_distribution<double> offset(-3.0, 3.0);
  const double chord_to_arc = road_.length_m() / (kRadius * kPi);  // polyline is slightly shorter
  for (int i = 0; i < 200; ++i) {
    const double phi = angle(rng);  // angle travelled along the circle
    const double o = offset(rng);
    const double rho = kRadius - o;  // + offset = left = towards the centre
    const Eigen::Vector3d p(centre_.x() + rho * std::sin(phi), centre_.y() - rho * std::cos(phi),
                            0.0);
    const RoadCoordinates rc = road_.project(p);
    const double expected_offset = kRadius - (p.head<2>() - centre_).norm();
    EXPECT_NEAR(rc.offset_m, expected_offset, kSagitta * (1.0 + 3.0 / kRadius) + kExactTol);
    // Normal-interpolated projection maps each radius to one station, whatever the offset:
    // station is the chord-scaled arc length up to the within-segment parameterisation error.
    EXPECT_NEAR(rc.station_m, kRadius * phi * chord_to_arc, 1e-4) << "phi " << phi;
    EXPECT_NEAR(math::angle_difference(road_.heading_at(rc.station_m), phi), 0.0, 1e-3);
  }
}

TEST_F(CircleRoad, ProjectionAndPointAtAreInverse) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> station(0.0, road_.length_m());
  std::uniform_real_distribution<double> offset(-4.0, 4.0);
  std::uniform_real_distribution<double> height(-1.0, 3.0);
  for (int i = 0; i < 500; ++i) {
    const double s = station(rng), o = offset(rng), h = height(rng);
    const RoadCoordinates rc = road_.project(road_.point_at(s, o, h));
    EXPECT_NEAR(rc.station_m, s, kExactTol);
    EXPECT_NEAR(rc.offset_m, o, kExactTol);
    EXPECT_NEAR(rc.height_m, h, kExactTol);
  }
}

TEST_F(CircleRoad, CurvatureIsOneOverRadiusAndLeftPositive) {
  // Discrete curvature of the chords: (theta / chord) = (1/R) (theta/2) / sin(theta/2).
  EXPECT_NEAR(road_.curvature_at(10.0), 1.0 / kRadius, 1e-5);
  const Road right(make_arc_road(kRadius, -kPi / 2.0, {3.0}, 0.0, kStep));
  EXPECT_NEAR(right.curvature_at(5.0), -1.0 / kRadius, 1e-5);
  // A right turn from east ends heading south. The end vertices of a sampled curve extrapolate
  // the circle through the three end points, so the end headings are exact like the interior.
  const double chord_turn = (kPi / 2.0) / std::ceil(kRadius * kPi / 2.0 / kStep);
  EXPECT_NEAR(right.heading_at(right.length_m()), -kPi / 2.0, kExactTol);
  EXPECT_NEAR(right.heading_at(0.0), 0.0, kExactTol);
  EXPECT_NEAR(right.heading_at(right.vertex_station_m(1)), -chord_turn, kExactTol);
}

// An S-curve of R = 25 m with clothoid transitions, two 3.5 m lanes.
RoadShapeOptions winding_shape() {
  RoadShapeOptions shape;
  shape.shape = RoadShape::kSCurve;
  shape.entry_length_m = 30.0;
  shape.exit_length_m = 30.0;
  shape.radius_m = 25.0;
  shape.turn_deg = 120.0;
  shape.transition_length_m = 10.0;
  shape.lane_widths_m = {3.5, 3.5};
  return shape;
}

TEST(Road, GridProjectionAgreesWithBruteForceOnAWindingRoad) {
  const RoadShapeOptions shape = winding_shape();
  const Road road(make_road_spec(shape));
  // The foot point lies on the centreline, so the projected distance sqrt(o^2 + h^2) is never
  // below the true (brute-force) distance to the polyline; it exceeds it only by the fan's
  // tilt from the segment normal (at most half a sample's turn, step / (2 R)).
  const double max_tilt = 0.5 / (2.0 * shape.radius_m);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> station(0.0, road.length_m());
  std::uniform_real_distribution<double> scatter(-12.0, 12.0);
  int near_road = 0;
  for (int i = 0; i < 300; ++i) {
    // Points scattered around the road, a few far from it (linear-scan path of project()).
    const double spread = i % 10 == 0 ? 10.0 : 1.0;
    const Eigen::Vector3d p =
        road.point_at(station(rng), 0.0) +
        spread * Eigen::Vector3d(scatter(rng), scatter(rng), 0.1 * scatter(rng));
    double brute = std::numeric_limits<double>::infinity();
    const auto& c = road.spec().centreline;
    for (std::size_t k = 0; k + 1 < c.size(); ++k) {
      const Eigen::Vector3d d = c[k + 1] - c[k];
      const double t = std::clamp((p - c[k]).dot(d) / d.squaredNorm(), 0.0, 1.0);
      brute = std::min(brute, (p - (c[k] + t * d)).norm());
    }
    const RoadCoordinates rc = road.project(p);
    const double projected = std::hypot(rc.offset_m, rc.height_m);
    if (brute > 0.5 * shape.radius_m) continue;  // far inside a bend the fans may cross
    EXPECT_TRUE(road.point_at(rc.station_m, rc.offset_m, rc.height_m).isApprox(p, kExactTol));
    if (rc.station_m < 0.0 || rc.station_m > road.length_m()) continue;  // extended ends
    EXPECT_GE(projected, brute - kExactTol);
    ++near_road;
    EXPECT_LE(projected, brute / std::cos(max_tilt) + kExactTol) << p.transpose();
  }
  EXPECT_GT(near_road, 200);  // the sample really exercised the road
}

// Points more than 8 grid cells outside the road's bounding box take the ring search from the
// box's nearest cell: the same foot (segment, parameter, hence every coordinate) as the
// linear scan over all segments, bit for bit.
void expect_far_points_match_linear_scan(const Road& road, unsigned seed) {
  const auto& c = road.spec().centreline;
  Eigen::Vector2d lo = c.front().head<2>();
  Eigen::Vector2d hi = lo;
  for (const auto& v : c) {
    lo = lo.cwiseMin(v.head<2>());
    hi = hi.cwiseMax(v.head<2>());
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> outside(100.0, 2500.0);  // beyond the 8-cell margin
  std::uniform_real_distribution<double> height(-5.0, 5.0);
  for (int i = 0; i < 400; ++i) {
    // A point of the box pushed out through one of its sides, or out of a corner.
    Eigen::Vector2d p(lo.x() + unit(rng) * (hi.x() - lo.x()),
                      lo.y() + unit(rng) * (hi.y() - lo.y()));
    const int side = i % 5;
    if (side == 0 || side == 4) p.x() = hi.x() + outside(rng);
    if (side == 1) p.x() = lo.x() - outside(rng);
    if (side == 2 || side == 4) p.y() = hi.y() + outside(rng);
    if (side == 3) p.y() = lo.y() - outside(rng);
    const Eigen::Vector3d q(p.x(), p.y(), height(rng));
    ASSERT_FALSE(road.near_centreline_box(q, 32.0));
    const RoadCoordinates fast = road.project(q);
    const RoadCoordinates linear = road.project_linear(q);
    EXPECT_EQ(fast.segment, linear.segment) << q.transpose();
    EXPECT_EQ(fast.station_m, linear.station_m) << q.transpose();
    EXPECT_EQ(fast.offset_m, linear.offset_m) << q.transpose();
    EXPECT_EQ(fast.height_m, linear.height_m) << q.transpose();
  }
}

TEST(Road, FarPointsProjectAsTheLinearScanDoes) {
  // A long straight road sampled every metre (the 1-hour benchmark drive's road) ...
  RoadSpec straight;
  for (int i = 0; i <= 2000; ++i) straight.centreline.emplace_back(i, 0.0, 0.01 * i);
  straight.lane_widths_m = {3.0, 3.0};
  expect_far_points_match_linear_scan(Road(straight), 5);
  // ... and a winding one, where many fans contain a far point.
  expect_far_points_match_linear_scan(Road(make_road_spec(winding_shape())), 6);
  const Road circle(make_arc_road(40.0, 1.5 * kPi, {3.0}, 0.0, 1.0));
  expect_far_points_match_linear_scan(circle, 7);
}

TEST(Road, RoadPassingOverItselfProjectsOntoTheNearerLevel) {
  // East 40 m, a 270 degree left loop of R = 10 m about (40, 10), then south through (30, 0):
  // the last straight crosses the first at (30, 0), 6.7 m higher (10 % gradient throughout).
  constexpr double kGrade = 0.1;
  RoadBuilder builder;
  builder.straight(40.0, kGrade).arc(10.0, 1.5 * kPi, kGrade).straight(30.0, kGrade);
  const Road road(builder.build({3.5, 3.5}));
  const double stretch = std::sqrt(1.0 + kGrade * kGrade);  // station per plan metre
  const double z_low = 30.0 * kGrade;
  const double plan_high = 40.0 + 10.0 * 1.5 * kPi + 10.0;
  const double z_high = plan_high * kGrade;

  const RoadCoordinates low = road.project(Eigen::Vector3d(30.0, 0.0, z_low + 0.5));
  EXPECT_NEAR(low.station_m, 30.0 * stretch, 1e-6);
  EXPECT_NEAR(low.height_m, 0.5, 1e-6);
  EXPECT_NEAR(low.offset_m, 0.0, 1e-6);
  const RoadCoordinates high = road.project(Eigen::Vector3d(30.0, 0.0, z_high + 0.5));
  // The loop's chords make the polyline slightly shorter than the arc (relative theta^2 / 24).
  EXPECT_NEAR(high.station_m, road.length_m() - 20.0 * stretch, 1e-9);
  EXPECT_NEAR(high.height_m, 0.5, 1e-6);
  EXPECT_NEAR(std::abs(road.heading_at(high.station_m)), kPi / 2.0, 1e-9);
}

TEST(Road, PointsBeyondTheCentreOfABendStillGetAFootOnTheRoad) {
  // Semicircle of R = 10 m about (0, 10). Far inside the bend the fans of several segments
  // cross; whatever foot is chosen lies on the centreline, so its distance is never below the
  // true distance to the polyline. (Points with x < 0 lie beyond the end normal, on the
  // extended end segment, and are excluded.)
  const Road road(make_arc_road(10.0, kPi, {3.0}, 0.0, 0.5));
  const auto& c = road.spec().centreline;
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(1.0, 10.0, 0.0), Eigen::Vector3d(0.5, 10.0, 0.0),
        Eigen::Vector3d(2.0, 13.0, 0.0), Eigen::Vector3d(3.0, 8.0, 2.0)}) {
    const RoadCoordinates rc = road.project(p);
    ASSERT_TRUE(std::isfinite(rc.station_m) && std::isfinite(rc.offset_m)) << p.transpose();
    EXPECT_GE(rc.station_m, 0.0);
    EXPECT_LE(rc.station_m, road.length_m());
    double brute = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k + 1 < c.size(); ++k) {
      const Eigen::Vector3d d = c[k + 1] - c[k];
      const double t = std::clamp((p - c[k]).dot(d) / d.squaredNorm(), 0.0, 1.0);
      brute = std::min(brute, (p - (c[k] + t * d)).norm());
    }
    EXPECT_GE(std::hypot(rc.offset_m, rc.height_m), brute - kExactTol) << p.transpose();
    EXPECT_LE(std::hypot(rc.offset_m, rc.height_m), 10.0 + 3.0)
        << p.transpose();  // within R + |p - c|
  }
}

TEST(Road, EndsOfASampledCurveExtrapolateItAndCoarseKinksDoNot) {
  // Arc of R = 20 m: beyond the start the road continues along the exact tangent (east).
  const Road arc(make_arc_road(20.0, kPi / 2.0, {3.0}, 0.0, 0.5));
  const RoadCoordinates before = arc.project(Eigen::Vector3d(-5.0, 1.0, 0.0));
  EXPECT_NEAR(before.station_m, -5.0, kExactTol);
  EXPECT_NEAR(before.offset_m, 1.0, kExactTol);
  EXPECT_TRUE(arc.point_at(-5.0, 1.0).isApprox(Eigen::Vector3d(-5.0, 1.0, 0.0), kExactTol));
  // Beyond the end (heading north at (20, 20)) it continues north.
  const RoadCoordinates after = arc.project(Eigen::Vector3d(21.0, 26.0, 0.5));
  EXPECT_NEAR(after.station_m, arc.length_m() + 6.0, kExactTol);
  EXPECT_NEAR(after.offset_m, -1.0, kExactTol);
  EXPECT_NEAR(after.height_m, 0.5, kExactTol);
  // A coarse polyline with a 30 degree kink keeps its end chords' headings.
  const Road kinked(
      RoadSpec{{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 0, 0),
                Eigen::Vector3d(10 + 10 * std::cos(kPi / 6), 10 * std::sin(kPi / 6), 0)},
               {3.0},
               0.0});
  EXPECT_NEAR(kinked.heading_at(0.0), 0.0, kExactTol);
  EXPECT_NEAR(kinked.heading_at(kinked.length_m()), kPi / 6.0, kExactTol);
  EXPECT_NEAR(kinked.heading_at(10.0), kPi / 12.0, kExactTol);  // the bisector at the kink
}

TEST(Road, RejectsInvalidSpecsNamingTheField) {
  auto expect_field = [](RoadSpec spec, const std::string& field) {
    try {
      const Road road(std::move(spec));
      ADD_FAILURE() << "accepted a spec with a bad " << field;
    } catch (const Error& error) {
      EXPECT_EQ(error.where().field, field) << error.what();
    }
  };
  const Eigen::Vector3d a(0, 0, 0), b(10, 0, 0), c(10, 10, 0);
  expect_field(RoadSpec{{a}, {3.0}, 0.0}, "road.centreline");
  expect_field(RoadSpec{{a, a, b}, {3.0}, 0.0}, "road.centreline[1]");
  expect_field(RoadSpec{{a, Eigen::Vector3d(0, 0, 5)}, {3.0}, 0.0},
               "road.centreline[1]");  // vertical
  expect_field(RoadSpec{{a, b, Eigen::Vector3d(0, 0.1, 0)}, {3.0}, 0.0},
               "road.centreline[1]");  // U-turn
  expect_field(RoadSpec{{a, Eigen::Vector3d(std::nan(""), 0, 0)}, {3.0}, 0.0},
               "road.centreline[1]");
  expect_field(RoadSpec{{a, b}, {}, 0.0}, "road.lane_widths_m");
  expect_field(RoadSpec{{a, b}, {3.0, 0.0}, 0.0}, "road.lane_widths_m[1]");
  expect_field(RoadSpec{{a, b}, {-3.0}, 0.0}, "road.lane_widths_m[0]");
  expect_field(RoadSpec{{a, b}, {3.0}, -1.0}, "road.height_m");
  expect_field(RoadSpec{{a, b, c}, {3.0}, 0.0}, "road.centreline[1]");  // a 90 degree kink
  EXPECT_NO_THROW(Road(RoadSpec{{a, b, Eigen::Vector3d(15, 8, 0)}, {3.0}, 0.0}));  // ~58 degrees
}

}  // namespace
}  // namespace tagnav::geo
