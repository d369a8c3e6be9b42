#include "tagnav/geo/road_builder.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::geo {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;
// Closed-form vertices (straights, arcs): round-off over a few trigonometric evaluations.
constexpr double kExactTol = 1e-9;

TEST(RoadBuilder, StraightPieceIsSampledAtTheStepWithTheGradient) {
  RoadBuilder builder(Eigen::Vector3d(1.0, 2.0, 3.0), kPi / 2.0, RoadBuilderOptions{0.3});
  builder.straight(10.0, 0.04);
  const RoadSpec spec = builder.build({3.5});
  ASSERT_EQ(spec.centreline.size(), 35u);  // ceil(10 / 0.3) = 34 steps
  EXPECT_TRUE(spec.centreline.back().isApprox(Eigen::Vector3d(1.0, 12.0, 3.4), kExactTol));
  for (std::size_t i = 1; i < spec.centreline.size(); ++i) {
    EXPECT_LE((spec.centreline[i] - spec.centreline[i - 1]).head<2>().norm(), 0.3 + kExactTol);
  }
  EXPECT_NEAR(builder.plan_length_m(), 10.0, kExactTol);
  EXPECT_NEAR(builder.end_heading_rad(), kPi / 2.0, kExactTol);
}

TEST(RoadBuilder, ArcVerticesLieOnTheCircle) {
  constexpr double kRadius = 15.0;
  RoadBuilder builder;                    // origin, heading east
  builder.arc(kRadius, -kPi / 3.0, 0.1);  // right turn: centre at (0, -R)
  const RoadSpec spec = builder.build({3.0, 3.0});
  const Eigen::Vector2d centre(0.0, -kRadius);
  for (const auto& p : spec.centreline)
    EXPECT_NEAR((p.head<2>() - centre).norm(), kRadius, kExactTol);
  const Eigen::Vector3d end(kRadius * std::sin(kPi / 3.0), -kRadius * (1.0 - std::cos(kPi / 3.0)),
                            0.1 * kRadius * kPi / 3.0);
  EXPECT_TRUE(spec.centreline.back().isApprox(end, kExactTol));
  EXPECT_NEAR(builder.end_heading_rad(), -kPi / 3.0, kExactTol);
  EXPECT_NEAR(builder.end_curvature_per_m(), -1.0 / kRadius, kExactTol);
}

TEST(RoadBuilder, ClothoidTurnsByTheMeanCurvatureTimesLength) {
  constexpr double kLength = 20.0, kRadius = 25.0;
  RoadBuilder builder;
  builder.straight(5.0).clothoid(kLength, 1.0 / kRadius);
  EXPECT_NEAR(builder.end_heading_rad(), kLength / (2.0 * kRadius),
              kExactTol);  // integral of kappa
  EXPECT_NEAR(builder.end_curvature_per_m(), 1.0 / kRadius, kExactTol);
  // Reference end point: the clothoid integral by 200 000 midpoint steps (error ~ 1e-10 m).
  Eigen::Vector2d p(5.0, 0.0);
  constexpr int kSteps = 200000;
  for (int i = 0; i < kSteps; ++i) {
    const double s = (i + 0.5) * kLength / kSteps;
    const double psi = s * s / (2.0 * kLength * kRadius);
    p += Eigen::Vector2d(std::cos(psi), std::sin(psi)) * (kLength / kSteps);
  }
  // Simpson with 8 sub-intervals per 0.5 m sample: error far below 1e-8 m here.
  EXPECT_LT((builder.end_point().head<2>() - p).norm(), 1e-8);
}

TEST(RoadBuilder, ClothoidOfConstantCurvatureContinuesTheArc) {
  constexpr double kRadius = 30.0;
  RoadBuilder arcs;
  arcs.arc(kRadius, 0.5).arc(kRadius, 0.5);
  RoadBuilder mixed;
  mixed.arc(kRadius, 0.5).clothoid(kRadius * 0.5, 1.0 / kRadius);
  EXPECT_LT((arcs.end_point() - mixed.end_point()).norm(), 1e-8);  // Simpson integration error
  EXPECT_NEAR(arcs.end_heading_rad(), mixed.end_heading_rad(), kExactTol);
}

TEST(RoadShapes, CornerTurnsNinetyDegrees) {
  RoadShapeOptions options;
  options.shape = RoadShape::kCorner;  // T backstreet: straight + corner, 3.5 m wide
  options.entry_length_m = 20.0;
  options.exit_length_m = 15.0;
  options.radius_m = 6.0;
  options.turn_left = false;
  options.lane_widths_m = {3.5};
  const Road road(make_road_spec(options));
  EXPECT_NEAR(road.heading_at(10.0), 0.0, kExactTol);
  EXPECT_NEAR(road.heading_at(road.length_m() - 1.0), -kPi / 2.0, kExactTol);
  // End point: entry east, quarter circle to the right (centre (20, -6)), exit south.
  EXPECT_TRUE(
      road.spec().centreline.back().isApprox(Eigen::Vector3d(26.0, -6.0 - 15.0, 0.0), kExactTol));
}

TEST(RoadShapes, SCurveEndsParallelAndDisplaced) {
  RoadShapeOptions options;
  options.shape = RoadShape::kSCurve;
  options.entry_length_m = 10.0;
  options.exit_length_m = 10.0;
  options.radius_m = 40.0;
  options.turn_deg = 30.0;
  const Road road(make_road_spec(options));
  const double theta = kPi / 6.0;
  const Eigen::Vector3d end(20.0 + 2.0 * 40.0 * std::sin(theta),
                            2.0 * 40.0 * (1.0 - std::cos(theta)), 0.0);
  EXPECT_TRUE(road.spec().centreline.back().isApprox(end, kExactTol));
  EXPECT_NEAR(road.heading_at(road.length_m()), 0.0, kExactTol);
}

TEST(RoadShapes, TransitionsMakeCurvatureContinuousAndKeepTheTurn) {
  RoadShapeOptions options;
  options.shape = RoadShape::kArc;
  options.radius_m = 20.0;
  options.turn_deg = 90.0;
  options.transition_length_m = 12.0;
  options.gradient = -0.03;
  const RoadSpec spec = make_road_spec(options);
  const Road road(spec);
  EXPECT_NEAR(road.heading_at(road.length_m()), kPi / 2.0, 1e-9);
  // Curvature ramps at 1/(R L) per metre, so one sample (0.5 m) changes it by at most that much
  // plus the discretisation of curvature between neighbouring segments.
  const double max_jump = 0.5 / (20.0 * 12.0) * 1.5;
  for (std::size_t k = 1; k < road.segment_count(); ++k) {
    const double s0 = 0.5 * (road.vertex_station_m(k - 1) + road.vertex_station_m(k));
    const double s1 = 0.5 * (road.vertex_station_m(k) + road.vertex_station_m(k + 1));
    EXPECT_LE(std::abs(road.curvature_at(s1) - road.curvature_at(s0)), max_jump) << k;
  }
  const double plan = 20.0 + 20.0 + 20.0 * (kPi / 2.0 - 12.0 / 20.0) + 2.0 * 12.0;
  EXPECT_NEAR(spec.centreline.back().z(), -0.03 * plan, 1e-9);
}

TEST(RoadShapes, NamesParseAndPrint) {
  for (const RoadShape shape : {RoadShape::kStraight, RoadShape::kArc, RoadShape::kCorner,
                                RoadShape::kSCurve, RoadShape::kStraightThenCurve}) {
    EXPECT_EQ(parse_road_shape(to_string(shape)), shape);
  }
  EXPECT_EQ(parse_road_shape("comprehensive"), RoadShape::kStraightThenCurve);
  try {
    (void)parse_road_shape("zigzag", "scenario.road.shape");
    FAIL();
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "scenario.road.shape");
    EXPECT_THAT(error.what(), HasSubstr("zigzag"));
  }
}

TEST(RoadShapes, InvalidOptionsAreErrorsNamingTheOption) {
  auto field_of = [](const RoadShapeOptions& options) -> std::string {
    try {
      (void)make_road_spec(options);
    } catch (const Error& error) {
      return error.where().field;
    }
    return "(no error)";
  };
  RoadShapeOptions o;
  o.length_m = -5.0;
  EXPECT_EQ(field_of(o), "road.length_m");
  o = {};
  o.sampling.sample_step_m = 0.0;
  EXPECT_EQ(field_of(o), "road.sample_step_m");
  o = {};
  o.lane_widths_m = {3.5, -1.0};
  EXPECT_EQ(field_of(o), "road.lane_widths_m[1]");
  o = {};
  o.gradient = 0.5;
  EXPECT_EQ(field_of(o), "road.gradient");
  o = {};
  o.shape = RoadShape::kArc;
  o.radius_m = 5.0;
  o.lane_widths_m = {3.5, 3.5, 3.5};  // inner edge at 5.25 m from the centreline
  EXPECT_EQ(field_of(o), "road.radius_m");
  o = {};
  o.shape = RoadShape::kArc;
  o.turn_deg = 10.0;
  o.transition_length_m = 10.0;  // turns 10 m / 30 m = 19 degrees > 10
  EXPECT_EQ(field_of(o), "road.transition_length_m");
  o = {};
  o.shape = RoadShape::kSCurve;
  o.exit_length_m = -1.0;
  EXPECT_EQ(field_of(o), "road.exit_length_m");
  o = {};
  o.shape = RoadShape::kCorner;
  o.turn_deg = -500.0;  // ignored by a corner
  EXPECT_EQ(field_of(o), "(no error)");
}

}  // namespace
}  // namespace tagnav::geo
