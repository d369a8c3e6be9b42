#include "tagnav/io/event_line.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <istream>
#include <limits>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/geodetic.hpp"
#include "tagnav/io/plausibility.hpp"
#include "tagnav/io/text_fields.hpp"

namespace tagnav::io {
namespace {

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  return text;
}

// Splits on commas into at most kMaxFields views (text::split; no allocation).
constexpr std::size_t kMaxFields = 9;
std::size_t split(std::string_view line, std::array<std::string_view, kMaxFields>& fields) {
  const std::size_t count = text::split(line, ',', [&](const text::Field& field) {
    if (field.index < kMaxFields) fields[field.index] = trim(field.text);
  });
  return count > kMaxFields ? kMaxFields + 1 : count;  // kMaxFields + 1: too many
}

// Numbers as in the dataset files (tagnav/io/text_fields.hpp: the library's one reader).
bool parse_double(std::string_view text, double& value) {
  return text::parse_double(text, value) == text::NumberStatus::kOk;
}

template <class Int>
bool parse_unsigned(std::string_view text, Int& value) {
  std::uint64_t parsed = 0;
  if (text::parse_uint(text, parsed) != text::NumberStatus::kOk ||
      parsed > static_cast<std::uint64_t>(std::numeric_limits<Int>::max())) {
    return false;
  }
  value = static_cast<Int>(parsed);
  return true;
}

constexpr std::array<std::string_view, 8> kImuColumns = {"t", "ax", "ay", "az", "gx", "gy", "gz"};

}  // namespace

std::string echo_token(std::string_view token) {
  std::string out;
  const bool cut = token.size() > kMaxEchoedTokenChars;
  if (cut) token = token.substr(0, kMaxEchoedTokenChars);
  for (const char c : token) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7f) {
      out += c;
    } else {
      std::array<char, 5> hex{};
      std::snprintf(hex.data(), hex.size(), "\\x%02X", static_cast<unsigned>(byte));
      out += hex.data();
    }
  }
  if (cut) out += "...";
  return out;
}

LineStatus read_event_line(std::istream& in, std::string& line, std::size_t& skipped,
                           std::size_t max_bytes) {
  skipped = 0;
  // istream::getline with a count scans the stream's buffer for the newline (libstdc++
  // specialises it for char with traits::find) instead of one virtual call per character, and
  // stores at most max_bytes of a longer line.
  line.resize(max_bytes + 1);
  in.getline(line.data(), static_cast<std::streamsize>(max_bytes + 1));
  const auto kept = static_cast<std::size_t>(in.gcount());
  const bool newline_read = !in.fail() && !in.eof();  // the delimiter was extracted
  if (newline_read) {
    line.resize(kept - 1);  // gcount counts the extracted newline
    return LineStatus::kLine;
  }
  if (in.eof()) {
    line.resize(kept);
    in.clear(std::ios::eofbit);  // getline sets failbit when it read nothing
    return kept == 0 ? LineStatus::kEnd : LineStatus::kUnterminated;
  }
  // failbit without eof: max_bytes stored and the next byte is neither the newline nor the
  // end (getline takes a newline right after max_bytes as the line's end), so at least one
  // byte is skipped. Skip to the newline or the end of the input, counting the bytes.
  line.resize(kept);
  in.clear();
  in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  skipped = static_cast<std::size_t>(in.gcount());
  const bool newline = !in.eof();
  if (newline) --skipped;  // ignore's count includes the newline
  if (in.eof()) in.clear(std::ios::eofbit);
  return LineStatus::kTooLong;
}

namespace {
// parse_event_line with the frame of gnss_wgs84 fixes (null: refused, saying `no_frame`).
EventLineResult parse_line(std::string_view line, const geo::LocalFrame* frame,
                           std::string_view no_frame) {
  line = trim(line);
  if (line.empty() || line.front() == '#') return {};
  std::array<std::string_view, kMaxFields> fields;
  const std::size_t count = split(line, fields);
  const std::string_view sensor = fields[0];
  auto expect = [&](std::size_t n, const char* columns) -> std::string {
    if (count == n) return {};
    return "'" + echo_token(sensor) + "' needs " + std::to_string(n - 1) + " values (" + columns +
           "), got " +
           (count > kMaxFields ? "more than " + std::to_string(kMaxFields - 1)
                               : std::to_string(count - 1));
  };
  auto bad_number = [](std::string_view column, std::string_view text) {
    return EventLineResult{
        {}, std::string(column) + ": not a finite number: '" + echo_token(text) + "'"};
  };
  if (sensor == "imu") {
    if (auto error = expect(8, "t,ax,ay,az,gx,gy,gz"); !error.empty()) return {{}, error};
    std::array<double, 7> v{};
    for (std::size_t i = 0; i < 7; ++i) {
      if (!parse_double(fields[i + 1], v[i])) return bad_number(kImuColumns[i], fields[i + 1]);
    }
    return {ImuRecord{v[0], Eigen::Vector3d(v[1], v[2], v[3]), Eigen::Vector3d(v[4], v[5], v[6])},
            {}};
  }
  if (sensor == "wheel") {
    if (auto error = expect(3, "t,speed"); !error.empty()) return {{}, error};
    WheelRecord record;
    if (!parse_double(fields[1], record.t)) return bad_number("t", fields[1]);
    if (!parse_double(fields[2], record.speed)) return bad_number("speed", fields[2]);
    return {record, {}};
  }
  if (sensor == "compass") {
    if (auto error = expect(3, "t,yaw"); !error.empty()) return {{}, error};
    CompassRecord record;
    if (!parse_double(fields[1], record.t)) return bad_number("t", fields[1]);
    if (!parse_double(fields[2], record.yaw)) return bad_number("yaw", fields[2]);
    return {record, {}};
  }
  if (sensor == "rfid") {
    if (auto error = expect(5, "t,antenna,tag_id,rssi"); !error.empty()) return {{}, error};
    RfidRecord record;
    if (!parse_double(fields[1], record.t)) return bad_number("t", fields[1]);
    if (!parse_unsigned(fields[2], record.antenna)) {
      return {{}, "antenna: not a non-negative integer: '" + echo_token(fields[2]) + "'"};
    }
    if (!parse_unsigned(fields[3], record.tag_id)) {
      return {{}, "tag_id: not a non-negative integer: '" + echo_token(fields[3]) + "'"};
    }
    if (!parse_double(fields[4], record.rssi)) return bad_number("rssi", fields[4]);
    return {record, {}};
  }
  if (sensor == "range") {
    // range,t,antenna,tag_id,range_m[,range_sigma_m]: the sigma may be left out (not stated).
    if (count != 5 && count != 6) {
      return {{},
              "'range' needs 4 or 5 values (t,antenna,tag_id,range_m[,range_sigma_m]), got " +
                  (count > kMaxFields ? "more than " + std::to_string(kMaxFields - 1)
                                      : std::to_string(count - 1))};
    }
    RangeRecord record;
    if (!parse_double(fields[1], record.t)) return bad_number("t", fields[1]);
    if (!parse_unsigned(fields[2], record.antenna)) {
      return {{}, "antenna: not a non-negative integer: '" + echo_token(fields[2]) + "'"};
    }
    if (!parse_unsigned(fields[3], record.tag_id)) {
      return {{}, "tag_id: not a non-negative integer: '" + echo_token(fields[3]) + "'"};
    }
    if (!parse_double(fields[4], record.range_m)) return bad_number("range_m", fields[4]);
    if (count == 6 && !fields[5].empty() && !parse_double(fields[5], record.sigma_m)) {
      return bad_number("range_sigma_m", fields[5]);
    }
    return {record, {}};
  }
  if (sensor == "gnss" || sensor == "gnss_wgs84") {
    // gnss,t,x,y,z,sigma_h_m,sigma_v_m,speed_mps,course_rad (ENU) or gnss_wgs84,t,lat,lon,h,...
    // (gnss.csv's WGS-84 columns); z / h, sigma_v_m, speed_mps and course_rad may be empty (a
    // 2-D fix; no velocity).
    const bool wgs84 = sensor == "gnss_wgs84";
    if (auto error = expect(9, wgs84 ? "t,lat,lon,h,sigma_h_m,sigma_v_m,speed_mps,course_rad"
                                     : "t,x,y,z,sigma_h_m,sigma_v_m,speed_mps,course_rad");
        !error.empty()) {
      return {{}, error};
    }
    const std::string_view first = wgs84 ? "lat" : "x";
    const std::string_view second = wgs84 ? "lon" : "y";
    const std::string_view third = wgs84 ? "h" : "z";
    GnssRecord record;
    if (!parse_double(fields[1], record.t)) return bad_number("t", fields[1]);
    if (!parse_double(fields[2], record.position.x())) return bad_number(first, fields[2]);
    if (!parse_double(fields[3], record.position.y())) return bad_number(second, fields[3]);
    const bool height = !fields[4].empty();
    if (height && !parse_double(fields[4], record.position.z())) {
      return bad_number(third, fields[4]);
    }
    if (!parse_double(fields[5], record.sigma_h_m)) return bad_number("sigma_h_m", fields[5]);
    if (!fields[6].empty() && !parse_double(fields[6], record.sigma_v_m)) {
      return bad_number("sigma_v_m", fields[6]);
    }
    double value = 0.0;
    if (!fields[7].empty()) {
      if (!parse_double(fields[7], value)) return bad_number("speed_mps", fields[7]);
      record.speed_mps = value;
    }
    if (!fields[8].empty()) {
      if (!parse_double(fields[8], value)) return bad_number("course_rad", fields[8]);
      record.course_rad = value;
    }
    if (wgs84) {
      if (frame == nullptr) return {{}, std::string(no_frame)};
      const Eigen::Vector3d lat_lon_h = record.position;
      const FieldLimit* limits[] = {&plausibility::kLatitude, &plausibility::kLongitude,
                                    &plausibility::kGeodeticHeight};
      for (int i = 0; i < (height ? 3 : 2); ++i) {
        if (!within(lat_lon_h[i], *limits[i])) {
          return {{},
                  std::string(limits[i]->field) + ": " +
                      out_of_range_message(lat_lon_h[i], *limits[i])};
        }
      }
      // As the same row of gnss.csv (dataset_reader.cpp calls the same function).
      const EnuPosition fix =
          gnss_fix_to_enu(*frame, lat_lon_h.x(), lat_lon_h.y(),
                          height ? std::optional<double>(lat_lon_h.z()) : std::nullopt);
      if (!fix.error.empty()) return {{}, "lat: " + fix.error};
      record.position = fix.position;
    }
    return {record, {}};
  }
  if (sensor == "odometry") {
    if (auto error = expect(4, "t,speed_mps,yaw_rate_rad_s"); !error.empty()) return {{}, error};
    OdometryRecord record;
    if (!parse_double(fields[1], record.t)) return bad_number("t", fields[1]);
    if (!parse_double(fields[2], record.speed_mps)) return bad_number("speed_mps", fields[2]);
    if (!parse_double(fields[3], record.yaw_rate_rad_s)) {
      return bad_number("yaw_rate_rad_s", fields[3]);
    }
    return {record, {}};
  }
  return {{},
          "unknown sensor '" + echo_token(sensor) +
              "' (expected imu, wheel, compass, rfid, range, gnss or odometry; gnss_wgs84 for "
              "a fix in lat,lon)"};
}

// Why a parser without a frame refuses gnss_wgs84 lines.
constexpr std::string_view kNoOrigin =
    "gnss_wgs84 needs the dataset's geodetic origin (dataset.yaml `origin:`) to convert "
    "lat,lon to ENU; give the fix as a gnss line in ENU metres";

}  // namespace

EventLineResult parse_event_line(std::string_view line) {
  return parse_line(line, nullptr, kNoOrigin);
}

EventLineParser::EventLineParser(const DatasetMeta* meta) {
  if (meta == nullptr || !meta->origin) {
    no_frame_ = std::string(kNoOrigin) + " (this dataset has no origin)";
    return;
  }
  try {
    frame_.emplace(origin_frame(*meta, "a gnss_wgs84 line"));
  } catch (const Error& e) {
    no_frame_ = std::string("gnss_wgs84: ") + e.what();
  }
}

EventLineResult EventLineParser::parse(std::string_view line) const {
  return parse_line(line, frame_ ? &*frame_ : nullptr, no_frame_);
}

namespace {
void append(std::string& out, double value) {
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out += ',';
  out.append(buffer.data(), end);
}
}  // namespace

std::string format_event_line(const Event& event) {
  std::string out;
  std::visit(
      [&](const auto& record) {
        using T = std::decay_t<decltype(record)>;
        if constexpr (std::is_same_v<T, ImuRecord>) {
          out = "imu";
          append(out, record.t);
          for (int i = 0; i < 3; ++i) append(out, record.accel[i]);
          for (int i = 0; i < 3; ++i) append(out, record.gyro[i]);
        } else if constexpr (std::is_same_v<T, WheelRecord>) {
          out = "wheel";
          append(out, record.t);
          append(out, record.speed);
        } else if constexpr (std::is_same_v<T, CompassRecord>) {
          out = "compass";
          append(out, record.t);
          append(out, record.yaw);
        } else if constexpr (std::is_same_v<T, RangeRecord>) {
          out = "range";
          append(out, record.t);
          out += ',' + std::to_string(record.antenna) + ',' + std::to_string(record.tag_id);
          append(out, record.range_m);
          append(out, record.sigma_m);
        } else if constexpr (std::is_same_v<T, GnssRecord>) {
          out = "gnss";
          append(out, record.t);
          for (int i = 0; i < 3; ++i) append(out, record.position[i]);
          append(out, record.sigma_h_m);
          append(out, record.sigma_v_m);
          // Absent optional fields are empty, as in gnss.csv.
          if (record.speed_mps)
            append(out, *record.speed_mps);
          else
            out += ',';
          if (record.course_rad)
            append(out, *record.course_rad);
          else
            out += ',';
        } else if constexpr (std::is_same_v<T, OdometryRecord>) {
          out = "odometry";
          append(out, record.t);
          append(out, record.speed_mps);
          append(out, record.yaw_rate_rad_s);
        } else {
          static_assert(std::is_same_v<T, RfidRecord>, "every Event alternative is formatted");
          out = "rfid";
          append(out, record.t);
          out += ',' + std::to_string(record.antenna) + ',' + std::to_string(record.tag_id);
          append(out, record.rssi);
        }
      },
      event);
  return out;
}

}  // namespace tagnav::io
