#include "tagnav/site/layout.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::site {
namespace {

// Stations k * spacing that land on the range end within this fraction of a step still count
// (so 100 m at 0.25 m gives 401 stations despite binary round-off).
constexpr double kStepSlack = 1e-9;

std::string num(double value) { return std::to_string(value); }

void require_positive(double value, const std::string& field, const std::string& what) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw Error("", 0, field, what + " must be a finite number > 0, got " + num(value));
  }
}

void require_non_negative(double value, const std::string& field, const std::string& what) {
  if (!std::isfinite(value) || value < 0.0) {
    throw Error("", 0, field, what + " must be a finite number >= 0, got " + num(value));
  }
}

void validate_range(const StationRange& range) {
  require_non_negative(range.start_station_m, "layout.start_station_m", "start station [m]");
  if (range.end_station_m) {
    const double end = *range.end_station_m;
    if (!std::isfinite(end) || end < range.start_station_m) {
      throw Error("", 0, "layout.end_station_m",
                  "end station must be finite and >= the start station (" +
                      num(range.start_station_m) + " m), got " + num(end));
    }
  }
}

// [start, end] clipped against the road; throws when the range does not lie on the road.
std::pair<double, double> resolve_range(const geo::Road& road, const StationRange& range) {
  const double length = road.length_m();
  if (range.start_station_m > length) {
    throw Error("", 0, "layout.start_station_m",
                "start station " + num(range.start_station_m) + " m lies beyond the road end (" +
                    num(length) + " m)");
  }
  const double end = range.end_station_m.value_or(length);
  if (end > length * (1.0 + kStepSlack)) {
    throw Error("", 0, "layout.end_station_m",
                "end station " + num(end) + " m lies beyond the road end (" + num(length) + " m)");
  }
  return {range.start_station_m, std::min(end, length)};
}

// Number of stations start + k * step, k >= 0, not beyond end.
long station_count(double start, double end, double step) {
  return static_cast<long>(std::floor((end - start) / step + kStepSlack)) + 1;
}

Tag make_tag(const geo::Road& road, TagId id, double station_m, double offset_m, double height_m,
             int boundary) {
  Tag tag;
  tag.id = id;
  tag.position_enu = road.point_at(station_m, offset_m, height_m);
  tag.boundary = boundary;
  return tag;
}

}  // namespace

BoundarySet parse_boundary_set(const std::string& name, const std::string& field) {
  if (name == "edges") return BoundarySet::kEdges;
  if (name == "all" || name == "lane_boundaries") return BoundarySet::kAllLaneBoundaries;
  throw Error("", 0, field, "unknown boundary set '" + name + "', expected edges or all");
}

std::string to_string(BoundarySet set) { return set == BoundarySet::kEdges ? "edges" : "all"; }

void BoundaryLayoutOptions::validate() const {
  require_positive(spacing_m, "layout.spacing_m", "tag spacing [m]");
  validate_range(range);
  if (!std::isfinite(height_m))
    throw Error("", 0, "layout.height_m", "tag height must be finite, got " + num(height_m));
}

void WallLayoutOptions::validate() const {
  require_positive(spacing_m, "layout.spacing_m", "tag spacing [m]");
  validate_range(range);
  require_non_negative(mounting_height_m, "layout.mounting_height_m", "mounting height [m]");
  require_non_negative(wall_clearance_m, "layout.wall_clearance_m", "wall clearance [m]");
  require_non_negative(stagger_m, "layout.stagger_m", "stagger [m]");
  if (stagger_m >= spacing_m) {
    throw Error(
        "", 0, "layout.stagger_m",
        "stagger " + num(stagger_m) + " m must be below the spacing (" + num(spacing_m) + " m)");
  }
}

void ClusterLayoutOptions::validate() const {
  require_positive(group_period_m, "layout.group_period_m", "group period [m]");
  require_positive(tag_spacing_m, "layout.tag_spacing_m", "tag spacing within a group [m]");
  if (tags_per_wall < 1) {
    throw Error("", 0, "layout.tags_per_wall",
                "must be >= 1, got " + std::to_string(tags_per_wall));
  }
  if ((tags_per_wall - 1) * tag_spacing_m >= group_period_m) {
    throw Error("", 0, "layout.group_period_m",
                "a group spans " + num((tags_per_wall - 1) * tag_spacing_m) +
                    " m and must fit inside one period, got a period of " + num(group_period_m) +
                    " m");
  }
  validate_range(range);
  require_non_negative(mounting_height_m, "layout.mounting_height_m", "mounting height [m]");
  require_non_negative(wall_clearance_m, "layout.wall_clearance_m", "wall clearance [m]");
}

std::vector<Tag> boundary_layout(const geo::Road& road, const BoundaryLayoutOptions& options) {
  options.validate();
  const auto [start, end] = resolve_range(road, options.range);
  std::vector<int> boundaries;
  if (options.boundaries == BoundarySet::kEdges) {
    boundaries = {0, road.lane_count()};
  } else {
    for (int b = 0; b <= road.lane_count(); ++b) boundaries.push_back(b);
  }
  const long n = station_count(start, end, options.spacing_m);
  std::vector<Tag> tags;
  tags.reserve(static_cast<std::size_t>(n) * boundaries.size());
  TagId id = options.first_id;
  for (long k = 0; k < n; ++k) {
    const double s = std::min(end, start + static_cast<double>(k) * options.spacing_m);
    for (const int b : boundaries) {
      tags.push_back(make_tag(road, id++, s, road.boundary_offset_m(b), options.height_m, b));
    }
  }
  return tags;
}

std::vector<Tag> wall_layout(const geo::Road& road, const WallLayoutOptions& options) {
  options.validate();
  const auto [start, end] = resolve_range(road, options.range);
  const double wall_offset = 0.5 * road.width_m() + options.wall_clearance_m;
  const long n = station_count(start, end, options.spacing_m);
  std::vector<Tag> tags;
  tags.reserve(2 * static_cast<std::size_t>(n));
  TagId id = options.first_id;
  for (long k = 0; k < n; ++k) {
    const double s = std::min(end, start + static_cast<double>(k) * options.spacing_m);
    tags.push_back(make_tag(road, id++, s, -wall_offset, options.mounting_height_m, 0));
    const double s_left = s + options.stagger_m;
    if (s_left <= end) {
      tags.push_back(
          make_tag(road, id++, s_left, wall_offset, options.mounting_height_m, road.lane_count()));
    }
  }
  return tags;
}

std::vector<Tag> cluster_layout(const geo::Road& road, const ClusterLayoutOptions& options) {
  options.validate();
  const auto [start, end] = resolve_range(road, options.range);
  const double wall_offset = 0.5 * road.width_m() + options.wall_clearance_m;
  const double span = (options.tags_per_wall - 1) * options.tag_spacing_m;
  if (start + span > end * (1.0 + kStepSlack)) return {};  // not even one complete group
  const long groups = station_count(start, end - span, options.group_period_m);
  std::vector<Tag> tags;
  tags.reserve(static_cast<std::size_t>(groups) * 2 *
               static_cast<std::size_t>(options.tags_per_wall));
  TagId id = options.first_id;
  for (long g = 0; g < groups; ++g) {
    const double group_start = start + static_cast<double>(g) * options.group_period_m;
    for (int k = 0; k < options.tags_per_wall; ++k) {
      // S §5.1: the two walls carry tags at the same stations (facing pairs).
      const double s = std::min(end, group_start + k * options.tag_spacing_m);
      tags.push_back(make_tag(road, id++, s, -wall_offset, options.mounting_height_m, 0));
      tags.push_back(
          make_tag(road, id++, s, wall_offset, options.mounting_height_m, road.lane_count()));
    }
  }
  return tags;
}

}  // namespace tagnav::site
