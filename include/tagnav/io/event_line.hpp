#pragma once
/// \file
/// One measurement event as a line of text, for streaming input (`tagnav locate --follow`):
/// the sensor name, then the columns of that sensor's dataset file (docs/dataset-format.md):
///
///   imu,t,ax,ay,az,gx,gy,gz
///   wheel,t,speed
///   compass,t,yaw
///   rfid,t,antenna,tag_id,rssi
///
/// Blank lines and lines starting with '#' carry no event.

#include <optional>
#include <string>
#include <string_view>

#include "tagnav/io/records.hpp"

namespace tagnav::io {

/// Result of parsing one line: an event, nothing (blank/comment), or an error message.
struct EventLineResult {
  std::optional<Event> event;
  std::string error;  ///< empty on success; otherwise what was wrong and what was expected
};

/// Parses one line (without its newline). Numbers must be finite; antenna and tag_id are
/// non-negative integers. Never throws on bad input.
[[nodiscard]] EventLineResult parse_event_line(std::string_view line);

/// The line for an event (inverse of parse_event_line, round-trip exact).
[[nodiscard]] std::string format_event_line(const Event& event);

}  // namespace tagnav::io
