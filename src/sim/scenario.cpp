#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/geo/road_builder.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/sim/profiles.hpp"
#include "yaml_reader.hpp"

namespace tagnav::sim {
namespace {

using detail::MapReader;
using detail::YamlContext;
using math::deg_to_rad;

constexpr double kKmhToMps = 1.0 / 3.6;
constexpr double kMaxSpeedMps = 300.0 / 3.6;  // SPEC §7: 300 km/h is absurd for these roads
constexpr double kLeverTolM = 1e-6;           // antennas exactly on the body outline are inside

// Re-throws an option-validation error at the YAML line of the offending key. `prefix` is
// the YAML path of the options' section; `rename` maps an option name to its YAML key.
template <class F, class R>
void at_yaml(const MapReader& section, F&& check, R&& rename) {
  try {
    check();
  } catch (const Error& e) {
    std::string field = rename(e.where().field);
    const std::string full = section.field(field);
    throw Error(section.context()->file, section.context()->line_of(full), full,
                e.issues().front().message);
  }
}
template <class F>
void at_yaml(const MapReader& section, F&& check) {
  at_yaml(section, std::forward<F>(check), [](const std::string& f) { return f; });
}

// The geo and site validators prefix their fields ("road.radius_m", "layout.spacing_m"):
// keep the last component, which is the YAML key in our section.
std::string last_component(const std::string& field) {
  const auto dot = field.find_last_of('.');
  return dot == std::string::npos ? field : field.substr(dot + 1);
}

// Sensor option names carry SI units (rad), the YAML keys degrees.
std::string sensor_yaml_key(std::string field) {
  if (const auto p = field.find("radps"); p != std::string::npos) field.replace(p, 5, "deg_s");
  if (field.size() > 4 && field.ends_with("_rad")) field.replace(field.size() - 4, 4, "_deg");
  return field;
}

// ---------------------------------------------------------------------------------------
// road

void add_curve(std::vector<CurvatureSegment>& segments, double radius_m, double turn_rad,
               double transition_m) {
  // Mirrors geo::make_road_spec: clothoids of length L in and out, each turning L / (2R).
  const double side = turn_rad > 0.0 ? 1.0 : -1.0;
  const double kappa = side / radius_m;
  const double arc_turn = std::abs(turn_rad) - transition_m / radius_m;
  if (transition_m > 0.0) segments.push_back({transition_m, 0.0, kappa});
  if (arc_turn > 1e-12) segments.push_back({arc_turn * radius_m, kappa, kappa});
  if (transition_m > 0.0) segments.push_back({transition_m, kappa, 0.0});
}

RoadScenario parse_road(MapReader road) {
  RoadScenario out;
  // Lanes.
  if (road.has("lane_widths_m")) {
    out.lane_widths_m = road.numbers("lane_widths_m");
  } else {
    const long long lanes = road.integer("lanes", 1);
    if (lanes < 1 || lanes > 20) road.fail("lanes", "expected 1 to 20 lanes");
    double lane_width = road.number("lane_width_m", 3.5);
    if (road.has("width_m")) {
      if (road.has("lane_width_m")) road.fail("width_m", "give width_m or lane_width_m, not both");
      lane_width = road.number("width_m") / static_cast<double>(lanes);
    }
    out.lane_widths_m.assign(static_cast<std::size_t>(lanes), lane_width);
  }
  for (std::size_t i = 0; i < out.lane_widths_m.size(); ++i) {
    if (!(out.lane_widths_m[i] > 0.0)) road.fail("lane_widths_m", "lane widths must be > 0 m");
  }
  out.tunnel_height_m = road.number("tunnel_height_m", 0.0);
  if (out.tunnel_height_m < 0.0)
    road.fail("tunnel_height_m", "expected a height >= 0 m (0 = open road)");
  if (road.has("start_enu")) {
    const auto p = road.numbers("start_enu", 3);
    out.centreline.start_enu = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  out.centreline.start_heading_rad = deg_to_rad(road.number("start_heading_deg", 0.0));
  if (road.has("origin")) {
    MapReader origin = road.map("origin");
    io::GeodeticOrigin o;
    o.latitude_deg = origin.number("latitude_deg");
    o.longitude_deg = origin.number("longitude_deg");
    o.height_m = origin.number("height_m", 0.0);
    if (std::abs(o.latitude_deg) > 90.0)
      origin.fail("latitude_deg", "expected a latitude in [-90, 90] degrees");
    if (std::abs(o.longitude_deg) > 180.0)
      origin.fail("longitude_deg", "expected a longitude in [-180, 180] degrees");
    origin.finish();
    out.origin = o;
  }
  // Gradient: a constant, or a profile linearly interpolated (parabolic vertical curves).
  if (road.has("gradient_profile")) {
    if (road.has("gradient")) road.fail("gradient", "give gradient or gradient_profile, not both");
    const YAML::Node list = road.node("gradient_profile");
    if (!list.IsSequence() || list.size() == 0) {
      road.fail_at(list, road.field("gradient_profile"),
                   "expected a list of {distance_m, gradient}");
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader point(list[i], road.context(),
                      road.field("gradient_profile[" + std::to_string(i) + "]"));
      GradientPoint g{point.number("distance_m"), point.number("gradient")};
      if (g.distance_m < 0.0) point.fail("distance_m", "expected a distance >= 0 m");
      if (std::abs(g.gradient) > 0.3) point.fail("gradient", "expected |gradient| <= 0.3");
      if (!out.centreline.gradient.empty() &&
          g.distance_m <= out.centreline.gradient.back().distance_m) {
        point.fail("distance_m", "distances must increase along the profile");
      }
      point.finish();
      out.centreline.gradient.push_back(g);
    }
  } else if (road.has("gradient")) {
    const double g = road.number("gradient");
    if (std::abs(g) > 0.3)
      road.fail("gradient", "expected |gradient| <= 0.3 (rise per plan metre)");
    if (g != 0.0) out.centreline.gradient.push_back({0.0, g});
  }

  const std::string shape = road.text("shape", "straight");
  auto& segments = out.centreline.segments;
  if (shape == "segments") {
    const YAML::Node list = road.node("segments");
    if (!list.IsDefined() || !list.IsSequence() || list.size() == 0) {
      road.fail("segments",
                "shape 'segments' needs a list of {straight: L} / {arc: ...} / {clothoid: ...}");
    }
    double kappa = 0.0;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = road.field("segments[" + std::to_string(i) + "]");
      MapReader item(list[i], road.context(), path);
      if (item.has("straight")) {
        const double length = item.number("straight");
        if (!(length > 0.0)) item.fail("straight", "expected a length > 0 m");
        segments.push_back({length, 0.0, 0.0});
        kappa = 0.0;
      } else if (item.has("arc")) {
        MapReader arc = item.map("arc");
        const double radius = arc.number("radius_m");
        const double turn = arc.number("turn_deg");
        if (!(radius > 0.0)) arc.fail("radius_m", "expected a radius > 0 m");
        if (turn == 0.0 || std::abs(turn) > 360.0)
          arc.fail("turn_deg", "expected a turn in [-360, 0) or (0, 360] degrees (+ left)");
        kappa = (turn > 0.0 ? 1.0 : -1.0) / radius;
        segments.push_back({radius * deg_to_rad(std::abs(turn)), kappa, kappa});
        arc.finish();
      } else if (item.has("clothoid")) {
        MapReader clothoid = item.map("clothoid");
        const double length = clothoid.number("length_m");
        const double end = clothoid.number("end_curvature_per_m");
        if (!(length > 0.0)) clothoid.fail("length_m", "expected a length > 0 m");
        segments.push_back({length, kappa, end});
        kappa = end;
        clothoid.finish();
      } else {
        road.fail_at(list[i], path, "expected one of straight, arc, clothoid");
      }
      item.finish();
    }
  } else {
    geo::RoadShapeOptions shape_options;
    at_yaml(
        road, [&] { shape_options.shape = geo::parse_road_shape(shape, "road.shape"); },
        last_component);
    shape_options.length_m = road.number("length_m", shape_options.length_m);
    shape_options.entry_length_m = road.number("entry_length_m", shape_options.entry_length_m);
    shape_options.exit_length_m = road.number("exit_length_m", shape_options.exit_length_m);
    shape_options.radius_m = road.number("radius_m", shape_options.radius_m);
    shape_options.turn_deg = road.number("turn_deg", shape_options.turn_deg);
    shape_options.turn_left = road.boolean("turn_left", shape_options.turn_left);
    shape_options.transition_length_m =
        road.number("transition_length_m", shape_options.transition_length_m);
    shape_options.lane_widths_m = out.lane_widths_m;
    shape_options.tunnel_height_m = out.tunnel_height_m;
    at_yaml(
        road, [&] { shape_options.validate(); }, last_component);
    const double side = shape_options.turn_left ? 1.0 : -1.0;
    const double turn =
        deg_to_rad(shape_options.shape == geo::RoadShape::kCorner ? 90.0 : shape_options.turn_deg);
    const double radius = shape_options.radius_m;
    const double transition = shape_options.transition_length_m;
    auto straight = [&](double length) {
      if (length > 0.0) segments.push_back({length, 0.0, 0.0});
    };
    switch (shape_options.shape) {
      case geo::RoadShape::kStraight:
        straight(shape_options.length_m);
        break;
      case geo::RoadShape::kArc:
      case geo::RoadShape::kCorner:
        straight(shape_options.entry_length_m);
        add_curve(segments, radius, side * turn, transition);
        straight(shape_options.exit_length_m);
        break;
      case geo::RoadShape::kSCurve:
        straight(shape_options.entry_length_m);
        add_curve(segments, radius, side * turn, transition);
        add_curve(segments, radius, -side * turn, transition);
        straight(shape_options.exit_length_m);
        break;
      case geo::RoadShape::kStraightThenCurve:
        straight(shape_options.entry_length_m);
        add_curve(segments, radius, side * turn, transition);
        break;
    }
  }
  double total_m = 0.0;
  for (const auto& segment : segments) total_m += segment.length_m;
  if (!(total_m <= kMaxCentrelineLengthM)) {
    std::ostringstream message;
    message << "the road is " << total_m / 1e3 << " km long; at most "
            << kMaxCentrelineLengthM / 1e3 << " km (a 5-hour drive at 100 km/h)";
    road.fail(shape == "segments" ? "segments" : "shape", message.str());
  }
  road.finish();
  return out;
}

// ---------------------------------------------------------------------------------------
// tags

void read_range(MapReader& item, site::StationRange& range) {
  range.start_station_m = item.number("start_station_m", 0.0);
  if (item.has("end_station_m")) range.end_station_m = item.number("end_station_m");
}

TagLayoutScenario parse_layout(MapReader item, double default_tag_height_m) {
  TagLayoutScenario out;
  const std::string layout = item.text("layout");
  if (layout == "boundaries") {
    out.kind = TagLayoutScenario::Kind::kBoundaries;
    auto& o = out.boundaries;
    o.spacing_m = item.number("spacing_m");
    const std::string set = item.text("boundaries", "all");
    at_yaml(
        item, [&] { o.boundaries = site::parse_boundary_set(set, "boundaries"); }, last_component);
    read_range(item, o.range);
    o.height_m = item.number("height_m", 0.0);
    at_yaml(
        item, [&] { o.validate(); }, last_component);
  } else if (layout == "walls") {
    out.kind = TagLayoutScenario::Kind::kWalls;
    auto& o = out.walls;
    o.spacing_m = item.number("spacing_m", 6.0);
    read_range(item, o.range);
    o.mounting_height_m = item.number("mounting_height_m", default_tag_height_m);
    o.wall_clearance_m = item.number("wall_clearance_m", 0.0);
    o.stagger_m = item.number("stagger_m", 0.0);
    at_yaml(
        item, [&] { o.validate(); }, last_component);
  } else if (layout == "clustered") {
    out.kind = TagLayoutScenario::Kind::kClustered;
    auto& o = out.clustered;
    o.group_period_m = item.number("group_period_m", 30.0);
    o.tag_spacing_m = item.number("tag_spacing_m", 6.0);
    const long long per_wall = item.integer("tags_per_wall", 2);
    if (per_wall < 1 || per_wall > 1000)
      item.fail("tags_per_wall", "expected 1 to 1000 tags per wall");
    o.tags_per_wall = static_cast<int>(per_wall);
    read_range(item, o.range);
    o.mounting_height_m = item.number("mounting_height_m", default_tag_height_m);
    o.wall_clearance_m = item.number("wall_clearance_m", 0.0);
    at_yaml(
        item, [&] { o.validate(); }, last_component);
  } else if (layout == "explicit") {
    out.kind = TagLayoutScenario::Kind::kExplicit;
    const YAML::Node list = item.node("tags");
    if (!list.IsDefined() || !list.IsSequence() || list.size() == 0) {
      item.fail_at(list.IsDefined() ? list : YAML::Node(), item.field("tags"),
                   "expected a list of {id, position: [x, y, z]}");
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader tag(list[i], item.context(), item.field("tags[" + std::to_string(i) + "]"));
      site::Tag t;
      const long long id = tag.integer("id", -1);
      if (id < 0) tag.fail("id", "expected a tag id >= 0");
      t.id = static_cast<io::TagId>(id);
      const auto p = tag.numbers("position", 3);
      t.position_enu = Eigen::Vector3d(p[0], p[1], p[2]);
      tag.finish();
      out.explicit_tags.push_back(t);
    }
  } else {
    item.fail("layout", "unknown layout '" + layout +
                            "' (expected boundaries, walls, clustered or explicit)");
  }
  if (item.has("first_id")) {
    const long long first = item.integer("first_id", 1);
    if (first < 0) item.fail("first_id", "expected an id >= 0");
    out.boundaries.first_id = out.walls.first_id = out.clustered.first_id =
        static_cast<io::TagId>(first);
  } else {
    item.node("first_id");  // known key
    out.boundaries.first_id = out.walls.first_id = out.clustered.first_id =
        0;  // 0 = continue numbering
  }
  item.finish();
  return out;
}

// ---------------------------------------------------------------------------------------
// motion

double speed_value(MapReader& map, const std::string& stem, bool required, double fallback) {
  const std::string kmh = stem + "_kmh", mps = stem + "_mps";
  if (map.has(kmh) && map.has(mps)) map.fail(kmh, "give " + kmh + " or " + mps + ", not both");
  double v = fallback;
  if (map.has(kmh))
    v = map.number(kmh) * kKmhToMps;
  else if (map.has(mps))
    v = map.number(mps);
  else if (required)
    map.fail(kmh, "missing " + kmh + " (or " + mps + ")");
  else {
    map.node(kmh);
    map.node(mps);
  }
  if (v < 0.0 || v > kMaxSpeedMps)
    map.fail(map.has(kmh) ? kmh : mps, "expected a speed in [0, 300] km/h");
  return v;
}

double lane_centre(const std::vector<double>& widths, long long lane) {
  double width = 0.0;
  for (double w : widths) width += w;
  double offset = -0.5 * width;
  for (long long i = 0; i < lane; ++i) offset += widths[static_cast<std::size_t>(i)];
  return offset + 0.5 * widths[static_cast<std::size_t>(lane)];
}

MotionSpec parse_motion(MapReader motion, const RoadScenario& road, const Centreline& centreline,
                        double vehicle_length_m) {
  MotionSpec out;
  const double road_length = centreline.station_length_m();
  double width = 0.0;
  for (double w : road.lane_widths_m) width += w;
  const auto lanes = static_cast<long long>(road.lane_widths_m.size());
  auto lane_offset = [&](MapReader& map, const std::string& lane_key, const std::string& offset_key,
                         double fallback) {
    if (map.has(lane_key) && map.has(offset_key))
      map.fail(lane_key, "give " + lane_key + " or " + offset_key + ", not both");
    if (map.has(lane_key)) {
      const long long lane = map.integer(lane_key, 0);
      if (lane < 0 || lane >= lanes) {
        map.fail(lane_key, "lane " + std::to_string(lane) + " is beyond the road (lanes 0.." +
                               std::to_string(lanes - 1) + ")");
      }
      return lane_centre(road.lane_widths_m, lane);
    }
    map.node(lane_key);
    const double offset = map.number(offset_key, fallback);
    if (std::abs(offset) > 0.5 * width) {
      map.fail(offset_key, "offset " + std::to_string(offset) +
                               " m is beyond the road (|offset| <= " + std::to_string(0.5 * width) +
                               " m)");
    }
    return offset;
  };

  out.start_station_m = motion.number("start_station_m", 0.0);
  if (out.start_station_m < 0.0 || out.start_station_m >= road_length) {
    motion.fail("start_station_m",
                "expected a station in [0, " + std::to_string(road_length) + ") m");
  }
  out.start_offset_m =
      lane_offset(motion, "start_lane", "start_offset_m", lane_centre(road.lane_widths_m, 0));
  out.end_station_m = motion.number(
      "end_station_m", std::max(out.start_station_m, road_length - 0.5 * vehicle_length_m));
  if (out.end_station_m <= out.start_station_m || out.end_station_m > road_length) {
    motion.fail("end_station_m",
                "expected a station in (start_station_m, " + std::to_string(road_length) + "] m");
  }
  out.duration_s = motion.number("duration_s", 0.0);
  if (out.duration_s < 0.0 || out.duration_s > 86400.0)
    motion.fail("duration_s", "expected 0 < duration <= 86400 s (0 = until end_station_m)");
  out.initial_speed_mps = speed_value(motion, "initial_speed", true, 0.0);

  double v = out.initial_speed_mps;
  const YAML::Node phases = motion.node("speed");
  if (phases.IsDefined()) {
    if (!phases.IsSequence())
      motion.fail("speed", "expected a list of phases {kind, duration_s, to_kmh}");
    for (std::size_t i = 0; i < phases.size(); ++i) {
      MapReader phase(phases[i], motion.context(),
                      motion.field("speed[" + std::to_string(i) + "]"));
      SpeedPhase p;
      const std::string kind = phase.text("kind");
      if (kind == "constant") {
        p.kind = SpeedPhaseKind::kConstant;
        p.duration_s = phase.number("duration_s");
        phase.node("to_kmh");
      } else if (kind == "accelerate" || kind == "decelerate") {
        p.kind = kind == "accelerate" ? SpeedPhaseKind::kAccelerate : SpeedPhaseKind::kDecelerate;
        p.target_speed_mps = speed_value(phase, "to", true, 0.0);
        const double dv = p.target_speed_mps - v;
        if (p.kind == SpeedPhaseKind::kAccelerate && !(dv > 0.0)) {
          phase.fail("to_kmh", "accelerate needs a target above the current speed (" +
                                   std::to_string(v * 3.6) + " km/h)");
        }
        if (p.kind == SpeedPhaseKind::kDecelerate && !(dv < 0.0)) {
          phase.fail("to_kmh", "decelerate needs a target below the current speed (" +
                                   std::to_string(v * 3.6) + " km/h)");
        }
        if (phase.has("accel_mps2")) {
          if (phase.has("duration_s"))
            phase.fail("accel_mps2", "give duration_s or accel_mps2, not both");
          const double a = phase.number("accel_mps2");
          if (!(a > 0.0) || a > 20.0)
            phase.fail("accel_mps2", "expected a mean acceleration magnitude in (0, 20] m/s^2");
          p.duration_s = std::abs(dv) / a;
        } else {
          p.duration_s = phase.number("duration_s");
        }
        v = p.target_speed_mps;
      } else {
        phase.fail("kind", "unknown speed phase '" + kind +
                               "' (expected constant, accelerate or decelerate)");
      }
      if (!(p.duration_s > 0.0) || p.duration_s > 86400.0)
        phase.fail("duration_s", "expected a duration in (0, 86400] s");
      phase.finish();
      out.phases.push_back(p);
    }
  }
  if (v == 0.0 && out.duration_s == 0.0) {
    motion.fail("duration_s", "the vehicle ends at standstill: give duration_s to end the drive");
  }

  // Lane changes: validated against the road, and durations turned into lengths with the
  // speed the vehicle has when it reaches the start station.
  const YAML::Node changes = motion.node("lane_changes");
  if (changes.IsDefined()) {
    if (!changes.IsSequence())
      motion.fail("lane_changes", "expected a list of {start_station_m, to_lane, length_m}");
    const Trajectory provisional(centreline, out);
    double previous_end = out.start_station_m;
    for (std::size_t i = 0; i < changes.size(); ++i) {
      MapReader change(changes[i], motion.context(),
                       motion.field("lane_changes[" + std::to_string(i) + "]"));
      LaneChange c;
      c.start_station_m = change.number("start_station_m");
      if (c.start_station_m < previous_end) {
        change.fail("start_station_m",
                    "a lane change must start after the drive's start and after the previous "
                    "change ends (" +
                        std::to_string(previous_end) + " m)");
      }
      c.to_offset_m = lane_offset(change, "to_lane", "to_offset_m", std::nan(""));
      if (std::isnan(c.to_offset_m)) change.fail("to_lane", "missing to_lane (or to_offset_m)");
      if (change.has("length_m") && change.has("duration_s"))
        change.fail("length_m", "give length_m or duration_s, not both");
      if (change.has("duration_s")) {
        const double duration = change.number("duration_s");
        if (!(duration > 0.0)) change.fail("duration_s", "expected a duration > 0 s");
        // Time at which the start station is reached (station is non-decreasing in time).
        double lo = 0.0, hi = provisional.duration_s();
        if (provisional.at(hi).station_m < c.start_station_m) {
          change.fail("start_station_m",
                      "the drive ends before station " + std::to_string(c.start_station_m) + " m");
        }
        for (int it = 0; it < 60; ++it) {
          const double mid = 0.5 * (lo + hi);
          (provisional.at(mid).station_m < c.start_station_m ? lo : hi) = mid;
        }
        c.length_m = duration * std::max(provisional.at(hi).speed_mps, 0.1);
        change.node("length_m");
      } else {
        change.node("duration_s");
        c.length_m = change.number("length_m");
        if (!(c.length_m > 0.0)) change.fail("length_m", "expected a length > 0 m");
      }
      if (c.start_station_m + c.length_m > out.end_station_m) {
        change.fail("start_station_m", "the lane change ends at station " +
                                           std::to_string(c.start_station_m + c.length_m) +
                                           " m, beyond the end of the drive (" +
                                           std::to_string(out.end_station_m) + " m)");
      }
      previous_end = c.start_station_m + c.length_m;
      change.finish();
      out.lane_changes.push_back(c);
    }
  }
  motion.finish();
  return out;
}

// ---------------------------------------------------------------------------------------
// channel and sensors

// `outages: [{start_s, duration_s}]` of a channel or a sensor section, appended to `out`.
void parse_outages(MapReader& section, std::vector<Outage>& out) {
  const YAML::Node outages = section.node("outages");
  if (!outages.IsDefined()) return;
  if (!outages.IsSequence()) section.fail("outages", "expected a list of {start_s, duration_s}");
  for (std::size_t i = 0; i < outages.size(); ++i) {
    MapReader outage(outages[i], section.context(),
                     section.field("outages[" + std::to_string(i) + "]"));
    Outage o{outage.number("start_s"), outage.number("duration_s")};
    if (o.start_s < 0.0) outage.fail("start_s", "expected a time >= 0 s");
    if (!(o.duration_s > 0.0)) outage.fail("duration_s", "expected a duration > 0 s");
    outage.finish();
    out.push_back(o);
  }
}

void parse_channel(MapReader channel, ChannelOptions& c, const RoadScenario& road) {
  const std::string propagation = channel.text(
      "propagation", c.propagation == PropagationModel::kImage ? "image" : "log_distance");
  if (propagation == "log_distance")
    c.propagation = PropagationModel::kLogDistance;
  else if (propagation == "image")
    c.propagation = PropagationModel::kImage;
  else
    channel.fail("propagation",
                 "unknown model '" + propagation + "' (expected log_distance or image)");
  c.r1_dbm = channel.number("r1_dbm", c.r1_dbm);
  c.r1_spread_db = channel.number("r1_spread_db", c.r1_spread_db);
  c.path_loss_exponent = channel.number("path_loss_exponent", c.path_loss_exponent);
  c.shadowing_sigma_db = channel.number("shadowing_sigma_db", c.shadowing_sigma_db);
  c.shadowing_decorrelation_m =
      channel.number("shadowing_decorrelation_m", c.shadowing_decorrelation_m);
  const std::string fading =
      channel.text("fading", c.fading == FadingModel::kNone
                                 ? "none"
                                 : (c.fading == FadingModel::kRayleigh ? "rayleigh" : "rician"));
  if (fading == "none")
    c.fading = FadingModel::kNone;
  else if (fading == "rayleigh")
    c.fading = FadingModel::kRayleigh;
  else if (fading == "rician")
    c.fading = FadingModel::kRician;
  else
    channel.fail("fading", "unknown fading '" + fading + "' (expected none, rayleigh or rician)");
  c.rician_k_db = channel.number("rician_k_db", c.rician_k_db);
  {
    MapReader image = channel.map("image");
    double width = 0.0;
    for (double w : road.lane_widths_m) width += w;
    c.image.width_m = image.number("width_m", c.image.width_m > 0.0 ? c.image.width_m : width);
    c.image.height_m =
        image.number("height_m", c.image.height_m > 0.0 ? c.image.height_m : road.tunnel_height_m);
    c.image.wall_reflection = image.number("wall_reflection", c.image.wall_reflection);
    c.image.floor_reflection = image.number("floor_reflection", c.image.floor_reflection);
    c.image.ceiling_reflection = image.number("ceiling_reflection", c.image.ceiling_reflection);
    const long long order = image.integer("max_order", c.image.max_order);
    if (order < 0 || order > 10) image.fail("max_order", "expected 0 <= order <= 10");
    c.image.max_order = static_cast<int>(order);
    c.image.frequency_hz = image.number("frequency_mhz", c.image.frequency_hz / 1e6) * 1e6;
    image.finish();
  }
  c.sensitivity_dbm = channel.number("sensitivity_dbm", c.sensitivity_dbm);
  c.max_range_m = channel.number("max_range_m", c.max_range_m);
  const std::string unit =
      channel.text("unit", c.unit == io::RssiUnit::kDbm ? "dbm" : "normalised255");
  if (unit == "dbm")
    c.unit = io::RssiUnit::kDbm;
  else if (unit == "normalised255")
    c.unit = io::RssiUnit::kNormalised255;
  else
    channel.fail("unit", "unknown unit '" + unit + "' (expected dbm or normalised255)");
  c.normalised_dbm_at_0 = channel.number("normalised_dbm_at_0", c.normalised_dbm_at_0);
  c.normalised_dbm_at_255 = channel.number("normalised_dbm_at_255", c.normalised_dbm_at_255);
  c.quantisation_step = channel.number("quantisation_step", c.quantisation_step);
  c.tx_interval_s = channel.number("tx_interval_s", c.tx_interval_s);
  c.tx_jitter_s = channel.number("tx_jitter_s", c.tx_jitter_s);
  c.air_time_s = channel.number("air_time_s", c.air_time_s);
  c.capture_threshold_db = channel.number_or_inf("capture_threshold_db", c.capture_threshold_db);
  c.dead_tag_fraction = channel.number("dead_tag_fraction", c.dead_tag_fraction);
  c.outlier_probability = channel.number("outlier_probability", c.outlier_probability);
  c.outlier_sigma_db = channel.number("outlier_sigma_db", c.outlier_sigma_db);
  c.outlier_offset_db = channel.number("outlier_offset_db", c.outlier_offset_db);
  c.outage_rate_per_min = channel.number("outage_rate_per_min", c.outage_rate_per_min);
  c.outage_mean_duration_s = channel.number("outage_mean_duration_s", c.outage_mean_duration_s);
  c.write_tag_r1 = channel.boolean("write_tag_r1", c.write_tag_r1);
  c.present = channel.boolean("present", c.present);
  parse_outages(channel, c.outages);
  channel.finish();
  at_yaml(channel, [&] { c.validate(); });
}

void parse_sensors(MapReader sensors, SensorOptions& s) {
  {
    MapReader imu = sensors.map("imu");
    auto& o = s.imu;
    o.present = imu.boolean("present", o.present);
    o.rate_hz = imu.number("rate_hz", o.rate_hz);
    o.accel_noise_mps2 = imu.number("accel_noise_mps2", o.accel_noise_mps2);
    o.gyro_noise_radps =
        deg_to_rad(imu.number("gyro_noise_deg_s", math::rad_to_deg(o.gyro_noise_radps)));
    o.accel_bias_mps2 = imu.number("accel_bias_mps2", o.accel_bias_mps2);
    o.accel_bias_walk_mps2_per_sqrt_s =
        imu.number("accel_bias_walk_mps2_per_sqrt_s", o.accel_bias_walk_mps2_per_sqrt_s);
    o.gyro_bias_radps =
        deg_to_rad(imu.number("gyro_bias_deg_s", math::rad_to_deg(o.gyro_bias_radps)));
    o.gyro_bias_walk_radps_per_sqrt_s = deg_to_rad(imu.number(
        "gyro_bias_walk_deg_s_per_sqrt_s", math::rad_to_deg(o.gyro_bias_walk_radps_per_sqrt_s)));
    parse_outages(imu, o.outages);
    imu.finish();
    at_yaml(
        imu, [&] { o.validate(); }, sensor_yaml_key);
  }
  {
    MapReader wheel = sensors.map("wheel");
    auto& o = s.wheel;
    o.present = wheel.boolean("present", o.present);
    o.rate_hz = wheel.number("rate_hz", o.rate_hz);
    o.noise_mps = wheel.number("noise_mps", o.noise_mps);
    o.scale_factor_error = wheel.number("scale_factor_error", o.scale_factor_error);
    o.scale_factor_sigma = wheel.number("scale_factor_sigma", o.scale_factor_sigma);
    wheel.finish();
    at_yaml(
        wheel, [&] { o.validate(); }, sensor_yaml_key);
  }
  {
    MapReader compass = sensors.map("compass");
    auto& o = s.compass;
    o.present = compass.boolean("present", o.present);
    o.rate_hz = compass.number("rate_hz", o.rate_hz);
    o.noise_rad = deg_to_rad(compass.number("noise_deg", math::rad_to_deg(o.noise_rad)));
    o.bias_rad = deg_to_rad(compass.number("bias_deg", math::rad_to_deg(o.bias_rad)));
    o.bias_sigma_rad =
        deg_to_rad(compass.number("bias_sigma_deg", math::rad_to_deg(o.bias_sigma_rad)));
    o.disturbance_sigma_rad = deg_to_rad(
        compass.number("disturbance_sigma_deg", math::rad_to_deg(o.disturbance_sigma_rad)));
    o.disturbance_decorrelation_m =
        compass.number("disturbance_decorrelation_m", o.disturbance_decorrelation_m);
    compass.finish();
    at_yaml(
        compass, [&] { o.validate(); }, sensor_yaml_key);
  }
  // Format version 2 sensors: off unless `present: true` (existing scenarios are unchanged).
  {
    MapReader ranges = sensors.map("ranges");
    auto& o = s.ranges;
    o.present = ranges.boolean("present", o.present);
    o.rate_hz = ranges.number("rate_hz", o.rate_hz);
    const long long antenna = ranges.integer("antenna", o.antenna);
    if (antenna < 0 || antenna > 1023) ranges.fail("antenna", "expected an antenna index >= 0");
    o.antenna = static_cast<int>(antenna);
    o.noise_m = ranges.number("noise_m", o.noise_m);
    o.max_range_m = ranges.number("max_range_m", o.max_range_m);
    o.dropout_probability = ranges.number("dropout_probability", o.dropout_probability);
    o.nlos_probability = ranges.number("nlos_probability", o.nlos_probability);
    o.nlos_bias_mean_m = ranges.number("nlos_bias_mean_m", o.nlos_bias_mean_m);
    o.write_sigma = ranges.boolean("write_sigma", o.write_sigma);
    parse_outages(ranges, o.outages);
    ranges.finish();
    at_yaml(
        ranges, [&] { o.validate(); }, sensor_yaml_key);
  }
  {
    MapReader gnss = sensors.map("gnss");
    auto& o = s.gnss;
    o.present = gnss.boolean("present", o.present);
    o.rate_hz = gnss.number("rate_hz", o.rate_hz);
    o.noise_h_m = gnss.number("noise_h_m", o.noise_h_m);
    o.noise_v_m = gnss.number("noise_v_m", o.noise_v_m);
    o.height = gnss.boolean("height", o.height);
    o.correlation_time_s = gnss.number("correlation_time_s", o.correlation_time_s);
    o.min_reported_sigma_m = gnss.number("min_reported_sigma_m", o.min_reported_sigma_m);
    o.velocity = gnss.boolean("velocity", o.velocity);
    o.speed_noise_mps = gnss.number("speed_noise_mps", o.speed_noise_mps);
    o.course_noise_rad =
        deg_to_rad(gnss.number("course_noise_deg", math::rad_to_deg(o.course_noise_rad)));
    o.course_min_speed_mps = gnss.number("course_min_speed_mps", o.course_min_speed_mps);
    const YAML::Node covered = gnss.node("covered");
    if (covered.IsDefined()) {
      if (!covered.IsSequence())
        gnss.fail("covered", "expected a list of {start_station_m, end_station_m}");
      for (std::size_t i = 0; i < covered.size(); ++i) {
        MapReader section(covered[i], gnss.context(),
                          gnss.field("covered[" + std::to_string(i) + "]"));
        CoveredSection c{section.number("start_station_m"), section.number("end_station_m")};
        if (c.start_station_m < 0.0) section.fail("start_station_m", "expected a station >= 0 m");
        if (!(c.end_station_m > c.start_station_m))
          section.fail("end_station_m", "expected a station beyond start_station_m");
        section.finish();
        o.covered.push_back(c);
      }
    }
    parse_outages(gnss, o.outages);
    gnss.finish();
    at_yaml(
        gnss, [&] { o.validate(); }, sensor_yaml_key);
  }
  {
    MapReader odometry = sensors.map("odometry");
    auto& o = s.odometry;
    o.present = odometry.boolean("present", o.present);
    o.rate_hz = odometry.number("rate_hz", o.rate_hz);
    o.speed_noise_mps = odometry.number("speed_noise_mps", o.speed_noise_mps);
    o.speed_scale_factor_error =
        odometry.number("speed_scale_factor_error", o.speed_scale_factor_error);
    o.yaw_rate_noise_radps = deg_to_rad(
        odometry.number("yaw_rate_noise_deg_s", math::rad_to_deg(o.yaw_rate_noise_radps)));
    o.yaw_rate_bias_radps =
        deg_to_rad(odometry.number("yaw_rate_bias_deg_s", math::rad_to_deg(o.yaw_rate_bias_radps)));
    odometry.finish();
    at_yaml(
        odometry, [&] { o.validate(); }, sensor_yaml_key);
  }
  sensors.finish();
}

Profile read_profile(MapReader& map, const std::string& key, Profile fallback) {
  if (!map.has(key)) {
    map.node(key);
    return fallback;
  }
  const std::string name = map.text(key);
  Profile profile = fallback;
  at_yaml(
      map, [&] { profile = profile_from_name(name); }, [&](const std::string&) { return key; });
  return profile;
}

}  // namespace

std::vector<Eigen::Vector3d> antenna_preset(const std::string& name, double length_m,
                                            double width_m, double height_m) {
  const double x = 0.5 * length_m, y = 0.5 * width_m, z = height_m;
  if (name == "corners4") {
    // T Table IV note a: front-left, front-right, rear-right, rear-left.
    return {{x, y, z}, {x, -y, z}, {-x, -y, z}, {-x, y, z}};
  }
  if (name == "corners_midsides8") {
    // T Table IV note b: the corners, then the middle of the front, right, rear and left sides.
    return {{x, y, z},   {x, -y, z},   {-x, -y, z},  {-x, y, z},
            {x, 0.0, z}, {0.0, -y, z}, {-x, 0.0, z}, {0.0, y, z}};
  }
  if (name == "centre") return {{0.0, 0.0, z}};
  throw Error("", 0, "vehicle.antennas",
              "unknown antenna preset '" + name +
                  "' (expected corners4, corners_midsides8, centre or a list of [x, y, z])");
}

void Scenario::validate() const {
  channel.validate();
  sensors.validate();
  if (!(groundtruth_rate_hz > 0.0))
    throw Error(source, 0, "groundtruth_rate_hz", "expected a rate > 0 Hz");
  if (vehicle.antennas.empty())
    throw Error(source, 0, "vehicle.antennas", "expected at least one antenna");
  if (sensors.ranges.present &&
      static_cast<std::size_t>(sensors.ranges.antenna) >= vehicle.antennas.size()) {
    throw Error(source, 0, "sensors.ranges.antenna",
                "antenna " + std::to_string(sensors.ranges.antenna) +
                    " does not exist (vehicle.antennas has " +
                    std::to_string(vehicle.antennas.size()) + ")");
  }
}

Scenario parse_scenario(const std::string& yaml_text, const std::string& source_name) {
  auto context = std::make_shared<YamlContext>();
  context->file = source_name;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw Error(source_name, e.mark.line >= 0 ? static_cast<std::size_t>(e.mark.line) + 1 : 0, "",
                "invalid YAML: " + e.msg);
  }
  if (!root.IsMap())
    throw Error(source_name, 1, "",
                "a scenario file must be a YAML mapping (name:, road:, tags:, ...)");
  MapReader top(root, context, "");
  Scenario s;
  s.source = source_name;
  s.name = top.text("name", "");
  s.description = top.text("description", "");
  const long long seed = top.integer("seed", 1);
  if (seed < 0) top.fail("seed", "expected a seed >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  const Profile profile = read_profile(top, "profile", Profile::kTogashi);
  const MountingHeights heights = mounting_heights(profile);
  s.groundtruth_rate_hz = top.number("groundtruth_rate_hz", 0.0);

  top.require("road");
  s.road = parse_road(top.map("road"));
  const Centreline centreline(s.road.centreline);
  geo::Road road(centreline.road_spec(s.road.lane_widths_m, s.road.tunnel_height_m));

  // Vehicle.
  {
    MapReader vehicle = top.map("vehicle");
    auto& v = s.vehicle;
    v.length_m = vehicle.number("length_m", v.length_m);
    v.width_m = vehicle.number("width_m", v.width_m);
    v.height_m = vehicle.number("height_m", v.height_m);
    if (!(v.length_m > 0.0) || v.length_m > 30.0)
      vehicle.fail("length_m", "expected a length in (0, 30] m");
    if (!(v.width_m > 0.0) || v.width_m > 5.0)
      vehicle.fail("width_m", "expected a width in (0, 5] m");
    if (!(v.height_m > 0.0) || v.height_m > 6.0)
      vehicle.fail("height_m", "expected a height in (0, 6] m");
    const double antenna_height =
        vehicle.number("antenna_height_m", std::min(heights.antenna_m, v.height_m));
    const YAML::Node antennas = vehicle.node("antennas");
    if (!antennas.IsDefined() || antennas.IsScalar()) {
      const std::string name =
          antennas.IsDefined() ? antennas.Scalar()
                               : (profile == Profile::kTogashi ? "corners_midsides8" : "centre");
      at_yaml(
          vehicle,
          [&] { v.antennas = antenna_preset(name, v.length_m, v.width_m, antenna_height); },
          last_component);
    } else {
      if (vehicle.has("antenna_height_m"))
        vehicle.fail("antenna_height_m", "antenna_height_m applies to presets only");
      if (!antennas.IsSequence() || antennas.size() == 0) {
        vehicle.fail("antennas", "expected a preset name or a list of [x, y, z] lever arms");
      }
      for (std::size_t i = 0; i < antennas.size(); ++i) {
        const auto p = vehicle.to_numbers(antennas[i],
                                          vehicle.field("antennas[" + std::to_string(i) + "]"), 3);
        v.antennas.emplace_back(p[0], p[1], p[2]);
      }
    }
    for (std::size_t i = 0; i < v.antennas.size(); ++i) {
      const auto& a = v.antennas[i];
      if (std::abs(a.x()) > 0.5 * v.length_m + kLeverTolM ||
          std::abs(a.y()) > 0.5 * v.width_m + kLeverTolM || a.z() < -kLeverTolM ||
          a.z() > v.height_m + kLeverTolM) {
        std::ostringstream message;
        message << "antenna " << i << " at (" << a.x() << ", " << a.y() << ", " << a.z()
                << ") m is outside the car (" << v.length_m << " m x " << v.width_m << " m x "
                << v.height_m << " m: |x| <= length/2, |y| <= width/2, 0 <= z <= height)";
        // A listed lever arm is named with its line; a preset's antennas (`antennas` a name,
        // or absent: the node is then undefined and must not be asked its type) are outside
        // through antenna_height_m when it is given, else through the preset.
        if (antennas.IsDefined() && antennas.IsSequence()) {
          throw Error(context->file, detail::line_of(antennas[i]),
                      vehicle.field("antennas[" + std::to_string(i) + "]"), message.str());
        }
        vehicle.fail(vehicle.has("antenna_height_m") ? "antenna_height_m" : "antennas",
                     message.str());
      }
    }
    vehicle.finish();
  }

  // Tags: one layout or a list of layouts; ids continue from one layout to the next.
  {
    const YAML::Node tags = top.node("tags");
    std::vector<std::pair<YAML::Node, std::string>> items;
    if (!tags.IsDefined()) {
      // no tags: a drive with the in-vehicle sensors only
    } else if (tags.IsSequence()) {
      for (std::size_t i = 0; i < tags.size(); ++i)
        items.emplace_back(tags[i], "tags[" + std::to_string(i) + "]");
    } else if (tags.IsMap()) {
      items.emplace_back(tags, "tags");
    } else if (tags.IsDefined() && !tags.IsNull()) {
      top.fail("tags", "expected a layout mapping or a list of layouts");
    }
    io::TagId next_id = 1;
    std::vector<site::Tag> all;
    for (auto& [node, path] : items) {
      MapReader item(node, context, path);
      TagLayoutScenario layout = parse_layout(item, heights.tag_m);
      if (layout.boundaries.first_id == 0 && !item.has("first_id")) {
        layout.boundaries.first_id = layout.walls.first_id = layout.clustered.first_id = next_id;
      }
      std::vector<site::Tag> generated;
      at_yaml(
          item, [&] { generated = layout_tags(layout, road); }, last_component);
      for (const auto& tag : generated) next_id = std::max(next_id, tag.id + 1);
      all.insert(all.end(), generated.begin(), generated.end());
      try {
        const site::TagDatabase check(all);
      } catch (const Error& e) {
        throw Error(context->file, detail::line_of(node), path,
                    "tag ids collide with an earlier layout: " + e.issues().front().message);
      }
      s.tags.push_back(std::move(layout));
    }
  }

  top.require("motion");
  s.motion = parse_motion(top.map("motion"), s.road, centreline, s.vehicle.length_m);

  // Channel and sensors: a profile, then the keys given.
  {
    MapReader channel = top.map("channel");
    s.channel = channel_profile(read_profile(channel, "profile", profile));
    parse_channel(channel, s.channel, s.road);
  }
  {
    MapReader sensors = top.map("sensors");
    s.sensors = sensor_profile(read_profile(sensors, "profile", profile));
    parse_sensors(sensors, s.sensors);
  }
  if (s.groundtruth_rate_hz == 0.0)
    s.groundtruth_rate_hz = s.sensors.imu.present ? s.sensors.imu.rate_hz : 100.0;
  if (!(s.groundtruth_rate_hz > 0.0) || s.groundtruth_rate_hz > 10000.0) {
    top.fail("groundtruth_rate_hz", "expected a rate in (0, 10000] Hz");
  }
  top.finish();
  return s;
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, 0, "", "cannot open scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scenario(text.str(), path);
}

}  // namespace tagnav::sim
