#include "tagnav/geo/road.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::geo {
namespace {

// Consecutive centreline points closer than this in plan have no usable heading.
constexpr double kMinPlanSegmentM = 1e-3;
// Roots of the fan equation this far outside [0, 1] still count (round-off at shared vertices).
constexpr double kFanParameterSlack = 1e-9;
// Grid cells: at least this size so a typical query (vehicle or tag within a few metres of the
// road) is answered from the 3x3 block around its cell.
constexpr double kMinCellM = 4.0;
// Points farther than this many cells outside the grid are answered by a linear scan.
constexpr double kGridMarginCells = 8.0;
// An end vertex whose neighbour turns by less than this is taken as a sample of a smooth curve,
// and the curve is extrapolated to the end (docs/road-and-tags.md); a sharper kink is a corner
// of a coarse polyline, and the end segment then keeps its own normal.
constexpr double kMaxEndExtrapolationTurnRad = 5.0 * std::numbers::pi / 180.0;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

Eigen::Vector2d left_normal(const Eigen::Vector2d& direction) {
  return Eigen::Vector2d(-direction.y(), direction.x()).normalized();
}

std::uint64_t cell_key(std::int64_t ix, std::int64_t iy) {
  // Offsetting by 2^31 keeps keys of cells left of / below the grid origin ordered and unique.
  constexpr std::int64_t kBias = std::int64_t{1} << 31;
  return (static_cast<std::uint64_t>(ix + kBias) << 32) | static_cast<std::uint64_t>(iy + kBias);
}

std::string point_field(std::size_t i) { return "road.centreline[" + std::to_string(i) + "]"; }

// The nearest fan foot offered so far; ties go to the lower segment index (the linear scan's
// order), so every search order gives the same foot.
struct BestFoot {
  double distance_sq = std::numeric_limits<double>::infinity();
  std::size_t segment = 0;
  double t = 0.0;
  bool found = false;
  void offer(std::size_t i, double ti, double d2) {
    if (d2 < distance_sq || (d2 == distance_sq && i < segment)) {
      distance_sq = d2;
      segment = i;
      t = ti;
      found = true;
    }
  }
};

// Calls visit(segment) for every segment listed in grid cell (ix, iy), none for an empty cell.
template <class Visit>
void for_cell_segments(const std::vector<std::uint64_t>& keys,
                       const std::vector<std::uint32_t>& begin,
                       const std::vector<std::uint32_t>& segments, std::int64_t ix, std::int64_t iy,
                       Visit&& visit) {
  const std::uint64_t key = cell_key(ix, iy);
  const auto it = std::lower_bound(keys.begin(), keys.end(), key);
  if (it == keys.end() || *it != key) return;
  const auto cell = static_cast<std::size_t>(it - keys.begin());
  for (std::uint32_t k = begin[cell]; k < begin[cell + 1]; ++k) visit(segments[k]);
}

// Calls visit(ix, iy) for the cells of the square ring at Chebyshev distance `ring` from cell
// (cx, cy), skipping those outside the grid's n_x x n_y cells (they hold no segment); ring 0
// is the cell itself. Both grid searches of Road::project walk their rings with it.
template <class Visit>
void for_ring_cells(std::int64_t cx, std::int64_t cy, std::int64_t ring, std::int64_t n_x,
                    std::int64_t n_y, Visit&& visit) {
  if (ring == 0) {
    visit(cx, cy);
    return;
  }
  for (std::int64_t ix = std::max<std::int64_t>(cx - ring, 0);
       ix <= std::min<std::int64_t>(cx + ring, n_x - 1); ++ix) {
    if (cy - ring >= 0) visit(ix, cy - ring);
    if (cy + ring < n_y) visit(ix, cy + ring);
  }
  for (std::int64_t iy = std::max<std::int64_t>(cy - ring + 1, 0);
       iy <= std::min<std::int64_t>(cy + ring - 1, n_y - 1); ++iy) {
    if (cx - ring >= 0) visit(cx - ring, iy);
    if (cx + ring < n_x) visit(cx + ring, iy);
  }
}

// Cells of the grid along one axis, from its extent.
std::int64_t grid_cells(double min, double max, double cell_m) {
  return static_cast<std::int64_t>(std::floor((max - min) / cell_m)) + 1;
}

// The ring search of both grid searches of Road::project: the two end segments first (feet on
// their extensions lie off the grid, where no distance bound holds), then rings of cells
// around (cx, cy) until `done(ring, best distance²)` says no unseen segment can be nearer, or
// the rings cover the grid. foot(i, t, d2) is Road::fan_foot of segment i.
template <class Foot, class Done>
BestFoot ring_search(const std::vector<std::uint64_t>& keys,
                     const std::vector<std::uint32_t>& begin,
                     const std::vector<std::uint32_t>& segments, std::size_t last_segment,
                     std::int64_t cx, std::int64_t cy, std::int64_t n_x, std::int64_t n_y,
                     Foot&& foot, Done&& done) {
  BestFoot best;
  const auto visit_segment = [&](std::size_t i) {
    double t = 0.0;
    double d2 = 0.0;
    if (foot(i, t, d2)) best.offer(i, t, d2);
  };
  const auto visit = [&](std::int64_t ix, std::int64_t iy) {
    for_cell_segments(keys, begin, segments, ix, iy, visit_segment);
  };
  visit_segment(0);
  visit_segment(last_segment);
  // Rings needed before the block around (cx, cy) covers every non-empty cell.
  const std::int64_t max_ring = std::max({cx, n_x - 1 - cx, cy, n_y - 1 - cy, std::int64_t{0}});
  for (std::int64_t ring = 0; ring <= max_ring; ++ring) {
    for_ring_cells(cx, cy, ring, n_x, n_y, visit);
    if (best.found && done(ring, best.distance_sq)) break;
  }
  return best;
}

}  // namespace

double RoadSpec::width_m() const {
  return std::accumulate(lane_widths_m.begin(), lane_widths_m.end(), 0.0);
}

Road::Road(RoadSpec spec) : spec_(std::move(spec)) {
  const auto& points = spec_.centreline;
  if (points.size() < 2) {
    throw Error("", 0, "road.centreline",
                "needs at least 2 points, got " + std::to_string(points.size()));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) throw Error("", 0, point_field(i), "coordinates must be finite");
  }
  if (spec_.lane_widths_m.empty())
    throw Error("", 0, "road.lane_widths_m", "needs at least one lane");
  for (std::size_t i = 0; i < spec_.lane_widths_m.size(); ++i) {
    const double w = spec_.lane_widths_m[i];
    if (!std::isfinite(w) || w <= 0.0) {
      throw Error(
          "", 0, "road.lane_widths_m[" + std::to_string(i) + "]",
          "lane width must be a finite positive number of metres, got " + std::to_string(w));
    }
  }
  if (!std::isfinite(spec_.height_m) || spec_.height_m < 0.0) {
    throw Error(
        "", 0, "road.height_m",
        "tunnel height must be >= 0 m (0 = open road), got " + std::to_string(spec_.height_m));
  }

  const std::size_t n_segments = points.size() - 1;
  cumulative_station_m_.assign(points.size(), 0.0);
  plan_length_m_.resize(n_segments);
  std::vector<Eigen::Vector2d> segment_normal(n_segments);
  for (std::size_t i = 0; i < n_segments; ++i) {
    const Eigen::Vector3d d = points[i + 1] - points[i];
    plan_length_m_[i] = d.head<2>().norm();
    if (plan_length_m_[i] < kMinPlanSegmentM) {
      throw Error("", 0, point_field(i + 1),
                  "must differ in plan (east/north) from the previous point by >= 1 mm");
    }
    cumulative_station_m_[i + 1] = cumulative_station_m_[i] + d.norm();
    segment_normal[i] = left_normal(d.head<2>());
  }
  // Vertex normals bisect the adjacent segment normals. A turn of more than 90 degrees at one
  // vertex would make the normal fans of neighbouring segments overlap next to the road.
  vertex_normal_.resize(points.size());
  vertex_normal_.front() = segment_normal.front();
  vertex_normal_.back() = segment_normal.back();
  for (std::size_t i = 1; i < n_segments; ++i) {
    if (segment_normal[i - 1].dot(segment_normal[i]) <= 0.0) {
      throw Error(
          "", 0, point_field(i),
          "the centreline turns by 90 degrees or more at this point; sample curves densely");
    }
    vertex_normal_[i] = (segment_normal[i - 1] + segment_normal[i]).normalized();
  }
  // End vertices of a sampled curve: the tangent of the circle through the three end points
  // differs from the end chord by the neighbour's turn times c_end / (c_end + c_next) (half the
  // turn for equal chords), so rotate the end chord's normal by that much.
  if (n_segments >= 2) {
    auto extrapolate = [&](std::size_t end_segment, std::size_t next_segment) {
      const Eigen::Vector2d& n_end = segment_normal[end_segment];
      const Eigen::Vector2d& n_next = segment_normal[next_segment];
      const double turn = std::atan2(cross2(n_end, n_next), n_end.dot(n_next));
      if (std::abs(turn) > kMaxEndExtrapolationTurnRad) return n_end;
      const double c_end = plan_length_m_[end_segment], c_next = plan_length_m_[next_segment];
      // turn is measured from the end chord towards its neighbour at either end, so the end
      // tangent lies the other way from the chord.
      const double angle = -turn * c_end / (c_end + c_next);
      return Eigen::Vector2d(std::cos(angle) * n_end.x() - std::sin(angle) * n_end.y(),
                             std::sin(angle) * n_end.x() + std::cos(angle) * n_end.y());
    };
    vertex_normal_.front() = extrapolate(0, 1);
    vertex_normal_.back() = extrapolate(n_segments - 1, n_segments - 2);
  }

  boundary_offset_m_.resize(spec_.lane_widths_m.size() + 1);
  boundary_offset_m_[0] = -0.5 * width_m();
  for (std::size_t i = 0; i < spec_.lane_widths_m.size(); ++i) {
    boundary_offset_m_[i + 1] = boundary_offset_m_[i] + spec_.lane_widths_m[i];
  }
  boundary_offset_m_.back() = 0.5 * width_m();  // exact symmetry despite summation round-off
  build_grid();
}

double Road::length_m() const noexcept { return cumulative_station_m_.back(); }

double Road::vertex_station_m(std::size_t vertex) const {
  TAGNAV_CHECK(vertex < cumulative_station_m_.size(), "vertex index out of range");
  return cumulative_station_m_[vertex];
}

void Road::build_grid() {
  const auto& points = spec_.centreline;
  const std::size_t n_segments = segment_count();
  const double mean_length = std::accumulate(plan_length_m_.begin(), plan_length_m_.end(), 0.0) /
                             static_cast<double>(n_segments);
  cell_m_ = std::max(kMinCellM, 2.0 * mean_length);
  grid_min_ = points.front().head<2>();
  grid_max_ = grid_min_;
  for (const auto& p : points) {
    grid_min_ = grid_min_.cwiseMin(p.head<2>());
    grid_max_ = grid_max_.cwiseMax(p.head<2>());
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> entries;
  for (std::size_t i = 0; i < n_segments; ++i) {
    const Eigen::Vector2d lo = points[i].head<2>().cwiseMin(points[i + 1].head<2>());
    const Eigen::Vector2d hi = points[i].head<2>().cwiseMax(points[i + 1].head<2>());
    const auto ix0 = static_cast<std::int64_t>(std::floor((lo.x() - grid_min_.x()) / cell_m_));
    const auto ix1 = static_cast<std::int64_t>(std::floor((hi.x() - grid_min_.x()) / cell_m_));
    const auto iy0 = static_cast<std::int64_t>(std::floor((lo.y() - grid_min_.y()) / cell_m_));
    const auto iy1 = static_cast<std::int64_t>(std::floor((hi.y() - grid_min_.y()) / cell_m_));
    for (auto ix = ix0; ix <= ix1; ++ix) {
      for (auto iy = iy0; iy <= iy1; ++iy)
        entries.emplace_back(cell_key(ix, iy), static_cast<std::uint32_t>(i));
    }
  }
  std::sort(entries.begin(), entries.end());
  cell_keys_.clear();
  cell_begin_.clear();
  cell_segments_.clear();
  for (const auto& [key, segment] : entries) {
    if (cell_keys_.empty() || cell_keys_.back() != key) {
      cell_keys_.push_back(key);
      cell_begin_.push_back(static_cast<std::uint32_t>(cell_segments_.size()));
    }
    cell_segments_.push_back(segment);
  }
  cell_begin_.push_back(static_cast<std::uint32_t>(cell_segments_.size()));
}

Eigen::Vector2d Road::interpolated_normal(std::size_t segment, double t) const {
  const double s = std::clamp(t, 0.0, 1.0);  // the extended end segments keep their end normal
  return ((1.0 - s) * vertex_normal_[segment] + s * vertex_normal_[segment + 1]).normalized();
}

Eigen::Vector3d Road::foot_point(std::size_t segment, double t) const {
  const Eigen::Vector3d& a = spec_.centreline[segment];
  const Eigen::Vector3d& b = spec_.centreline[segment + 1];
  if (t >= 0.0 && t <= 1.0) return a + t * (b - a);
  // Extended end segments run along the end tangent (perpendicular to the end normal) with the
  // end segment's gradient; t counts plan lengths of that segment.
  const bool before = t < 0.0;
  const Eigen::Vector2d& n = before ? vertex_normal_[segment] : vertex_normal_[segment + 1];
  const double plan = (before ? t : t - 1.0) * plan_length_m_[segment];
  const double gradient = (b.z() - a.z()) / plan_length_m_[segment];
  return (before ? a : b) + plan * Eigen::Vector3d(n.y(), -n.x(), gradient);
}

bool Road::fan_foot(std::size_t segment, const Eigen::Vector3d& p_enu, double& t,
                    double& distance_sq) const {
  const Eigen::Vector3d& a = spec_.centreline[segment];
  const Eigen::Vector3d& b = spec_.centreline[segment + 1];
  const Eigen::Vector2d d = (b - a).head<2>();
  const Eigen::Vector2d q = (p_enu - a).head<2>();
  const Eigen::Vector2d& n0 = vertex_normal_[segment];
  const Eigen::Vector2d dn = vertex_normal_[segment + 1] - n0;

  // Extended end segments: beyond the end normal's line, along the end tangent.
  const bool first = segment == 0;
  const bool last = segment + 1 == segment_count();
  const Eigen::Vector2d& n1 = vertex_normal_[segment + 1];
  const double before_start =
      q.dot(Eigen::Vector2d(n0.y(), -n0.x()));  // plan metres along the start tangent
  const double after_end = (p_enu - b).head<2>().dot(Eigen::Vector2d(n1.y(), -n1.x()));
  double best_t = std::numeric_limits<double>::quiet_NaN();
  if (first && before_start < 0.0) {
    best_t = before_start / plan_length_m_[segment];
  } else if (last && after_end > 0.0) {
    best_t = 1.0 + after_end / plan_length_m_[segment];
  } else {
    // The foot a + t d sees p along n(t) = n0 + t dn: cross(q - t d, n0 + t dn) = 0, i.e.
    // A t^2 + B t + C = 0 (normal-interpolated projection, docs/road-and-tags.md).
    const double A = -cross2(d, dn);
    const double B = cross2(q, dn) - cross2(d, n0);
    const double C = cross2(q, n0);
    double roots[2];
    int n_roots = 0;
    if (std::abs(A) <= 1e-12 * std::abs(B)) {
      if (B != 0.0) roots[n_roots++] = -C / B;
    } else {
      const double disc = B * B - 4.0 * A * C;
      if (disc >= 0.0) {
        const double qq = -0.5 * (B + std::copysign(std::sqrt(disc), B));  // stable form
        roots[n_roots++] = qq / A;
        if (qq != 0.0) roots[n_roots++] = C / qq;
      }
    }
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n_roots; ++i) {
      const double r = roots[i];
      if (!(r >= -kFanParameterSlack && r <= 1.0 + kFanParameterSlack)) continue;
      const double rc = std::clamp(r, 0.0, 1.0);
      const double d2 = (p_enu - foot_point(segment, rc)).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best_t = rc;
      }
    }
  }
  if (std::isnan(best_t)) return false;
  t = best_t;
  distance_sq = (p_enu - foot_point(segment, best_t)).squaredNorm();
  return true;
}

bool Road::nearest_fan_foot_linear(const Eigen::Vector3d& p_enu, std::size_t& segment,
                                   double& t) const {
  BestFoot best;
  for (std::size_t i = 0; i < segment_count(); ++i) {
    double ti = 0.0;
    double d2 = 0.0;
    if (fan_foot(i, p_enu, ti, d2)) best.offer(i, ti, d2);
  }
  segment = best.segment;
  t = best.t;
  return best.found;
}

RoadCoordinates Road::coordinates_on(std::size_t segment, double t,
                                     const Eigen::Vector3d& p_enu) const {
  const Eigen::Vector3d e = p_enu - foot_point(segment, t);
  RoadCoordinates rc;
  rc.segment = segment;
  rc.station_m = cumulative_station_m_[segment] +
                 t * (cumulative_station_m_[segment + 1] - cumulative_station_m_[segment]);
  rc.offset_m = e.head<2>().dot(interpolated_normal(segment, t));
  rc.height_m = e.z();  // the surface has no cross-slope: height is plumb above the foot point
  return rc;
}

bool Road::near_centreline_box(const Eigen::Vector3d& p_enu, double margin_m) const {
  const Eigen::Vector2d p = p_enu.head<2>();
  return (p.array() >= (grid_min_.array() - margin_m)).all() &&
         (p.array() <= (grid_max_.array() + margin_m)).all();
}

RoadCoordinates Road::project(const Eigen::Vector3d& p_enu) const {
  const Eigen::Vector2d p = p_enu.head<2>();
  const double margin = kGridMarginCells * cell_m_;
  const bool near_grid = (p.array() >= (grid_min_.array() - margin)).all() &&
                         (p.array() <= (grid_max_.array() + margin)).all();
  std::size_t best_segment = 0;
  double best_t = 0.0;
  bool found = false;
  if (near_grid) {
    const double gx = (p.x() - grid_min_.x()) / cell_m_;
    const double gy = (p.y() - grid_min_.y()) / cell_m_;
    const auto cx = static_cast<std::int64_t>(std::floor(gx));
    const auto cy = static_cast<std::int64_t>(std::floor(gy));
    const BestFoot best = ring_search(
        cell_keys_, cell_begin_, cell_segments_, segment_count() - 1, cx, cy,
        grid_cells(grid_min_.x(), grid_max_.x(), cell_m_),
        grid_cells(grid_min_.y(), grid_max_.y(), cell_m_),
        [&](std::size_t i, double& t, double& d2) { return fan_foot(i, p_enu, t, d2); },
        [&](std::int64_t ring, double best_d2) {
          // Any segment not seen yet lies wholly outside the examined block of cells, so its
          // distance to p is at least p's horizontal distance to the block's border.
          const double border = cell_m_ * std::min({gx - static_cast<double>(cx - ring),
                                                    static_cast<double>(cx + ring + 1) - gx,
                                                    gy - static_cast<double>(cy - ring),
                                                    static_cast<double>(cy + ring + 1) - gy});
          return border * border >= best_d2;
        });
    found = best.found;
    best_segment = best.segment;
    best_t = best.t;
  } else {
    found = nearest_fan_foot_outside(p_enu, best_segment, best_t);
  }
  // Outside every fan (beyond the centre of curvature of all nearby segments): fall back to
  // the plain nearest point of the polyline.
  if (!found) nearest_polyline_point(p_enu, best_segment, best_t);
  return coordinates_on(best_segment, best_t, p_enu);
}

RoadCoordinates Road::project_linear(const Eigen::Vector3d& p_enu) const {
  std::size_t segment = 0;
  double t = 0.0;
  if (!nearest_fan_foot_linear(p_enu, segment, t)) nearest_polyline_point(p_enu, segment, t);
  return coordinates_on(segment, t, p_enu);
}

void Road::nearest_polyline_point(const Eigen::Vector3d& p_enu, std::size_t& segment,
                                  double& t) const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < segment_count(); ++i) {
    const Eigen::Vector3d& a = spec_.centreline[i];
    const Eigen::Vector3d d = spec_.centreline[i + 1] - a;
    const double ti =
        std::clamp((p_enu - a).head<2>().dot(d.head<2>()) / d.head<2>().squaredNorm(), 0.0, 1.0);
    const double d2 = (p_enu - (a + ti * d)).squaredNorm();
    if (d2 < best) {
      best = d2;
      segment = i;
      t = ti;
    }
  }
}

bool Road::nearest_fan_foot_outside(const Eigen::Vector3d& p_enu, std::size_t& segment,
                                    double& t) const {
  const Eigen::Vector2d p = p_enu.head<2>();
  const std::int64_t n_x = grid_cells(grid_min_.x(), grid_max_.x(), cell_m_);
  const std::int64_t n_y = grid_cells(grid_min_.y(), grid_max_.y(), cell_m_);
  // The box cell nearest to p: every segment lies in the box, so rings around this cell reach
  // the segments in order of a lower bound on their distance from p.
  const Eigen::Vector2d q = p.cwiseMax(grid_min_).cwiseMin(grid_max_);
  const std::int64_t cx = std::clamp<std::int64_t>(
      static_cast<std::int64_t>(std::floor((q.x() - grid_min_.x()) / cell_m_)), 0, n_x - 1);
  const std::int64_t cy = std::clamp<std::int64_t>(
      static_cast<std::int64_t>(std::floor((q.y() - grid_min_.y()) / cell_m_)), 0, n_y - 1);
  constexpr double kNone = std::numeric_limits<double>::infinity();
  const BestFoot best = ring_search(
      cell_keys_, cell_begin_, cell_segments_, segment_count() - 1, cx, cy, n_x, n_y,
      [&](std::size_t i, double& ti, double& d2) { return fan_foot(i, p_enu, ti, d2); },
      [&](std::int64_t ring, double best_d2) {
        // A segment not seen yet lies in grid cells outside the block [cx ± ring] x
        // [cy ± ring], so along x or along y it is beyond the block's side: p's distance to it
        // is at least the smaller of p's distances to the block's sides that have grid cells
        // beyond them.
        const double lo_x = grid_min_.x() + static_cast<double>(cx - ring) * cell_m_;
        const double hi_x = grid_min_.x() + static_cast<double>(cx + ring + 1) * cell_m_;
        const double lo_y = grid_min_.y() + static_cast<double>(cy - ring) * cell_m_;
        const double hi_y = grid_min_.y() + static_cast<double>(cy + ring + 1) * cell_m_;
        const double bound = std::min(
            {cx - ring > 0 ? p.x() - lo_x : kNone, cx + ring + 1 < n_x ? hi_x - p.x() : kNone,
             cy - ring > 0 ? p.y() - lo_y : kNone, cy + ring + 1 < n_y ? hi_y - p.y() : kNone});
        return bound * bound > best_d2;
      });
  segment = best.segment;
  t = best.t;
  return best.found;
}

std::size_t Road::segment_at(double station_m) const {
  const auto it =
      std::upper_bound(cumulative_station_m_.begin(), cumulative_station_m_.end(), station_m);
  const auto index = static_cast<std::ptrdiff_t>(it - cumulative_station_m_.begin()) - 1;
  return static_cast<std::size_t>(
      std::clamp<std::ptrdiff_t>(index, 0, static_cast<std::ptrdiff_t>(segment_count()) - 1));
}

Eigen::Vector3d Road::point_at(double station_m, double offset_m, double height_m) const {
  const std::size_t k = segment_at(station_m);
  const double length = cumulative_station_m_[k + 1] - cumulative_station_m_[k];
  const double t = (station_m - cumulative_station_m_[k]) / length;
  const Eigen::Vector2d n = interpolated_normal(k, t);
  return foot_point(k, t) + Eigen::Vector3d(offset_m * n.x(), offset_m * n.y(), height_m);
}

Eigen::Vector3d Road::normal_at(double station_m) const {
  const std::size_t k = segment_at(station_m);
  const double t = (station_m - cumulative_station_m_[k]) /
                   (cumulative_station_m_[k + 1] - cumulative_station_m_[k]);
  const Eigen::Vector2d n = interpolated_normal(k, t);
  return {n.x(), n.y(), 0.0};
}

Eigen::Vector3d Road::tangent_at(double station_m) const {
  const Eigen::Vector3d n = normal_at(station_m);
  const double g = gradient_at(station_m);
  return Eigen::Vector3d(n.y(), -n.x(), g)
      .normalized();  // horizontal direction = n rotated -90 deg
}

double Road::heading_at(double station_m) const {
  const Eigen::Vector3d n = normal_at(station_m);
  return math::wrap_angle(std::atan2(-n.x(), n.y()));
}

double Road::gradient_at(double station_m) const {
  const std::size_t k = segment_at(station_m);
  return (spec_.centreline[k + 1].z() - spec_.centreline[k].z()) / plan_length_m_[k];
}

double Road::curvature_at(double station_m) const {
  const std::size_t k = segment_at(station_m);
  const Eigen::Vector2d& n0 = vertex_normal_[k];
  const Eigen::Vector2d& n1 = vertex_normal_[k + 1];
  return std::atan2(cross2(n0, n1), n0.dot(n1)) / plan_length_m_[k];
}

double Road::boundary_offset_m(int boundary) const {
  TAGNAV_CHECK(boundary >= 0 && boundary <= lane_count(), "lane boundary index out of range");
  return boundary_offset_m_[static_cast<std::size_t>(boundary)];
}

double Road::lane_centre_offset_m(int lane) const {
  TAGNAV_CHECK(lane >= 0 && lane < lane_count(), "lane index out of range");
  return 0.5 * (boundary_offset_m_[static_cast<std::size_t>(lane)] +
                boundary_offset_m_[static_cast<std::size_t>(lane) + 1]);
}

int Road::lane_at_offset(double offset_m) const {
  if (!(offset_m >= boundary_offset_m_.front() && offset_m <= boundary_offset_m_.back())) return -1;
  const auto it = std::upper_bound(boundary_offset_m_.begin(), boundary_offset_m_.end(), offset_m);
  const int lane = static_cast<int>(it - boundary_offset_m_.begin()) - 1;
  return std::min(lane, lane_count() - 1);  // the left edge belongs to the leftmost lane
}

int Road::lane_at(const Eigen::Vector3d& p_enu) const {
  const RoadCoordinates rc = project(p_enu);
  if (rc.station_m < 0.0 || rc.station_m > length_m()) return -1;
  return lane_at_offset(rc.offset_m);
}

}  // namespace tagnav::geo
