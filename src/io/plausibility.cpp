// The plausibility limits shared by the dataset reader and live input (plausibility.hpp).

#include "tagnav/io/plausibility.hpp"

#include <cmath>
#include <sstream>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset_summary.hpp"
#include "tagnav/site/tag_database.hpp"
#include "text_format.hpp"

namespace tagnav::io {

using detail::format_double;

std::string out_of_range_message(double value, const FieldLimit& limit) {
  return format_double(value) + " outside the " + std::string(limit.kind) + " range [" +
         format_double(limit.lo) + ", " + format_double(limit.hi) + "] " + std::string(limit.unit);
}

namespace {

std::optional<Refusal> check_value(double value, const FieldLimit& limit) {
  if (!std::isfinite(value)) {
    return Refusal{std::string(limit.field), "not finite (expected a finite number)",
                   std::string(limit.field) + " not finite"};
  }
  if (within(value, limit)) return std::nullopt;
  return Refusal{std::string(limit.field), out_of_range_message(value, limit),
                 std::string(limit.field) + " outside the " + std::string(limit.kind) + " range"};
}

std::optional<Refusal> check(const ImuRecord& r, const PlausibilityContext&) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (auto refusal = check_value(r.accel[i], plausibility::kAccel[i])) return refusal;
  }
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (auto refusal = check_value(r.gyro[i], plausibility::kGyro[i])) return refusal;
  }
  return std::nullopt;
}

std::optional<Refusal> check(const WheelRecord& r, const PlausibilityContext&) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  return check_value(r.speed, plausibility::kSpeed);
}

std::optional<Refusal> check(const CompassRecord& r, const PlausibilityContext&) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  return check_value(r.yaw, plausibility::kYaw);
}

std::optional<Refusal> check(const OdometryRecord& r, const PlausibilityContext&) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  if (auto refusal = check_value(r.speed_mps, plausibility::kOdometrySpeed)) return refusal;
  return check_value(r.yaw_rate_rad_s, plausibility::kYawRate);
}

std::optional<Refusal> check(const GnssRecord& r, const PlausibilityContext&) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (auto refusal = check_value(r.position[i], plausibility::kPosition[i])) return refusal;
  }
  if (auto refusal = check_value(r.sigma_h_m, plausibility::kSigmaH)) return refusal;
  if (!(r.sigma_h_m > 0.0)) {
    return Refusal{"sigma_h_m", "0 (expected a horizontal sigma > 0 m)", "sigma_h_m not > 0"};
  }
  if (auto refusal = check_value(r.sigma_v_m, plausibility::kSigmaV)) return refusal;
  if (r.speed_mps) {
    if (auto refusal = check_value(*r.speed_mps, plausibility::kGroundSpeed)) return refusal;
  }
  if (r.course_rad) {
    if (auto refusal = check_value(*r.course_rad, plausibility::kCourse)) return refusal;
  }
  return std::nullopt;
}

std::optional<Refusal> check_antenna(int antenna, const DatasetMeta& meta) {
  const auto antennas = meta.antennas.size();
  if (antenna >= 0 && static_cast<std::size_t>(antenna) < antennas) return std::nullopt;
  return Refusal{"antenna",
                 "antenna " + std::to_string(antenna) + " not declared (" +
                     (antennas == 0 ? std::string("dataset.yaml vehicle.antennas declares none")
                                    : "dataset.yaml vehicle.antennas declares 0.." +
                                          std::to_string(antennas - 1)) +
                     ")",
                 "antenna not declared"};
}

std::optional<Refusal> check(const RangeRecord& r, const PlausibilityContext& context) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  if (auto refusal = check_antenna(r.antenna, *context.meta)) return refusal;
  if (context.tags != nullptr && context.tags->find(r.tag_id) == nullptr) {
    return Refusal{"tag_id", "unknown tag id " + std::to_string(r.tag_id) + " (not in tags.csv)",
                   "unknown tag id"};
  }
  if (auto refusal = check_value(r.range_m, plausibility::kRange)) return refusal;
  return check_value(r.sigma_m, plausibility::kRangeSigma);
}

std::optional<Refusal> check(const RfidRecord& r, const PlausibilityContext& context) {
  if (auto refusal = check_value(r.t, plausibility::kTime)) return refusal;
  const DatasetMeta& meta = *context.meta;
  if (auto refusal = check_antenna(r.antenna, meta)) return refusal;
  if (context.tags != nullptr && context.tags->find(r.tag_id) == nullptr) {
    return Refusal{"tag_id", "unknown tag id " + std::to_string(r.tag_id) + " (not in tags.csv)",
                   "unknown tag id"};
  }
  const std::string unit = std::string(to_string(meta.rssi_unit)) + " (dataset.yaml rssi)";
  const FieldLimit rssi{"rssi", meta.rssi_min, meta.rssi_max, unit, "declared RSSI"};
  return check_value(r.rssi, rssi);
}

}  // namespace

std::optional<Refusal> check_event(const Event& event, const PlausibilityContext& context) {
  TAGNAV_CHECK(context.meta != nullptr, "check_event needs the dataset's metadata");
  return std::visit([&](const auto& record) { return check(record, context); }, event);
}

void StreamGuardOptions::validate() const {
  if (!(max_time_jump_s > 0.0) || !std::isfinite(max_time_jump_s)) {
    throw Error("", 0, "max_time_jump_s",
                "must be a finite number > 0 s, found " + format_double(max_time_jump_s));
  }
}

StreamGuard::StreamGuard(PlausibilityContext context, StreamGuardOptions options)
    : context_(context), options_(options) {
  TAGNAV_CHECK(context_.meta != nullptr, "StreamGuard needs the dataset's metadata");
  options_.validate();
}

std::optional<Refusal> StreamGuard::admit(const Event& event) {
  if (auto refusal = check_event(event, context_)) return refusal;
  const double t = event_time(event);
  if (started_) {
    if (t < last_t_) {
      return Refusal{
          "t",
          "t = " + format_double(t) + " goes back in time (last " + format_double(last_t_) + ")",
          "timestamp goes back in time"};
    }
    if (t - last_t_ > options_.max_time_jump_s) {
      return Refusal{"t",
                     "t = " + format_double(t) + " jumps " + format_double(t - last_t_) +
                         " s ahead of the last event (" + format_double(last_t_) +
                         "; at most --max-time-jump " + format_double(options_.max_time_jump_s) +
                         " s)",
                     "time jump beyond --max-time-jump"};
    }
  }
  started_ = true;
  last_t_ = t;
  return std::nullopt;
}

}  // namespace tagnav::io
