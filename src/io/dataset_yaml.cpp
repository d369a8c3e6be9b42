#include "dataset_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <set>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_summary.hpp"
#include "text_format.hpp"

namespace tagnav::io::detail {

namespace {

constexpr double kMaxAbsLatitude_deg = 90.0;
constexpr double kMaxAbsLongitude_deg = 180.0;
constexpr double kMaxAbsHeight_m = 1e5;  // 100 km: above any road, inside LocalCartesian's domain
constexpr double kNormalisedMin = 0.0;   // S's reader scale 0..255 (S §6.1)
constexpr double kNormalisedMax = 255.0;
constexpr double kDbmDefaultMin = -130.0;  // below any receiver's sensitivity
constexpr double kDbmDefaultMax = 0.0;     // a received RSSI above 0 dBm is a unit error (SPEC §7)

std::size_t line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0;
}

std::string join(std::initializer_list<std::string_view> names) {
  std::string text;
  for (const auto name : names) {
    if (!text.empty()) text += ", ";
    text += name;
  }
  return text;
}

const char* kind(const YAML::Node& node) {
  if (node.IsMap()) return "a mapping";
  if (node.IsSequence()) return "a list";
  if (node.IsNull()) return "nothing";
  return "a scalar";
}

// A road centreline of many points, lifted out of the text before yaml-cpp sees it: yaml-cpp
// builds a node per scalar and takes ~170 ms for the 18,101 points of an 18 km road
// (docs/performance.md, "## Locate throughput"), more than parsing imu.csv. Only the writer's
// layout qualifies — a line `<indent>centreline:` and after it a run of lines
// `<indent'>- [x, y, z]` (indent' >= indent, the same on every line) whose three entries are
// plain numbers that parse_double accepts within the coordinate limit, no point repeating the
// previous one. Those lines are blanked (line numbers of everything else stay as they were) and
// the points parsed here with the same parse_double yaml-cpp's scalars would get. The result
// is used only when the blanked document reads without a single issue and its road mapping
// (block style) has `centreline` at that line with an empty value; anything else — any error,
// comments or anchors in the block, a flow-style road — is read again from the original text,
// so every message and every value is what the full read gives.
struct LiftedCentreline {
  std::string text;                     // the document with the point lines blanked
  std::size_t key_line = 0;             // 1-based line of `centreline:`
  std::vector<Eigen::Vector3d> points;  // the blanked lines' points, in order
  bool consumed = false;                // read_road took the points
  bool mismatch = false;                // the key at key_line was not an empty road.centreline
};

// Below this many points yaml-cpp is fast enough (< 1 ms) and the full read is kept.
constexpr std::size_t kMinLiftedPoints = 64;

std::string_view strip_right_blanks(std::string_view line) {
  while (!line.empty() && line.back() == ' ') line.remove_suffix(1);
  return line;
}

std::size_t leading_blanks(std::string_view line) {
  std::size_t n = 0;
  while (n < line.size() && line[n] == ' ') ++n;
  return n;
}

// One `- [x, y, z]` item (after its indent): the point, or nullopt when the item is not three
// plain in-limit numbers.
std::optional<Eigen::Vector3d> plain_point(std::string_view item) {
  if (item.size() < 9 || item.substr(0, 3) != "- [" || item.back() != ']') return std::nullopt;
  std::string_view rest = item.substr(3, item.size() - 4);
  Eigen::Vector3d point;
  for (Eigen::Index i = 0; i < 3; ++i) {
    const std::size_t comma = rest.find(',');
    if ((comma == std::string_view::npos) != (i == 2)) return std::nullopt;
    std::string_view piece = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    while (!piece.empty() && piece.front() == ' ') piece.remove_prefix(1);
    while (!piece.empty() && piece.back() == ' ') piece.remove_suffix(1);
    // Characters of a decimal number only: then yaml-cpp's plain scalar is exactly `piece`.
    if (piece.empty() || piece.find_first_not_of("0123456789+-.eE") != std::string_view::npos) {
      return std::nullopt;
    }
    double value = 0.0;
    if (parse_double(piece, value) != NumberStatus::kOk ||
        !(std::abs(value) <= limits::kMaxAbsCoordinate_m)) {
      return std::nullopt;
    }
    point[i] = value;
  }
  return point;
}

std::optional<LiftedCentreline> lift_centreline(std::string_view text) {
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = strip_right_blanks(text.substr(pos, end - pos));
    ++line_no;
    const std::size_t indent = leading_blanks(line);
    if (indent > 0 && line.substr(indent) == "centreline:") {
      LiftedCentreline lifted;
      lifted.key_line = line_no;
      const std::size_t block_begin = end + 1;
      std::size_t item_indent = 0;
      std::size_t cursor = block_begin;
      while (cursor < text.size()) {
        const std::size_t item_end = std::min(text.find('\n', cursor), text.size());
        const std::string_view item_line = text.substr(cursor, item_end - cursor);
        const std::size_t item_at = leading_blanks(item_line);
        if (item_at < indent || (!lifted.points.empty() && item_at != item_indent)) break;
        const auto point = plain_point(item_line.substr(item_at));
        if (!point) break;
        if (!lifted.points.empty() && *point == lifted.points.back()) return std::nullopt;
        item_indent = item_at;
        lifted.points.push_back(*point);
        cursor = item_end + 1;
      }
      if (lifted.points.size() < kMinLiftedPoints) return std::nullopt;
      const std::size_t block_end = std::min(cursor, text.size());
      lifted.text.reserve(text.size() - (block_end - block_begin) + lifted.points.size());
      lifted.text.append(text.substr(0, block_begin));
      lifted.text.append(lifted.points.size(), '\n');
      if (block_end < text.size()) lifted.text.append(text.substr(block_end));
      return lifted;
    }
    pos = end + 1;
  }
  return std::nullopt;
}

// Checks one dataset.yaml node at a time, logging problems with the node's line and the
// dotted key path as the field.
class MetaReader {
 public:
  MetaReader(const std::string& file, IssueLog& log, LiftedCentreline* lifted)
      : file_(file), log_(log), lifted_(lifted) {}

  void error(const YAML::Node& node, const std::string& path, std::string message) {
    log_.error(file_, line_of(node), path, std::move(message));
  }

  // Iterates a mapping: on_key(key, value, path) for every known key; unknown and
  // duplicate keys are errors (a typo would otherwise silently drop a setting).
  template <class OnKey>
  void for_each_key(const YAML::Node& map, const std::string& path,
                    std::initializer_list<std::string_view> known, OnKey&& on_key) {
    if (!map.IsMap()) {
      error(map, path,
            std::string("expected a mapping with keys ") + join(known) + ", found " + kind(map));
      return;
    }
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node key = it->first;
      const YAML::Node value = it->second;
      if (!key.IsScalar()) {
        error(key, path, "expected a plain key, found " + std::string(kind(key)));
        continue;
      }
      const std::string& name = key.Scalar();
      const std::string key_path = path.empty() ? name : path + "." + name;
      bool is_known = false;
      for (const auto candidate : known) is_known = is_known || candidate == name;
      if (!is_known) {
        error(key, key_path,
              "unknown key " + quote(name) + " (expected one of: " + join(known) + ")");
        continue;
      }
      if (!seen.insert(name).second) {
        error(key, key_path, "duplicate key");
        continue;
      }
      key_line_ = line_of(key);
      on_key(name, value, key_path);
    }
  }

  std::optional<double> number(const YAML::Node& node, const std::string& path, double min,
                               double max, std::string_view unit) {
    if (!node.IsScalar()) {
      error(node, path, "expected a number, found " + std::string(kind(node)));
      return std::nullopt;
    }
    double value = 0.0;
    switch (parse_double(node.Scalar(), value)) {
      case NumberStatus::kOk:
        break;
      case NumberStatus::kNonFinite:
        error(node, path, quote(node.Scalar()) + " is not finite (expected a finite number)");
        return std::nullopt;
      case NumberStatus::kOutOfRange:
        error(node, path, quote(node.Scalar()) + " overflows a double");
        return std::nullopt;
      case NumberStatus::kEmpty:
      case NumberStatus::kBad:
        error(node, path, "bad number " + quote(node.Scalar()) + " (expected a decimal number)");
        return std::nullopt;
    }
    if (value < min || value > max) {
      error(node, path,
            format_double(value) + " outside the valid range [" + format_double(min) + ", " +
                format_double(max) + "]" + (unit.empty() ? "" : " ") + std::string(unit));
      return std::nullopt;
    }
    return value;
  }

  std::optional<Eigen::Vector3d> vector3(const YAML::Node& node, const std::string& path,
                                         double max_abs, std::string_view unit) {
    if (!node.IsSequence() || node.size() != 3) {
      error(node, path,
            "expected a list of 3 numbers [x, y, z], found " +
                (node.IsSequence() ? std::to_string(node.size()) + " items"
                                   : std::string(kind(node))));
      return std::nullopt;
    }
    Eigen::Vector3d out;
    bool ok = true;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto value =
          number(node[i], path + "[" + std::to_string(i) + "]", -max_abs, max_abs, unit);
      ok = ok && value.has_value();
      if (value) out[static_cast<Eigen::Index>(i)] = *value;
    }
    if (!ok) return std::nullopt;
    return out;
  }

  void read(const YAML::Node& root, DatasetMeta& meta, DeclaredSensors& declared) {
    bool has_version = false;
    // The version decides which keys exist, wherever format_version stands in the file: a
    // version-1 file is read with version 1's keys (the version-2 sensors are unknown keys).
    const int version = peek_version(root);
    for_each_key(root, "",
                 {"format_version", "origin", "rssi", "vehicle", "sensors", "road", "provenance"},
                 [&](const std::string& key, const YAML::Node& value, const std::string& path) {
                   if (key == "format_version") {
                     has_version = true;
                     read_version(value, path, meta);
                   } else if (key == "origin") {
                     read_origin(value, path, meta);
                   } else if (key == "rssi") {
                     read_rssi(value, path, meta);
                   } else if (key == "vehicle") {
                     read_vehicle(value, path, meta);
                   } else if (key == "sensors") {
                     read_sensors(value, path, version, meta, declared);
                   } else if (key == "road") {
                     read_road(value, path, meta);
                   } else {
                     read_provenance(value, meta);
                   }
                 });
    if (root.IsMap() && !has_version) {
      log_.error(
          file_, 1, "format_version",
          "missing (expected 'format_version: " + std::to_string(kDatasetFormatVersion) + "')");
    }
  }

 private:
  // The supported version root.format_version names, else the newest (its errors are
  // reported by read_version).
  static int peek_version(const YAML::Node& root) {
    if (!root.IsMap()) return kDatasetFormatVersion;
    const YAML::Node value = root["format_version"];
    std::int64_t version = 0;
    if (!value || !value.IsScalar() || parse_int(value.Scalar(), version) != NumberStatus::kOk ||
        version < kMinDatasetFormatVersion || version > kDatasetFormatVersion) {
      return kDatasetFormatVersion;
    }
    return static_cast<int>(version);
  }

  void read_version(const YAML::Node& value, const std::string& path, DatasetMeta& meta) {
    std::int64_t version = 0;
    const std::string supported =
        std::to_string(kMinDatasetFormatVersion) + " to " + std::to_string(kDatasetFormatVersion);
    if (!value.IsScalar() || parse_int(value.Scalar(), version) != NumberStatus::kOk) {
      error(value, path, "expected an integer format version (" + supported + ")");
      return;
    }
    if (version < kMinDatasetFormatVersion || version > kDatasetFormatVersion) {
      error(value, path,
            "unsupported format version " + std::to_string(version) +
                " (this build reads versions " + supported + ")");
      return;
    }
    meta.format_version = static_cast<int>(version);
  }

  void read_origin(const YAML::Node& value, const std::string& path, DatasetMeta& meta) {
    GeodeticOrigin origin;
    int found = 0;
    bool ok = true;
    for_each_key(value, path, {"latitude_deg", "longitude_deg", "height_m"},
                 [&](const std::string& key, const YAML::Node& node, const std::string& key_path) {
                   std::optional<double> number_value;
                   if (key == "latitude_deg") {
                     number_value =
                         number(node, key_path, -kMaxAbsLatitude_deg, kMaxAbsLatitude_deg, "deg");
                     if (number_value) origin.latitude_deg = *number_value;
                   } else if (key == "longitude_deg") {
                     number_value =
                         number(node, key_path, -kMaxAbsLongitude_deg, kMaxAbsLongitude_deg, "deg");
                     if (number_value) origin.longitude_deg = *number_value;
                   } else {
                     number_value = number(node, key_path, -kMaxAbsHeight_m, kMaxAbsHeight_m, "m");
                     if (number_value) origin.height_m = *number_value;
                   }
                   ok = ok && number_value.has_value();
                   ++found;
                 });
    if (value.IsMap() && found != 3) {
      error(value, path, "expected all of latitude_deg, longitude_deg, height_m");
      return;
    }
    if (ok && value.IsMap()) meta.origin = origin;
  }

  void read_rssi(const YAML::Node& value, const std::string& path, DatasetMeta& meta) {
    std::optional<double> min, max;
    std::optional<RssiUnit> unit;
    const YAML::Node* range_node = nullptr;
    YAML::Node min_node, max_node;
    for_each_key(
        value, path, {"unit", "min", "max"},
        [&](const std::string& key, const YAML::Node& node, const std::string& key_path) {
          if (key == "unit") {
            const std::string text = node.IsScalar() ? node.Scalar() : std::string();
            if (text == to_string(RssiUnit::kDbm)) {
              unit = RssiUnit::kDbm;
            } else if (text == to_string(RssiUnit::kNormalised255)) {
              unit = RssiUnit::kNormalised255;
            } else {
              error(node, key_path,
                    "unknown RSSI unit " + quote(text) + " (expected 'dbm' or 'normalised-255')");
            }
          } else if (key == "min") {
            min = number(node, key_path, -1e3, 1e3, "");
            min_node = node;
            range_node = &min_node;
          } else {
            max = number(node, key_path, -1e3, 1e3, "");
            max_node = node;
          }
        });
    if (!value.IsMap()) return;
    if (!unit) {
      error(value, path + ".unit", "missing (expected 'dbm' or 'normalised-255')");
      return;
    }
    meta.rssi_unit = *unit;
    const bool normalised = *unit == RssiUnit::kNormalised255;
    const double lo = min.value_or(normalised ? kNormalisedMin : kDbmDefaultMin);
    const double hi = max.value_or(normalised ? kNormalisedMax : kDbmDefaultMax);
    if (!(lo < hi)) {
      error(range_node != nullptr ? *range_node : value, path,
            "min " + format_double(lo) + " must be below max " + format_double(hi));
      return;
    }
    if (normalised && (lo < kNormalisedMin || hi > kNormalisedMax)) {
      error(value, path,
            "range [" + format_double(lo) + ", " + format_double(hi) +
                "] outside the normalised-255 scale [0, 255]");
      return;
    }
    meta.rssi_min = lo;
    meta.rssi_max = hi;
  }

  void read_vehicle(const YAML::Node& value, const std::string& path, DatasetMeta& meta) {
    for_each_key(value, path, {"antennas", "imu_lever_arm"},
                 [&](const std::string& key, const YAML::Node& node, const std::string& key_path) {
                   if (key == "imu_lever_arm") {
                     if (const auto arm = vector3(node, key_path, limits::kMaxAbsLeverArm_m, "m")) {
                       meta.imu_lever_arm = *arm;
                     }
                     return;
                   }
                   if (!node.IsSequence()) {
                     error(
                         node, key_path,
                         "expected a list of antenna lever arms [x, y, z] (body frame, m), found " +
                             std::string(kind(node)));
                     return;
                   }
                   meta.antennas.clear();
                   for (std::size_t i = 0; i < node.size(); ++i) {
                     const auto arm = vector3(node[i], key_path + "[" + std::to_string(i) + "]",
                                              limits::kMaxAbsLeverArm_m, "m");
                     // Keep the index even when broken, so rfid.csv antenna checks stay right.
                     meta.antennas.push_back(arm.value_or(Eigen::Vector3d::Zero()));
                   }
                 });
  }

  void read_sensor(const YAML::Node& value, const std::string& path, SensorInfo& info) {
    for_each_key(value, path, {"rate_hz", "noise_sigma"},
                 [&](const std::string& key, const YAML::Node& node, const std::string& key_path) {
                   if (key == "rate_hz") {
                     if (const auto rate = number(node, key_path, 0.0, limits::kMaxRate_hz, "Hz")) {
                       info.rate_hz = *rate;
                     }
                   } else if (const auto sigma = number(node, key_path, 0.0, 1e6, "")) {
                     info.noise_sigma = *sigma;
                   }
                 });
  }

  void read_sensors(const YAML::Node& value, const std::string& path, int version,
                    DatasetMeta& meta, DeclaredSensors& declared) {
    const auto on_key = [&](const std::string& key, const YAML::Node& node,
                            const std::string& key_path) {
      const std::array<std::tuple<std::string_view, SensorInfo*, bool*>, 7> known{
          {{"imu", &meta.imu, &declared.imu},
           {"wheel", &meta.wheel, &declared.wheel},
           {"compass", &meta.compass, &declared.compass},
           {"rfid", &meta.rfid, &declared.rfid},
           {"ranges", &meta.ranges, &declared.ranges},
           {"gnss", &meta.gnss, &declared.gnss},
           {"odometry", &meta.odometry, &declared.odometry}}};
      for (const auto& [name, info, flag] : known) {
        if (key != name) continue;
        *flag = true;
        read_sensor(node, key_path, *info);
      }
    };
    if (version >= 2) {
      for_each_key(value, path, {"imu", "wheel", "compass", "rfid", "ranges", "gnss", "odometry"},
                   on_key);
    } else {
      for_each_key(value, path, {"imu", "wheel", "compass", "rfid"}, on_key);
    }
  }

  void read_road(const YAML::Node& value, const std::string& path, DatasetMeta& meta) {
    geo::RoadSpec road;
    bool ok = true;
    bool has_centreline = false, has_lanes = false;
    for_each_key(
        value, path, {"centreline", "lane_widths_m", "height_m"},
        [&](const std::string& key, const YAML::Node& node, const std::string& key_path) {
          if (key == "height_m") {
            const auto height = number(node, key_path, 0.0, 1e3, "m");
            ok = ok && height.has_value();
            if (height) road.height_m = *height;
          } else if (key == "lane_widths_m") {
            has_lanes = true;
            if (!node.IsSequence() || node.size() == 0) {
              error(node, key_path, "expected a non-empty list of lane widths [m], right to left");
              ok = false;
              return;
            }
            for (std::size_t i = 0; i < node.size(); ++i) {
              const auto width = number(node[i], key_path + "[" + std::to_string(i) + "]", 1e-3,
                                        limits::kMaxLaneWidth_m, "m");
              ok = ok && width.has_value();
              if (width) road.lane_widths_m.push_back(*width);
            }
          } else {
            has_centreline = true;
            if (lifted_ != nullptr && key_line_ == lifted_->key_line) {
              if (node.IsNull() && value.Style() == YAML::EmitterStyle::Block) {
                road.centreline = lifted_->points;
                lifted_->consumed = true;
                return;
              }
              lifted_->mismatch = true;
            }
            if (!node.IsSequence() || node.size() < 2) {
              error(node, key_path, "expected a list of at least 2 ENU points [x, y, z] (m)");
              ok = false;
              return;
            }
            for (std::size_t i = 0; i < node.size(); ++i) {
              const std::string point_path = key_path + "[" + std::to_string(i) + "]";
              const auto point = vector3(node[i], point_path, limits::kMaxAbsCoordinate_m, "m");
              if (!point) {
                ok = false;
                continue;
              }
              if (!road.centreline.empty() && *point == road.centreline.back()) {
                error(node[i], point_path, "repeats the previous centreline point");
                ok = false;
              }
              road.centreline.push_back(*point);
            }
          }
        });
    if (!value.IsMap()) return;
    if (!has_centreline) error(value, path + ".centreline", "missing (expected >= 2 points)");
    if (!has_lanes) error(value, path + ".lane_widths_m", "missing (expected >= 1 lane width)");
    if (!(ok && has_centreline && has_lanes)) return;
    // The checks geo::Road makes (a turn of 90 degrees or more at one vertex, points closer
    // than 1 mm in plan) refuse the road in every method; report them here, where `validate`
    // sees them, instead of letting the dataset pass.
    try {
      const geo::Road check(road);
    } catch (const Error& e) {
      for (const Issue& issue : e.issues()) {
        const std::string& field = issue.where.field;
        const YAML::Node& at = value["centreline"];
        error(at, field.rfind("road.", 0) == 0 ? path + field.substr(4) : path, issue.message);
      }
      return;
    }
    meta.road = std::move(road);
  }

  void read_provenance(const YAML::Node& value, DatasetMeta& meta) {
    if (value.IsScalar()) {
      meta.provenance = value.Scalar();
    } else if (!value.IsNull()) {
      // Free-form structure is kept as YAML text (SPEC §2.3 "free-form provenance").
      YAML::Emitter emitter;
      emitter << value;
      meta.provenance = emitter.c_str();
    }
  }

  const std::string& file_;
  IssueLog& log_;
  LiftedCentreline* lifted_;  // null: read every node as it is
  std::size_t key_line_ = 0;  // line of the key whose value on_key is reading
};

// yaml-cpp on `text`, then the checks; lifted (may be null) as for MetaReader.
void parse_meta(const std::string& text, const std::string& file, IssueLog& log, DatasetMeta& meta,
                DeclaredSensors& declared, LiftedCentreline* lifted) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const std::size_t line = e.mark.line >= 0 ? static_cast<std::size_t>(e.mark.line) + 1 : 0;
    log.error(file, line, "", "YAML syntax error: " + e.msg);
    return;
  }
  if (root.IsNull()) {
    log.error(file, 1, "",
              "empty file (expected at least 'format_version: " +
                  std::to_string(kDatasetFormatVersion) + "')");
    return;
  }
  try {
    MetaReader(file, log, lifted).read(root, meta, declared);
  } catch (const YAML::Exception& e) {
    // yaml-cpp only throws here on structures the checks above do not anticipate.
    const std::size_t line = e.mark.line >= 0 ? static_cast<std::size_t>(e.mark.line) + 1 : 0;
    log.error(file, line, "", "unreadable YAML structure: " + e.msg);
  }
}

// ----- writing ------------------------------------------------------------------------

class MetaWriter {
 public:
  explicit MetaWriter(const std::string& file) : file_(file) {}

  void number(double value, const char* what) {
    if (!std::isfinite(value)) {
      throw Error(file_, 0, what, "cannot write a non-finite value (" + format_double(value) + ")");
    }
    append_double(out_, value);
  }
  void vector3(const Eigen::Vector3d& v, const char* what) {
    out_ += '[';
    for (Eigen::Index i = 0; i < 3; ++i) {
      if (i > 0) out_ += ", ";
      number(v[i], what);
    }
    out_ += ']';
  }
  void sensor(const char* name, const SensorInfo& info) {
    out_ += "  ";
    out_ += name;
    out_ += ":\n    rate_hz: ";
    number(info.rate_hz, name);
    out_ += "\n    noise_sigma: ";
    number(info.noise_sigma, name);
    out_ += '\n';
  }
  std::string& text() { return out_; }

 private:
  const std::string& file_;
  std::string out_;
};

}  // namespace

void read_meta(std::string_view text, const std::string& file, IssueLog& log, DatasetMeta& meta,
               DeclaredSensors& declared) {
  if (auto lifted = lift_centreline(text)) {
    IssueLog trial_log;
    DatasetMeta trial_meta = meta;
    DeclaredSensors trial_declared = declared;
    parse_meta(lifted->text, file, trial_log, trial_meta, trial_declared, &*lifted);
    if (trial_log.error_count() == 0 && lifted->consumed && !lifted->mismatch) {
      meta = std::move(trial_meta);
      declared = trial_declared;
      return;
    }
  }
  parse_meta(std::string(text), file, log, meta, declared, nullptr);
}

std::string write_meta(const DatasetMeta& meta, int format_version, const std::string& file) {
  MetaWriter w(file);
  std::string& out = w.text();
  out += "# tagnav dataset (docs/dataset-format.md)\nformat_version: ";
  out += std::to_string(format_version);
  out += '\n';
  if (meta.origin) {
    out += "origin:\n  latitude_deg: ";
    w.number(meta.origin->latitude_deg, "origin.latitude_deg");
    out += "\n  longitude_deg: ";
    w.number(meta.origin->longitude_deg, "origin.longitude_deg");
    out += "\n  height_m: ";
    w.number(meta.origin->height_m, "origin.height_m");
    out += '\n';
  }
  out += "rssi:\n  unit: ";
  out += to_string(meta.rssi_unit);
  out += "\n  min: ";
  w.number(meta.rssi_min, "rssi.min");
  out += "\n  max: ";
  w.number(meta.rssi_max, "rssi.max");
  out += "\nvehicle:\n  antennas:";
  if (meta.antennas.empty()) out += " []";
  out += '\n';
  for (const auto& antenna : meta.antennas) {
    out += "    - ";
    w.vector3(antenna, "vehicle.antennas");
    out += '\n';
  }
  out += "  imu_lever_arm: ";
  w.vector3(meta.imu_lever_arm, "vehicle.imu_lever_arm");
  out += '\n';
  const std::array<std::pair<const char*, const SensorInfo*>, 7> sensors{
      {{"imu", &meta.imu},
       {"wheel", &meta.wheel},
       {"compass", &meta.compass},
       {"rfid", &meta.rfid},
       {"ranges", &meta.ranges},
       {"gnss", &meta.gnss},
       {"odometry", &meta.odometry}}};
  bool any_sensor = false;
  for (const auto& [name, info] : sensors) {
    if (!info->present) continue;
    if (!any_sensor) out += "sensors:\n";
    any_sensor = true;
    w.sensor(name, *info);
  }
  if (meta.road) {
    out += "road:\n  centreline:\n";
    for (const auto& point : meta.road->centreline) {
      out += "    - ";
      w.vector3(point, "road.centreline");
      out += '\n';
    }
    out += "  lane_widths_m: [";
    for (std::size_t i = 0; i < meta.road->lane_widths_m.size(); ++i) {
      if (i > 0) out += ", ";
      w.number(meta.road->lane_widths_m[i], "road.lane_widths_m");
    }
    out += "]\n  height_m: ";
    w.number(meta.road->height_m, "road.height_m");
    out += '\n';
  }
  if (!meta.provenance.empty()) {
    YAML::Emitter emitter;  // double-quoted: any text, including newlines, reads back exactly
    emitter << YAML::DoubleQuoted << meta.provenance;
    if (!emitter.good()) {
      throw Error(file, 0, "provenance", "cannot write as YAML: " + emitter.GetLastError());
    }
    out += "provenance: ";
    out += emitter.c_str();
    out += '\n';
  }
  return std::move(out);
}

}  // namespace tagnav::io::detail
