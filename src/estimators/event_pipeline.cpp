#include "tagnav/estimators/event_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <type_traits>
#include <utility>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators {
namespace {

// Epochs further ahead than this are counted without fix in one go, so a corrupt timestamp
// far in the future cannot make the output loop run for ages.
constexpr long long kMaxEpochsPerEvent = 100000;
// A reorder window longer than this would hold minutes of IMU samples in memory [s].
constexpr double kMaxReorderWindowS = 60.0;

// Rank of an event kind among events of one time: the event stream's sensor order
// (io/event_stream.hpp: imu < odometry < wheel < compass < gnss < range < rfid).
int sensor_rank(const io::Event& event) {
  // By variant index: Rfid, Imu, Wheel, Compass, Range, Gnss, Odometry.
  constexpr int kRank[] = {6, 0, 2, 3, 5, 4, 1};
  static_assert(std::variant_size_v<io::Event> == std::size(kRank),
                "a new event kind needs a rank");
  return kRank[event.index()];
}

// Min-heap order of the reorder window: earliest time first; at one time the sensor order,
// RFID readings by (tag, antenna), then arrival order — so the released order does not
// depend on how late a reading came (a filter's sequential updates depend on their order).
template <class Held>
bool later(const Held& a, const Held& b) {
  if (a.t != b.t) return a.t > b.t;
  const int rank_a = sensor_rank(a.event);
  const int rank_b = sensor_rank(b.event);
  if (rank_a != rank_b) return rank_a > rank_b;
  const auto* rfid_a = std::get_if<io::RfidRecord>(&a.event);
  const auto* rfid_b = std::get_if<io::RfidRecord>(&b.event);
  if (rfid_a != nullptr && rfid_b != nullptr &&
      (rfid_a->tag_id != rfid_b->tag_id || rfid_a->antenna != rfid_b->antenna)) {
    return rfid_a->tag_id != rfid_b->tag_id ? rfid_a->tag_id > rfid_b->tag_id
                                            : rfid_a->antenna > rfid_b->antenna;
  }
  return a.sequence > b.sequence;
}

}  // namespace

void PipelineOptions::validate() const {
  if (!(output_rate_hz > 0.0) || !std::isfinite(output_rate_hz) || output_rate_hz > 1000.0) {
    throw Error("", 0, "output_rate_hz", "expected an output rate in (0, 1000] Hz");
  }
  if (!(reorder_window_s >= 0.0) || reorder_window_s > kMaxReorderWindowS) {
    throw Error("", 0, "reorder_window_s", "expected 0..60 [s] (0 = no reordering)");
  }
  if (!(max_coast_s > 0.0) || !std::isfinite(max_coast_s)) {
    throw Error("", 0, "max_coast_s", "expected > 0 [s]");
  }
  if (start_time_s && !std::isfinite(*start_time_s)) {
    throw Error("", 0, "initial.time_s", "expected a finite start time [s]");
  }
}

namespace {

// The value checks of input_rejection for one kind of record (SPEC §7): a non-finite value,
// then an absurd wheel / odometry speed; nullptr when the values may be used.
const char* value_rejection(const io::RfidRecord& record) {
  return std::isfinite(record.rssi) ? nullptr : reasons::kNonFiniteValue;
}
const char* value_rejection(const io::ImuRecord& record) {
  return record.accel.allFinite() && record.gyro.allFinite() ? nullptr : reasons::kNonFiniteValue;
}
const char* value_rejection(const io::WheelRecord& record) {
  if (!std::isfinite(record.speed)) return reasons::kNonFiniteValue;
  return std::abs(record.speed) > kMaxWheelSpeedMps ? reasons::kAbsurdWheelSpeed : nullptr;
}
const char* value_rejection(const io::CompassRecord& record) {
  return std::isfinite(record.yaw) ? nullptr : reasons::kNonFiniteValue;
}
const char* value_rejection(const io::RangeRecord& record) {
  return std::isfinite(record.range_m) && std::isfinite(record.sigma_m) ? nullptr
                                                                        : reasons::kNonFiniteValue;
}
const char* value_rejection(const io::GnssRecord& record) {
  const bool finite = record.position.allFinite() && std::isfinite(record.sigma_h_m) &&
                      std::isfinite(record.sigma_v_m) &&
                      (!record.speed_mps || std::isfinite(*record.speed_mps)) &&
                      (!record.course_rad || std::isfinite(*record.course_rad));
  return finite ? nullptr : reasons::kNonFiniteValue;
}
const char* value_rejection(const io::OdometryRecord& record) {
  if (!std::isfinite(record.speed_mps) || !std::isfinite(record.yaw_rate_rad_s)) {
    return reasons::kNonFiniteValue;
  }
  return std::abs(record.speed_mps) > kMaxWheelSpeedMps ? reasons::kAbsurdWheelSpeed : nullptr;
}

// input_rejection of one record: the time, then its values.
template <class Record>
const char* record_rejection(const Record& record, const std::optional<double>& last_t) {
  if (!std::isfinite(record.t)) return reasons::kNonFiniteTime;
  if (last_t && record.t < *last_t) return reasons::kTimeBackwards;
  return value_rejection(record);
}

}  // namespace

const char* input_rejection(const io::Event& event, const std::optional<double>& last_t) {
  return std::visit([&](const auto& record) { return record_rejection(record, last_t); }, event);
}

EventPipeline::EventPipeline(const EstimatorContext& context, const PipelineOptions& options)
    : context_(context), options_(options) {
  options_.validate();
  start_time_ = options_.start_time_s.value_or(-std::numeric_limits<double>::infinity());
}

void EventPipeline::on_odometry(const io::OdometryRecord&) { ignore(reasons::kSensorNotUsed); }

void EventPipeline::process(const io::Event& event, std::vector<Estimate>& out) {
  if (receiving_) on_received(event);
  if (options_.reorder_window_s <= 0.0) {
    // No window: each event in arrival order, rejected when older than the previous one.
    check_and_deliver(event, out);
    return;
  }
  // Window: values are checked now; the time only against what was already released.
  if (const char* reason = input_rejection(event, last_t_)) {
    reject(reason);
    return;
  }
  const double t = io::event_time(event);
  held_.push_back({t, sequence_++, event});
  std::push_heap(held_.begin(), held_.end(), later<Held>);
  newest_t_ = newest_t_ ? std::max(*newest_t_, t) : t;
  release_until(*newest_t_ - options_.reorder_window_s, out);
}

void EventPipeline::check_and_deliver(const io::Event& event, std::vector<Estimate>& out) {
  // One visit per event for its time, its checks and its hook (docs/performance.md "1-hour
  // locate and the pipeline's cost").
  std::visit(
      [&](const auto& record) {
        if (const char* reason = record_rejection(record, last_t_)) {
          reject(reason);
          return;
        }
        deliver(record, out);
      },
      event);
}

void EventPipeline::release_until(double t, std::vector<Estimate>& out) {
  while (!held_.empty() && held_.front().t <= t) {
    std::pop_heap(held_.begin(), held_.end(), later<Held>);
    const io::Event event = std::move(held_.back().event);
    held_.pop_back();
    // Checked on arrival (process); the window releases in time order: no check again.
    std::visit([&](const auto& record) { deliver(record, out); }, event);
  }
}

void EventPipeline::finish(std::vector<Estimate>& out) {
  release_until(std::numeric_limits<double>::infinity(), out);  // the whole reorder window
  if (has_pending_) flush_pending();
  if (last_t_) emit_until(*last_t_, true, out);
  on_finish(out);
  summary_.not_started_reason = not_started_reason();
}

EventGroup& EventPipeline::group_at(double t) {
  if (!has_pending_) {
    // Built in place in the one reused group: no group constructed, moved and destroyed
    // per instant, and its vectors keep their capacity.
    pending_.t = t;
    pending_.rfid.clear();
    pending_.ranges.clear();
    pending_.wheel_speed_mps.reset();
    pending_.compass_yaw_rad.reset();
    pending_.gnss.reset();
    has_pending_ = true;
  }
  return pending_;
}

const site::Tag* EventPipeline::resolve(io::TagId tag_id, int antenna,
                                        Eigen::Vector3d& p_antenna_body) {
  const site::Tag* tag = context_.tags != nullptr ? context_.tags->find(tag_id) : nullptr;
  if (tag == nullptr) {
    reject(reasons::kUnknownTag);
    return nullptr;
  }
  const bool have_antennas = context_.meta != nullptr && !context_.meta->antennas.empty();
  if (have_antennas) {
    if (antenna < 0 || static_cast<std::size_t>(antenna) >= context_.meta->antennas.size()) {
      reject(reasons::kUnknownAntenna);
      return nullptr;
    }
    p_antenna_body = context_.meta->antennas[static_cast<std::size_t>(antenna)];
  } else if (antenna != 0) {  // S: one reader at the vehicle centre
    reject(reasons::kUnknownAntenna);
    return nullptr;
  } else {
    p_antenna_body = Eigen::Vector3d::Zero();
  }
  return tag;
}

template <class Record>
void EventPipeline::deliver(const Record& record, std::vector<Estimate>& out) {
  const double t = record.t;
  if (t < start_time_) {
    last_t_ = t;  // still in time order
    ignore(reasons::kBeforeStartTime);
    return;
  }
  if (has_pending_ && t > pending_.t) flush_pending();
  if (!next_epoch_) {
    if (options_.epoch_grid == EpochGrid::kFromFirstEvent) {
      epoch_origin_ = t;
      next_epoch_ = 1;  // the first estimate one interval after the start
    } else {
      next_epoch_ = static_cast<long long>(std::ceil(t * options_.output_rate_hz));
    }
    next_epoch_t_ = epoch_time(*next_epoch_);
  }
  // Most events come before the next epoch; emit_until would then stop at its first test
  // (te >= t) with nothing to skip.
  if (next_epoch_t_ < t) emit_until(t, false, out);
  last_t_ = t;
  if constexpr (std::is_same_v<Record, io::RfidRecord> || std::is_same_v<Record, io::RangeRecord> ||
                std::is_same_v<Record, io::GnssRecord>) {
    coasted_ = false;  // a position again after a coast (PipelineOptions::max_coast_s)
  }

  using T = Record;
  if constexpr (std::is_same_v<T, io::ImuRecord>) {
    on_imu(record);  // predicts to t with the previous input (zero-order hold)
  } else if constexpr (std::is_same_v<T, io::OdometryRecord>) {
    wheel_ = record.speed_mps;
    on_odometry(record);
  } else if constexpr (std::is_same_v<T, io::RfidRecord>) {
    Eigen::Vector3d p_antenna_body;
    if (const site::Tag* tag = resolve(record.tag_id, record.antenna, p_antenna_body)) {
      group_at(t).rfid.push_back({record, tag, p_antenna_body});
    }
  } else if constexpr (std::is_same_v<T, io::RangeRecord>) {
    Eigen::Vector3d p_antenna_body;
    if (const site::Tag* tag = resolve(record.tag_id, record.antenna, p_antenna_body)) {
      group_at(t).ranges.push_back({record, tag, p_antenna_body});
    }
  } else if constexpr (std::is_same_v<T, io::WheelRecord>) {
    EventGroup& group = group_at(t);
    if (group.wheel_speed_mps) {
      reject(reasons::kDuplicateWheel);
    } else {
      group.wheel_speed_mps = record.speed;
      wheel_ = record.speed;
    }
  } else if constexpr (std::is_same_v<T, io::CompassRecord>) {
    EventGroup& group = group_at(t);
    if (group.compass_yaw_rad) {
      reject(reasons::kDuplicateCompass);
    } else {
      group.compass_yaw_rad = math::wrap_angle(record.yaw);
      compass_ = group.compass_yaw_rad;
    }
  } else {
    static_assert(std::is_same_v<T, io::GnssRecord>, "every event kind is delivered");
    EventGroup& group = group_at(t);
    if (group.gnss) {
      reject(reasons::kDuplicateGnss);
    } else {
      group.gnss = record;
    }
  }
  if (!options_.group_by_time && has_pending_) flush_pending();  // each reading at once
}

void EventPipeline::flush_pending() {
  has_pending_ = false;
  on_group(pending_);
}

double EventPipeline::epoch_time(long long k) const {
  const double offset = static_cast<double>(k) / options_.output_rate_hz;
  return options_.epoch_grid == EpochGrid::kFromFirstEvent ? epoch_origin_ + offset : offset;
}

void EventPipeline::publish(const std::optional<Estimate>& estimate, std::vector<Estimate>& out) {
  const bool finite = estimate && estimate->position.allFinite() &&
                      estimate->velocity.allFinite() && std::isfinite(estimate->yaw) &&
                      estimate->covariance.allFinite();
  if (finite && !coasting_epoch_) {
    out.push_back(*estimate);
    ++summary_.epochs;
  } else {
    ++summary_.epochs_without_fix;
  }
}

void EventPipeline::emit_until(double t, bool inclusive, std::vector<Estimate>& out) {
  if (!next_epoch_) return;
  // Most events come before the next epoch: the loop below would then stop at its first test
  // (te >= t) with nothing to skip; say so without the ceil (docs/performance.md, "1-hour
  // locate and the pipeline's cost"; deliver() makes the same test before calling).
  if (!inclusive && next_epoch_t_ >= t) return;
  const double rate = options_.output_rate_hz;
  const double x =
      (options_.epoch_grid == EpochGrid::kFromFirstEvent ? t - epoch_origin_ : t) * rate;
  const auto last = static_cast<long long>(inclusive ? std::floor(x) : std::ceil(x) - 1);
  if (last - *next_epoch_ > kMaxEpochsPerEvent) {
    const long long skipped = last - kMaxEpochsPerEvent - *next_epoch_;
    summary_.epochs_without_fix += static_cast<std::size_t>(skipped);
    *next_epoch_ += skipped;
    on_epochs_skipped(static_cast<std::size_t>(skipped));
  }
  for (; *next_epoch_ <= last; ++*next_epoch_) {
    const double te = epoch_time(*next_epoch_);
    if ((inclusive && te > t) || (!inclusive && te >= t)) break;  // guards rounding of t * rate
    // PipelineOptions::max_coast_s: nothing has arrived for that long before this epoch; the
    // epochs stay without fix until a position-bearing input (a tag reading, a range, a GNSS
    // fix) has arrived, as the method's position after the gap is only its coast. Only what
    // an epoch publishes now: a smoother's output at the end is not a coast.
    if (last_t_ && te - *last_t_ > options_.max_coast_s) coasted_ = true;
    coasting_epoch_ = coasted_;
    on_epoch(te, out);
    coasting_epoch_ = false;
  }
  next_epoch_t_ = epoch_time(*next_epoch_);
}

}  // namespace tagnav::estimators
