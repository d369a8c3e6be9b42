#pragma once
/// \file
/// Tag layout generators along a geo::Road (docs/road-and-tags.md):
///  - boundary layout: a tag every Δ m on each road boundary and each lane boundary (T Fig. 1),
///    or on the two road edges only (T's experiment, Tab. IV "RFIDs are placed on both road
///    boundaries");
///  - tunnel-wall layout: a tag every Δ m on both tunnel side walls (S Fig. 3, §4.1: Δ = 6 m);
///  - clustered layout: groups of 2 x 2 tags, two per wall 6 m apart, a group every 30 m
///    (S §5.1, Fig. 4 and Fig. 9).
/// Spacings are steps of road station by default (SpacingReference::kCentreline); on a curve of
/// radius R the spacing along a boundary at offset o is then Δ (1 - o / R), + o to the left
/// (inside of a left turn). kEachBoundary measures them along each boundary instead. Tags are
/// numbered consecutively from `first_id` in order of station, then of boundary (right to left).
/// Every tag records its boundary index: lane-boundary index for the boundary layout (0 = right
/// edge .. lane_count = left edge), and 0 (right wall) or lane_count (left wall) for the wall
/// layouts.

#include <optional>
#include <string>
#include <vector>

#include "tagnav/geo/road.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::site {

/// Which boundaries of the road carry tags.
enum class BoundarySet {
  kEdges,              ///< the two road edges only (boundaries 0 and lane_count)
  kAllLaneBoundaries,  ///< road edges and every line between lanes (T Fig. 1)
};

/// Parses "edges" / "all" (also "lane_boundaries"); throws tagnav::Error naming `field`.
[[nodiscard]] BoundarySet parse_boundary_set(const std::string& name,
                                             const std::string& field = "layout.boundaries");
[[nodiscard]] std::string to_string(BoundarySet set);

/// What a spacing is measured along. They differ on curves: a boundary at offset o on a curve
/// of radius R (+ o inside a left turn) is (1 - o / R) times as long as the centreline.
enum class SpacingReference {
  kCentreline,    ///< equal steps of road station: tags on all boundaries abreast
  kEachBoundary,  ///< equal steps of arc length along each boundary / wall line itself
};

/// Parses "centreline" / "boundary"; throws tagnav::Error naming `field`.
[[nodiscard]] SpacingReference parse_spacing_reference(
    const std::string& name, const std::string& field = "layout.spacing_along");
[[nodiscard]] std::string to_string(SpacingReference reference);

/// Station range shared by the layouts. The end defaults to the road length.
struct StationRange {
  double start_station_m = 0.0;         ///< first tag station [m], in [0, road length]
  std::optional<double> end_station_m;  ///< last admissible station [m], in [start, road length]
};

/// T Fig. 1: tags every `spacing_m` on road / lane boundaries.
struct BoundaryLayoutOptions {
  double spacing_m = 1.0;  ///< station step [m], > 0 (T Tab. IV sweeps 0.25 .. 20 m)
  BoundarySet boundaries = BoundarySet::kAllLaneBoundaries;
  SpacingReference spacing_along = SpacingReference::kCentreline;
  StationRange range;  ///< centreline stations; with kEachBoundary each line starts at range start
  double height_m = 0.0;  ///< tag height above the road surface [m], finite (road studs: 0)
  TagId first_id = 1;     ///< id of the first tag; the others follow consecutively
  /// Throws tagnav::Error naming the broken option.
  void validate() const;
};

/// S Fig. 3: tags every `spacing_m` on both tunnel side walls.
struct WallLayoutOptions {
  double spacing_m = 6.0;  ///< step on each wall [m], > 0 (S §4.1: 6 m)
  SpacingReference spacing_along = SpacingReference::kCentreline;
  StationRange range;
  double mounting_height_m = 1.5;  ///< tag height above the road surface [m], >= 0; S gives none
  double wall_clearance_m = 0.0;   ///< wall distance outside each road edge [m], >= 0
  double stagger_m = 0.0;          ///< left wall shifted along station by this [m], in [0, spacing)
  TagId first_id = 1;
  void validate() const;
};

/// S §5.1, Fig. 4/9: groups of `tags_per_wall` tags on each wall, `tag_spacing_m` apart,
/// facing each other across the road, one group every `group_period_m` (start to start).
struct ClusterLayoutOptions {
  double group_period_m = 30.0;  ///< station between the first tags of consecutive groups [m], > 0
  double tag_spacing_m = 6.0;    ///< station between the tags of a group on one wall [m], > 0
  int tags_per_wall = 2;  ///< tags of a group on each wall, >= 1 (S: 2, so 2 x 2 = 4 per group)
  SpacingReference spacing_along = SpacingReference::kCentreline;  ///< for period and spacing
  StationRange range;              ///< only complete groups inside the range are placed
  double mounting_height_m = 1.5;  ///< [m], >= 0
  double wall_clearance_m = 0.0;   ///< [m], >= 0
  TagId first_id = 1;
  /// Also checks that a group fits inside one period: (tags_per_wall - 1) tag_spacing < period.
  void validate() const;
};

/// Tags every spacing on the chosen boundaries. Throws tagnav::Error (invalid options or a
/// station range outside the road).
[[nodiscard]] std::vector<Tag> boundary_layout(const geo::Road& road,
                                               const BoundaryLayoutOptions& options);
/// Tags every spacing on both walls, at ±(width/2 + wall_clearance).
[[nodiscard]] std::vector<Tag> wall_layout(const geo::Road& road, const WallLayoutOptions& options);
/// Clustered groups of tags on both walls.
[[nodiscard]] std::vector<Tag> cluster_layout(const geo::Road& road,
                                              const ClusterLayoutOptions& options);

}  // namespace tagnav::site
