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

// Sub-samples per centreline segment when measuring a boundary's length: the boundary bends
// slightly inside a segment (interpolated normal), so chords between vertex stations alone
// would be short by ~ o theta^2 / 8 per segment.
constexpr int kLineSubsamples = 4;

// Maps arc length along the line at a lateral offset, measured from the range start, to road
// station. With kCentreline the map is station = start + length.
class LineParameter {
 public:
  LineParameter(const geo::Road& road, double offset_m, double start_m, double end_m,
                SpacingReference reference)
      : start_m_(start_m), end_m_(end_m), identity_(reference == SpacingReference::kCentreline) {
    if (identity_) return;
    std::vector<double> knots{start_m};
    for (std::size_t v = 0; v <= road.segment_count(); ++v) {
      const double s = road.vertex_station_m(v);
      if (v > 0) {
        const double previous = road.vertex_station_m(v - 1);
        for (int k = 1; k < kLineSubsamples; ++k) {
          const double sub = previous + (s - previous) * k / kLineSubsamples;
          if (sub > start_m && sub < end_m) knots.push_back(sub);
        }
      }
      if (s > start_m && s < end_m) knots.push_back(s);
    }
    if (end_m > start_m) knots.push_back(end_m);
    stations_ = knots;
    lengths_.assign(knots.size(), 0.0);
    Eigen::Vector3d previous = road.point_at(knots.front(), offset_m);
    for (std::size_t i = 1; i < knots.size(); ++i) {
      const Eigen::Vector3d p = road.point_at(knots[i], offset_m);
      lengths_[i] = lengths_[i - 1] + (p - previous).norm();
      previous = p;
    }
  }

  [[nodiscard]] double total_length_m() const {
    return identity_ ? end_m_ - start_m_ : lengths_.back();
  }

  [[nodiscard]] double station_at(double length_m) const {
    if (identity_) return std::min(end_m_, start_m_ + length_m);
    if (length_m >= lengths_.back()) return end_m_;
    const auto it = std::upper_bound(lengths_.begin(), lengths_.end(), length_m);
    const auto k = static_cast<std::size_t>(it - lengths_.begin()) - 1;
    const double piece = lengths_[k + 1] - lengths_[k];
    if (piece <= 0.0) return stations_[k];  // degenerate offset line (offset = radius)
    const double u = (length_m - lengths_[k]) / piece;
    return stations_[k] + u * (stations_[k + 1] - stations_[k]);
  }

 private:
  double start_m_, end_m_;
  bool identity_;
  std::vector<double> stations_, lengths_;
};

// Stations of tags at lengths first + k * step (k >= 0) along a line, not beyond its end.
std::vector<double> stepped_stations(const LineParameter& line, double first_m, double step_m) {
  std::vector<double> stations;
  const double total = line.total_length_m();
  if (first_m > total * (1.0 + kStepSlack) + kStepSlack) return stations;
  const long n = station_count(first_m, total, step_m);
  stations.reserve(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k)
    stations.push_back(line.station_at(first_m + static_cast<double>(k) * step_m));
  return stations;
}

// Tags on several lines, numbered k-th tag of every line (right to left) before the (k+1)-th.
struct Line {
  int boundary;
  double offset_m;
  std::vector<double> stations;
};

std::vector<Tag> interleave(const geo::Road& road, const std::vector<Line>& lines, double height_m,
                            TagId first_id) {
  std::size_t longest = 0, total = 0;
  for (const auto& line : lines) {
    longest = std::max(longest, line.stations.size());
    total += line.stations.size();
  }
  std::vector<Tag> tags;
  tags.reserve(total);
  TagId id = first_id;
  for (std::size_t k = 0; k < longest; ++k) {
    for (const auto& line : lines) {
      if (k < line.stations.size())
        tags.push_back(
            make_tag(road, id++, line.stations[k], line.offset_m, height_m, line.boundary));
    }
  }
  return tags;
}

}  // namespace

BoundarySet parse_boundary_set(const std::string& name, const std::string& field) {
  if (name == "edges") return BoundarySet::kEdges;
  if (name == "all" || name == "lane_boundaries") return BoundarySet::kAllLaneBoundaries;
  throw Error("", 0, field, "unknown boundary set '" + name + "', expected edges or all");
}

std::string to_string(BoundarySet set) { return set == BoundarySet::kEdges ? "edges" : "all"; }

SpacingReference parse_spacing_reference(const std::string& name, const std::string& field) {
  if (name == "centreline" || name == "centerline" || name == "station")
    return SpacingReference::kCentreline;
  if (name == "boundary" || name == "each_boundary") return SpacingReference::kEachBoundary;
  throw Error("", 0, field,
              "unknown spacing reference '" + name + "', expected centreline or boundary");
}

std::string to_string(SpacingReference reference) {
  return reference == SpacingReference::kCentreline ? "centreline" : "boundary";
}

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
  std::vector<Line> lines;
  for (const int b : boundaries) {
    const double offset = road.boundary_offset_m(b);
    const LineParameter line(road, offset, start, end, options.spacing_along);
    lines.push_back({b, offset, stepped_stations(line, 0.0, options.spacing_m)});
  }
  return interleave(road, lines, options.height_m, options.first_id);
}

std::vector<Tag> wall_layout(const geo::Road& road, const WallLayoutOptions& options) {
  options.validate();
  const auto [start, end] = resolve_range(road, options.range);
  const double wall_offset = 0.5 * road.width_m() + options.wall_clearance_m;
  const LineParameter right(road, -wall_offset, start, end, options.spacing_along);
  const LineParameter left(road, wall_offset, start, end, options.spacing_along);
  const std::vector<Line> lines{{0, -wall_offset, stepped_stations(right, 0.0, options.spacing_m)},
                                {road.lane_count(), wall_offset,
                                 stepped_stations(left, options.stagger_m, options.spacing_m)}};
  return interleave(road, lines, options.mounting_height_m, options.first_id);
}

std::vector<Tag> cluster_layout(const geo::Road& road, const ClusterLayoutOptions& options) {
  options.validate();
  const auto [start, end] = resolve_range(road, options.range);
  const double wall_offset = 0.5 * road.width_m() + options.wall_clearance_m;
  const double span = (options.tags_per_wall - 1) * options.tag_spacing_m;
  const LineParameter right(road, -wall_offset, start, end, options.spacing_along);
  const LineParameter left(road, wall_offset, start, end, options.spacing_along);
  // Only complete groups: the last tag of a group must lie on both walls' lines.
  const double usable = std::min(right.total_length_m(), left.total_length_m()) - span;
  if (usable < -kStepSlack) return {};
  const long groups = station_count(0.0, std::max(0.0, usable), options.group_period_m);
  std::vector<Tag> tags;
  tags.reserve(static_cast<std::size_t>(groups) * 2 *
               static_cast<std::size_t>(options.tags_per_wall));
  TagId id = options.first_id;
  for (long g = 0; g < groups; ++g) {
    for (int k = 0; k < options.tags_per_wall; ++k) {
      // S §5.1: both walls carry tags abreast (facing pairs).
      const double length =
          static_cast<double>(g) * options.group_period_m + k * options.tag_spacing_m;
      tags.push_back(make_tag(road, id++, right.station_at(length), -wall_offset,
                              options.mounting_height_m, 0));
      tags.push_back(make_tag(road, id++, left.station_at(length), wall_offset,
                              options.mounting_height_m, road.lane_count()));
    }
  }
  return tags;
}

}  // namespace tagnav::site
