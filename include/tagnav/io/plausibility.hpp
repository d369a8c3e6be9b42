#pragma once
/// \file
/// One set of plausibility limits for measurement records, applied both to dataset files
/// (read_dataset / validate_dataset report a violation as an error with file, line and field)
/// and to live input (`tagnav locate --follow`: StreamGuard refuses the event, counts it
/// under a fixed reason and the estimator never sees it). docs/reliability.md lists them.
///
/// The bounds are limits::* of dataset_io.hpp and the RSSI range, antennas and tags the
/// dataset declares; this header states per column which bound applies, so the file reader
/// and the stream cannot drift apart.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "tagnav/io/dataset.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::io {

/// The closed range [lo, hi] a column's values must lie in.
struct FieldLimit {
  std::string_view field;               ///< column name, as in the dataset files
  double lo = 0.0;                      ///< smallest accepted value (column unit)
  double hi = 0.0;                      ///< largest accepted value
  std::string_view unit;                ///< unit text for messages
  std::string_view kind = "plausible";  ///< "plausible" (limits::*) or "declared RSSI"
};

namespace plausibility {
inline constexpr std::string_view kYawUnit = "rad (yaw from east, counter-clockwise; degrees?)";
inline constexpr FieldLimit kTime{"t", -limits::kMaxAbsTime_s, limits::kMaxAbsTime_s, "s"};
inline constexpr FieldLimit kAccel[3] = {
    {"ax", -limits::kMaxAbsAccel_mps2, limits::kMaxAbsAccel_mps2, "m/s^2"},
    {"ay", -limits::kMaxAbsAccel_mps2, limits::kMaxAbsAccel_mps2, "m/s^2"},
    {"az", -limits::kMaxAbsAccel_mps2, limits::kMaxAbsAccel_mps2, "m/s^2"}};
inline constexpr FieldLimit kGyro[3] = {
    {"gx", -limits::kMaxAbsGyro_radps, limits::kMaxAbsGyro_radps, "rad/s"},
    {"gy", -limits::kMaxAbsGyro_radps, limits::kMaxAbsGyro_radps, "rad/s"},
    {"gz", -limits::kMaxAbsGyro_radps, limits::kMaxAbsGyro_radps, "rad/s"}};
inline constexpr FieldLimit kSpeed{"speed", -limits::kMaxAbsSpeed_mps, limits::kMaxAbsSpeed_mps,
                                   "m/s"};
inline constexpr FieldLimit kYaw{"yaw", -limits::kMaxAbsYaw_rad, limits::kMaxAbsYaw_rad, kYawUnit};
// Format version 2 (docs/dataset-format.md). Each limit carries its column name, so that a
// refused stream event is counted under "<column> outside the plausible range".
/// ranges.csv: a measured distance is >= 0 and within the site (coordinate limit).
inline constexpr FieldLimit kRange{"range_m", 0.0, limits::kMaxAbsCoordinate_m, "m"};
/// 1-sigmas of ranges.csv / gnss.csv: >= 0 (0 = not stated / no height; a file states > 0)
/// and no larger than the site.
inline constexpr FieldLimit kRangeSigma{"range_sigma_m", 0.0, limits::kMaxAbsCoordinate_m, "m"};
inline constexpr FieldLimit kSigmaH{"sigma_h_m", 0.0, limits::kMaxAbsCoordinate_m, "m"};
inline constexpr FieldLimit kSigmaV{"sigma_v_m", 0.0, limits::kMaxAbsCoordinate_m, "m"};
/// gnss.csv ENU position.
inline constexpr FieldLimit kPosition[3] = {
    {"x", -limits::kMaxAbsCoordinate_m, limits::kMaxAbsCoordinate_m, "m"},
    {"y", -limits::kMaxAbsCoordinate_m, limits::kMaxAbsCoordinate_m, "m"},
    {"z", -limits::kMaxAbsCoordinate_m, limits::kMaxAbsCoordinate_m, "m"}};
/// gnss.csv ground speed: a magnitude, so >= 0.
inline constexpr FieldLimit kGroundSpeed{"speed_mps", 0.0, limits::kMaxAbsSpeed_mps, "m/s"};
/// gnss.csv course over ground, tagnav yaw convention.
inline constexpr FieldLimit kCourse{"course_rad", -limits::kMaxAbsYaw_rad, limits::kMaxAbsYaw_rad,
                                    kYawUnit};
/// odometry.csv: speed along body x (negative = reversing) and rate of turn about body z.
inline constexpr FieldLimit kOdometrySpeed{"speed_mps", -limits::kMaxAbsSpeed_mps,
                                           limits::kMaxAbsSpeed_mps, "m/s"};
inline constexpr FieldLimit kYawRate{"yaw_rate_rad_s", -limits::kMaxAbsGyro_radps,
                                     limits::kMaxAbsGyro_radps, "rad/s"};
}  // namespace plausibility

/// The message a value outside `limit` gets, the same in files and streams:
/// "<value> outside the <kind> range [lo, hi] <unit>".
[[nodiscard]] std::string out_of_range_message(double value, const FieldLimit& limit);

/// Whether `value` lies in the limit (NaN never does).
[[nodiscard]] inline bool within(double value, const FieldLimit& limit) noexcept {
  return value >= limit.lo && value <= limit.hi;
}

/// A record refused by the limits.
struct Refusal {
  std::string field;    ///< offending column ("gx", "rssi", "t", ...)
  std::string message;  ///< what is wrong and what was expected (no line number)
  /// Stable short text the refusal is counted under (RunSummary::rejected key), without the
  /// offending value, e.g. "gx outside the plausible range".
  std::string reason;
};

/// What the rfid checks need from the dataset: declared antennas, RSSI range and tags.
struct PlausibilityContext {
  const DatasetMeta* meta = nullptr;        ///< required
  const site::TagDatabase* tags = nullptr;  ///< null: tag ids are not checked
};

/// Checks one record's values (not its time order) against the limits read_dataset applies:
/// finite numbers within plausibility::*; rfid antenna declared, tag known (when `tags` is
/// given), RSSI within the declared range. Never throws.
[[nodiscard]] std::optional<Refusal> check_event(const Event& event,
                                                 const PlausibilityContext& context);

/// Options of the live-input gate.
struct StreamGuardOptions {
  /// Largest forward time step [s] from the last accepted event to the next; an event
  /// further ahead is refused (not adopted as the new clock), so one bad timestamp cannot
  /// make every later event "go back in time". > 0. Default 10 s: above any gap of a running
  /// on-car stream (IMU ≥ 30 Hz), far below the 1e10 s file limit.
  double max_time_jump_s = 10.0;
  void validate() const;  ///< throws tagnav::Error naming the broken constraint
};

/// The gate every live event passes before it reaches an estimator: plausibility limits
/// (check_event), time order (non-decreasing, as Estimator::process requires) and the
/// maximum forward jump. Refused events leave the clock where it was.
class StreamGuard {
 public:
  /// `context.meta` must outlive the guard (and `context.tags` when given).
  explicit StreamGuard(PlausibilityContext context, StreamGuardOptions options = {});

  /// nullopt: accept (the clock advances to the event's time); otherwise why not.
  [[nodiscard]] std::optional<Refusal> admit(const Event& event);

  /// Whether an event has been accepted yet, and the time of the last one [s].
  [[nodiscard]] bool started() const noexcept { return started_; }
  [[nodiscard]] double last_time() const noexcept { return last_t_; }

 private:
  PlausibilityContext context_;
  StreamGuardOptions options_;
  bool started_ = false;
  double last_t_ = 0.0;
};

}  // namespace tagnav::io
