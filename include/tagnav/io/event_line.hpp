#pragma once
/// \file
/// One measurement event as a line of text, for streaming input (`tagnav locate --follow`):
/// the sensor name, then the columns of that sensor's dataset file (docs/dataset-format.md):
///
///   imu,t,ax,ay,az,gx,gy,gz
///   wheel,t,speed
///   compass,t,yaw
///   rfid,t,antenna,tag_id,rssi
///   range,t,antenna,tag_id,range_m[,range_sigma_m]        (format version 2)
///   gnss,t,x,y,z,sigma_h_m,sigma_v_m,speed_mps,course_rad  (ENU; z, sigma_v_m, speed_mps and
///                                                          course_rad may be empty)
///   gnss_wgs84,t,lat,lon,h,sigma_h_m,sigma_v_m,speed_mps,course_rad  (gnss.csv's lat,lon[,h]:
///                       WGS-84 deg and ellipsoidal m; h, sigma_v_m, speed, course may be empty)
///   odometry,t,speed_mps,yaw_rate_rad_s
///
/// Blank lines and lines starting with '#' carry no event. An empty or absent optional value
/// is 0 (range_sigma_m, z, sigma_v_m: not stated / no height) or absent (speed, course).
/// A gnss_wgs84 fix becomes the GnssRecord (ENU) that the same row of gnss.csv gives: it is
/// converted about the dataset's origin by the file reader's code (io/geodetic.hpp), so it
/// needs an EventLineParser made with a DatasetMeta that has an `origin`.

#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>

#include "tagnav/geo/local_frame.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::io {

struct DatasetMeta;

/// Result of parsing one line: an event, nothing (blank/comment), or an error message.
struct EventLineResult {
  std::optional<Event> event;
  std::string error;  ///< empty on success; otherwise what was wrong and what was expected
};

/// Longest event line accepted [bytes, without the newline]. The longest valid line (an imu
/// line of eight 24-character numbers) is about 210 bytes; a longer one is junk and is
/// skipped without being held in memory.
inline constexpr std::size_t kMaxEventLineBytes = 1024;

/// Characters of a bad token echoed in an error message; a longer token is cut and ends in
/// "..." so that junk input cannot flood the error output.
inline constexpr std::size_t kMaxEchoedTokenChars = 64;

/// `token` for an error message: at most kMaxEchoedTokenChars characters (then "..."),
/// non-printable bytes as \xHH.
[[nodiscard]] std::string echo_token(std::string_view token);

/// Outcome of reading one line of live input.
enum class LineStatus {
  kLine,          ///< a complete line (newline-terminated) is in `line`
  kTooLong,       ///< longer than the limit: skipped up to its newline; `line` has its start
  kUnterminated,  ///< the input ended inside a line (no final newline): a cut event
  kEnd,           ///< end of input, nothing read
};

/// Reads one line from `in` into `line` (without the newline), keeping at most `max_bytes`
/// bytes in memory whatever the line's length. `skipped` receives the bytes of a too-long
/// line beyond the kept ones.
LineStatus read_event_line(std::istream& in, std::string& line, std::size_t& skipped,
                           std::size_t max_bytes = kMaxEventLineBytes);

/// Parses one line (without its newline). Numbers must be finite; antenna and tag_id are
/// non-negative integers. Never throws on bad input; bad tokens are echoed cut (echo_token).
/// Plausibility limits are not checked here (plausibility.hpp: StreamGuard), except the
/// range of a gnss_wgs84 fix's lat, lon and h, which the conversion to ENU needs. Without a
/// dataset origin (this function; EventLineParser without one), a gnss_wgs84 line is an
/// error that says so.
[[nodiscard]] EventLineResult parse_event_line(std::string_view line);

/// parse_event_line for the lines of one dataset: gnss_wgs84 fixes are converted to ENU about
/// the dataset's origin (the frame is made once, here).
class EventLineParser {
 public:
  /// `meta` may be null or without an origin: gnss_wgs84 lines are then refused with the
  /// reason (the origin's own error when it is invalid). Only meta's origin is read, here.
  explicit EventLineParser(const DatasetMeta* meta);
  /// As parse_event_line; never throws on bad input.
  [[nodiscard]] EventLineResult parse(std::string_view line) const;

 private:
  std::optional<geo::LocalFrame> frame_;
  std::string no_frame_;  ///< why there is no frame (origin missing or invalid)
};

/// The line for an event (inverse of parse_event_line, round-trip exact).
[[nodiscard]] std::string format_event_line(const Event& event);

}  // namespace tagnav::io
