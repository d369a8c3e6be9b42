#include "tagnav/site/layout.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <numbers>
#include <set>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road_builder.hpp"

namespace tagnav::site {
namespace {

using ::testing::HasSubstr;

// Tags are placed with point_at and checked with project, its exact inverse up to round-off.
constexpr double kTol = 1e-9;

geo::Road three_lane_road() {
  return geo::Road(geo::make_straight_road(100.0, {3.5, 3.5, 3.5}, 0.02, 0.5));
}

geo::Road curved_tunnel() {
  geo::RoadShapeOptions shape;
  shape.shape = geo::RoadShape::kStraightThenCurve;  // S "comprehensive" tunnel, 6 m wide
  shape.entry_length_m = 40.0;
  shape.radius_m = 40.0;
  shape.turn_deg = 90.0;
  shape.lane_widths_m = {3.0, 3.0};
  shape.tunnel_height_m = 5.0;
  return geo::Road(geo::make_road_spec(shape));
}

void expect_unique_consecutive_ids(const std::vector<Tag>& tags, TagId first) {
  std::set<TagId> ids;
  for (std::size_t i = 0; i < tags.size(); ++i) {
    EXPECT_EQ(tags[i].id, first + i);
    ids.insert(tags[i].id);
  }
  EXPECT_EQ(ids.size(), tags.size());
  EXPECT_NO_THROW(TagDatabase{tags});
}

// Stations of the tags on each boundary, in order.
std::map<int, std::vector<double>> stations_by_boundary(const geo::Road& road,
                                                        const std::vector<Tag>& tags) {
  std::map<int, std::vector<double>> out;
  for (const auto& tag : tags)
    out[tag.boundary].push_back(road.project(tag.position_enu).station_m);
  return out;
}

TEST(BoundaryLayout, AllLaneBoundariesEveryMetre) {
  const geo::Road road = three_lane_road();
  BoundaryLayoutOptions options;
  options.spacing_m = 1.0;
  options.height_m = 0.1;
  options.first_id = 500;
  options.range.end_station_m = 50.0;
  const auto tags = boundary_layout(road, options);
  ASSERT_EQ(tags.size(), 51u * 4u);  // stations 0..50, boundaries 0..3
  expect_unique_consecutive_ids(tags, 500);
  for (const auto& tag : tags) {
    const geo::RoadCoordinates rc = road.project(tag.position_enu);
    EXPECT_NEAR(rc.offset_m, road.boundary_offset_m(tag.boundary), kTol);
    EXPECT_NEAR(rc.height_m, 0.1, kTol);
  }
  for (const auto& [boundary, stations] : stations_by_boundary(road, tags)) {
    ASSERT_EQ(stations.size(), 51u) << boundary;
    for (std::size_t k = 0; k < stations.size(); ++k) EXPECT_NEAR(stations[k], 1.0 * k, kTol);
  }
}

TEST(BoundaryLayout, EdgesOnlyIsTogashisExperiment) {
  const geo::Road road = three_lane_road();
  BoundaryLayoutOptions options;
  options.spacing_m = 0.25;  // T Tab. IV's densest interval
  options.boundaries = BoundarySet::kEdges;
  const auto tags = boundary_layout(road, options);
  const long per_edge = static_cast<long>(std::floor(road.length_m() / 0.25)) + 1;
  ASSERT_EQ(tags.size(), 2u * static_cast<std::size_t>(per_edge));
  const auto by_boundary = stations_by_boundary(road, tags);
  ASSERT_EQ(by_boundary.size(), 2u);
  EXPECT_TRUE(by_boundary.count(0) && by_boundary.count(3));
  for (const auto& tag : tags) {
    EXPECT_NEAR(road.project(tag.position_enu).offset_m, tag.boundary == 0 ? -5.25 : 5.25, kTol);
  }
}

TEST(BoundaryLayout, RangeEndingOnAStepIsInclusiveAndOffStepIsNot) {
  const geo::Road road = three_lane_road();
  BoundaryLayoutOptions options;
  options.spacing_m = 0.1;  // not exactly representable: the end must survive round-off
  options.boundaries = BoundarySet::kEdges;
  options.range.start_station_m = 10.0;
  options.range.end_station_m = 20.0;
  EXPECT_EQ(boundary_layout(road, options).size(), 2u * 101u);
  options.range.end_station_m = 20.05;
  EXPECT_EQ(boundary_layout(road, options).size(), 2u * 101u);
}

TEST(BoundaryLayout, CurvedRoadTagsLieOnTheBoundaries) {
  const geo::Road road = curved_tunnel();
  BoundaryLayoutOptions options;
  options.spacing_m = 2.0;
  const auto tags = boundary_layout(road, options);
  for (const auto& tag : tags) {
    EXPECT_NEAR(road.project(tag.position_enu).offset_m, road.boundary_offset_m(tag.boundary),
                kTol);
  }
  for (const auto& [boundary, stations] : stations_by_boundary(road, tags)) {
    for (std::size_t k = 1; k < stations.size(); ++k)
      EXPECT_NEAR(stations[k] - stations[k - 1], 2.0, kTol);
  }
}

// On an arc of radius R, station steps of D put tags D (1 - o / R) apart on the boundary at
// offset o (left turn: + o is the inside); kEachBoundary puts them D apart on every boundary.
TEST(BoundaryLayout, SpacingAlongTheCentrelineOrAlongEachBoundaryOnACurve) {
  constexpr double kRadius = 40.0, kStep = 2.0;
  const geo::Road road(geo::make_arc_road(kRadius, std::numbers::pi / 2.0, {3.0, 3.0}, 0.0, 0.5));
  // Chords between tags vs arc length: D^3 / (24 r^2) = 2.4e-4 m at r = 37 m; the polyline
  // boundary (0.5 m chords) is shorter than the arc by a relative 1e-5.
  constexpr double kChordTol = 1e-3;
  auto chords_by_boundary = [&](const std::vector<Tag>& tags) {
    std::map<int, std::vector<double>> out;
    std::map<int, Eigen::Vector3d> previous;
    for (const auto& tag : tags) {
      if (previous.count(tag.boundary))
        out[tag.boundary].push_back((tag.position_enu - previous[tag.boundary]).norm());
      previous[tag.boundary] = tag.position_enu;
    }
    return out;
  };
  BoundaryLayoutOptions options;
  options.spacing_m = kStep;
  const auto on_station = chords_by_boundary(boundary_layout(road, options));
  for (const auto& [boundary, chords] : on_station) {
    const double o = road.boundary_offset_m(boundary);
    for (const double chord : chords)
      EXPECT_NEAR(chord, kStep * (1.0 - o / kRadius), kChordTol) << boundary;
  }
  options.spacing_along = SpacingReference::kEachBoundary;
  const auto tags = boundary_layout(road, options);
  for (const auto& tag : tags) {
    EXPECT_NEAR(road.project(tag.position_enu).offset_m, road.boundary_offset_m(tag.boundary),
                kTol);
  }
  const auto on_boundary = chords_by_boundary(tags);
  ASSERT_EQ(on_boundary.size(), 3u);
  for (const auto& [boundary, chords] : on_boundary) {
    for (const double chord : chords) EXPECT_NEAR(chord, kStep, kChordTol) << boundary;
    // Each boundary carries floor(its length / D) + 1 tags.
    const double length = (std::numbers::pi / 2.0) * (kRadius - road.boundary_offset_m(boundary));
    EXPECT_EQ(chords.size(), static_cast<std::size_t>(std::floor(length / kStep))) << boundary;
  }
  EXPECT_EQ(parse_spacing_reference("boundary"), SpacingReference::kEachBoundary);
  EXPECT_EQ(to_string(SpacingReference::kCentreline), "centreline");
  EXPECT_THROW((void)parse_spacing_reference("diagonal"), Error);
}

TEST(ClusterLayout, SpacingAlongEachWallOnACurve) {
  // Semicircle R = 30 m, walls at +-3 m: the inner (left) wall is pi * 27 = 84.8 m long, so
  // complete groups start at 0, 30 and 60 m of wall (the next would end at 96 m).
  constexpr double kRadius = 30.0;
  const geo::Road road(geo::make_arc_road(kRadius, std::numbers::pi, {3.0, 3.0}, 0.0, 0.5));
  ClusterLayoutOptions options;
  options.spacing_along = SpacingReference::kEachBoundary;
  const auto tags = cluster_layout(road, options);
  ASSERT_EQ(tags.size(), 3u * 4u);
  // Tags i (right) and i + 2 (right, same group) are 6 m of wall apart: a chord 2 r sin(3 / r).
  constexpr double kChordTol = 1e-3;  // interpolation between 0.125 m knots, see above
  for (std::size_t g = 0; g < 3; ++g) {
    for (std::size_t side = 0; side < 2; ++side) {
      const Tag& a = tags[4 * g + side];
      const Tag& b = tags[4 * g + side + 2];
      ASSERT_EQ(a.boundary, b.boundary);
      const double r = kRadius - road.project(a.position_enu).offset_m;
      EXPECT_NEAR((b.position_enu - a.position_enu).norm(), 2.0 * r * std::sin(3.0 / r), kChordTol);
      // Groups start 30 m of wall apart: station advances 30 R / r.
      if (g > 0) {
        const double ds = road.project(a.position_enu).station_m -
                          road.project(tags[4 * (g - 1) + side].position_enu).station_m;
        EXPECT_NEAR(ds, 30.0 * kRadius / r, 0.01) << g << " " << side;
      }
    }
  }
}

TEST(WallLayout, BothTunnelWallsEverySixMetres) {
  const geo::Road road = curved_tunnel();
  WallLayoutOptions options;  // S §4.1 defaults: 6 m
  options.mounting_height_m = 1.2;
  options.wall_clearance_m = 0.5;
  const auto tags = wall_layout(road, options);
  const std::size_t per_wall = static_cast<std::size_t>(std::floor(road.length_m() / 6.0)) + 1;
  ASSERT_EQ(tags.size(), 2 * per_wall);
  expect_unique_consecutive_ids(tags, 1);
  for (const auto& tag : tags) {
    const geo::RoadCoordinates rc = road.project(tag.position_enu);
    ASSERT_TRUE(tag.boundary == 0 || tag.boundary == road.lane_count());
    EXPECT_NEAR(rc.offset_m, tag.boundary == 0 ? -3.5 : 3.5, kTol);  // 6 m road + 0.5 m clearance
    EXPECT_NEAR(rc.height_m, 1.2, kTol);
  }
  for (const auto& [wall, stations] : stations_by_boundary(road, tags)) {
    for (std::size_t k = 0; k < stations.size(); ++k) EXPECT_NEAR(stations[k], 6.0 * k, kTol);
  }
}

TEST(WallLayout, StaggerShiftsTheLeftWall) {
  const geo::Road road = curved_tunnel();
  WallLayoutOptions options;
  options.stagger_m = 3.0;
  const auto by_wall = stations_by_boundary(road, wall_layout(road, options));
  ASSERT_GE(by_wall.at(2).size(), 2u);
  EXPECT_NEAR(by_wall.at(0).front(), 0.0, kTol);
  EXPECT_NEAR(by_wall.at(2).front(), 3.0, kTol);
  EXPECT_LE(by_wall.at(2).back(), road.length_m());
}

TEST(ClusterLayout, GroupsOfTwoByTwoSixMetresApartEveryThirtyMetres) {
  const geo::Road road(geo::make_straight_road(200.0, {3.0, 3.0}, 0.0, 0.5));
  ClusterLayoutOptions options;  // S §5.1 defaults
  options.range.start_station_m = 5.0;
  const auto tags = cluster_layout(road, options);
  // Groups start at 5, 35, ..., 185 (the group at 185 ends at 191 <= 200): 7 groups of 4.
  ASSERT_EQ(tags.size(), 7u * 4u);
  expect_unique_consecutive_ids(tags, 1);
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const geo::RoadCoordinates rc = road.project(tags[i].position_enu);
    const std::size_t group = i / 4, in_group = (i % 4) / 2;
    EXPECT_NEAR(rc.station_m, 5.0 + 30.0 * group + 6.0 * in_group, kTol) << i;
    EXPECT_NEAR(rc.offset_m, tags[i].boundary == 0 ? -3.0 : 3.0, kTol);
    EXPECT_NEAR(rc.height_m, options.mounting_height_m, kTol);
  }
}

TEST(ClusterLayout, OnlyCompleteGroupsArePlaced) {
  const geo::Road road(geo::make_straight_road(64.0, {3.0, 3.0}, 0.0, 0.5));
  ClusterLayoutOptions options;
  // Groups at 0 and 30 fit; the one at 60 would need a tag at 66 m > 64 m.
  EXPECT_EQ(cluster_layout(road, options).size(), 8u);
  options.range.start_station_m = 60.0;
  EXPECT_TRUE(cluster_layout(road, options).empty());
}

TEST(LayoutOptions, InvalidValuesAreErrorsNamingTheOption) {
  const geo::Road road = three_lane_road();
  auto field_of = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const Error& error) {
      return error.where().field;
    }
    return "(no error)";
  };
  BoundaryLayoutOptions b;
  b.spacing_m = -1.0;
  EXPECT_EQ(field_of([&] { (void)boundary_layout(road, b); }), "layout.spacing_m");
  b.spacing_m = 0.0;
  EXPECT_EQ(field_of([&] { b.validate(); }), "layout.spacing_m");
  b = {};
  b.range.start_station_m = 500.0;
  EXPECT_EQ(field_of([&] { (void)boundary_layout(road, b); }), "layout.start_station_m");
  b = {};
  b.range.start_station_m = 20.0;
  b.range.end_station_m = 10.0;
  EXPECT_EQ(field_of([&] { b.validate(); }), "layout.end_station_m");
  b.range.end_station_m = 150.0;
  EXPECT_EQ(field_of([&] { (void)boundary_layout(road, b); }), "layout.end_station_m");

  WallLayoutOptions w;
  w.mounting_height_m = -0.5;
  EXPECT_EQ(field_of([&] { w.validate(); }), "layout.mounting_height_m");
  w = {};
  w.stagger_m = 6.0;
  EXPECT_EQ(field_of([&] { w.validate(); }), "layout.stagger_m");

  ClusterLayoutOptions c;
  c.tags_per_wall = 0;
  EXPECT_EQ(field_of([&] { c.validate(); }), "layout.tags_per_wall");
  c = {};
  c.group_period_m = 6.0;  // a 6 m group does not fit in a 6 m period
  EXPECT_EQ(field_of([&] { c.validate(); }), "layout.group_period_m");
  c = {};
  c.tag_spacing_m = std::nan("");
  EXPECT_EQ(field_of([&] { c.validate(); }), "layout.tag_spacing_m");
}

TEST(BoundarySetNames, ParseAndPrint) {
  EXPECT_EQ(parse_boundary_set("edges"), BoundarySet::kEdges);
  EXPECT_EQ(parse_boundary_set("all"), BoundarySet::kAllLaneBoundaries);
  EXPECT_EQ(to_string(BoundarySet::kEdges), "edges");
  try {
    (void)parse_boundary_set("middle", "scenario.tags.boundaries");
    FAIL();
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "scenario.tags.boundaries");
    EXPECT_THAT(error.what(), HasSubstr("middle"));
  }
}

}  // namespace
}  // namespace tagnav::site
