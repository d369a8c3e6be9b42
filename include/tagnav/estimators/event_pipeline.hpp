#pragma once
/// \file
/// The one event pipeline of the streaming methods (issue 12 item 1): everything between the
/// time-ordered event stream and a method's model. It checks every event (non-finite time or
/// value, time going backwards, absurd wheel speed), holds a bounded reorder window for
/// readings that arrive late, ignores events before a configured start time, looks up the
/// tag and the antenna lever arm of every RFID / ranging-radio reading, groups the
/// measurements that share a timestamp, schedules the output epochs on the grid
/// k / output_rate_hz and keeps the accounting of RunSummary (used + ignored + rejected =
/// events fed) with the reasons of one catalogue (`reasons` below). A method derives from
/// EventPipeline and implements only its hooks: on_imu, on_odometry, on_group, estimate_at
/// (and, optionally, not_started_reason; on_epoch / on_finish for a method whose output is
/// delayed, e.g. by a smoother; on_epochs_skipped; on_received). docs/architecture.md "Where
/// to add things".

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::site {
struct Tag;
}

namespace tagnav::estimators {

/// The catalogue of accounting reasons (RunSummary::ignored / rejected), each named once.
/// Rejected: the event is refused for what it contains. Ignored: valid input the method does
/// not use, by design or by configuration.
namespace reasons {
// Rejected by the pipeline (SPEC §7).
inline constexpr const char* kNonFiniteTime = "non-finite time";
inline constexpr const char* kTimeBackwards = "time going backwards";
inline constexpr const char* kNonFiniteValue = "non-finite value";
inline constexpr const char* kAbsurdWheelSpeed = "absurd wheel speed";
inline constexpr const char* kUnknownTag = "unknown_tag";
inline constexpr const char* kUnknownAntenna = "unknown_antenna";
inline constexpr const char* kDuplicateWheel = "duplicate wheel reading";
inline constexpr const char* kDuplicateCompass = "duplicate compass reading";
inline constexpr const char* kDuplicateGnss = "duplicate gnss fix";
// Rejected by a method's measurement models.
inline constexpr const char* kRangeOutOfLimits = "range out of limits";
inline constexpr const char* kGnssGated = "gnss fix gated";
// Ignored by the pipeline.
inline constexpr const char* kBeforeStartTime = "before initial.time_s";
// Ignored by a method.
inline constexpr const char* kBeforeInitialisation = "before initialisation";
inline constexpr const char* kSensorNotUsed = "sensor not used by this method";
inline constexpr const char* kRangesNotUsedByDr = "ranges not used by dr";
inline constexpr const char* kRangesOff = "ranges not used by configuration";
inline constexpr const char* kWheelOff = "wheel not used by configuration";
inline constexpr const char* kCompassOff = "compass not used by configuration";
inline constexpr const char* kImuOff = "imu not used by configuration";
inline constexpr const char* kGnssOff = "gnss not used by configuration";
inline constexpr const char* kGnssNotUsedByDr = "gnss not used by dr";
inline constexpr const char* kNotUsedByRfidEkf = "not used by rfid-ekf";
inline constexpr const char* kNotUsedByMultilateration = "not used by multilateration";
inline constexpr const char* kNotUsedByTogashi = "not used by togashi";
// Rejected by togashi's RSSI -> distance conversion (T eq. (1) or the ranging model).
inline constexpr const char* kNoDistanceFromRssi = "no finite distance from rssi";
// Ignored by tight.
inline constexpr const char* kBeyondMaxRange = "beyond ranging.max_range_m";
inline constexpr const char* kRssiWhileStopped = "rssi while stopped (position held)";
inline constexpr const char* kOdometryOff = "odometry not used by configuration";
// Ignored by the Song filters' standstill hold (`standstill: {hold_ranges: true}`).
inline constexpr const char* kRangesWhileStopped = "ranges while stopped (position held)";
// Rejected by tight's chi-square gate (one scalar row per reading) or its filter: the
// latter is account_update's text for filter::UpdateStatus's innovation failure.
inline constexpr const char* kRssiGated = "rssi gated (chi-square)";
inline constexpr const char* kWheelGated = "wheel gated (chi-square)";
inline constexpr const char* kCompassGated = "compass gated (chi-square)";
inline constexpr const char* kOdometryGated = "odometry gated (chi-square)";
inline constexpr const char* kRangeGated = "range gated (chi-square)";
inline constexpr const char* kInnovationNotPositiveDefinite =
    "filter: innovation covariance not positive-definite";
}  // namespace reasons

/// Wheel speeds beyond this are physically absurd for a road vehicle [m/s] (SPEC §7's
/// example is 300 m/s; io/plausibility.hpp's file limit is wider).
inline constexpr double kMaxWheelSpeedMps = 100.0;

/// The input checks every streaming method applies before using an event (SPEC §7): a
/// non-finite time, a time before `last_t`, a non-finite value or an absurd wheel / odometry
/// speed. Returns the rejection reason (one of `reasons`) or nullptr when the event may be
/// used.
[[nodiscard]] const char* input_rejection(const io::Event& event,
                                          const std::optional<double>& last_t);

/// An RFID packet whose tag and antenna the pipeline resolved.
struct TagReading {
  io::RfidRecord record;
  const site::Tag* tag = nullptr;                            ///< never null
  Eigen::Vector3d p_antenna_body = Eigen::Vector3d::Zero();  ///< lever arm [m]
};

/// A ranging-radio distance (ranges.csv) whose tag / anchor and antenna were resolved.
struct RadioRangeReading {
  io::RangeRecord record;
  const site::Tag* tag = nullptr;                            ///< never null
  Eigen::Vector3d p_antenna_body = Eigen::Vector3d::Zero();  ///< lever arm [m]
};

/// The measurements that share one timestamp (motion inputs — IMU, odometry — go to their
/// hooks at once, before the group of their instant is complete).
struct EventGroup {
  double t = 0.0;
  std::vector<TagReading> rfid;
  std::vector<RadioRangeReading> ranges;
  std::optional<double> wheel_speed_mps;
  std::optional<double> compass_yaw_rad;  ///< wrapped to (−π, π]
  std::optional<io::GnssRecord> gnss;
  [[nodiscard]] std::size_t events() const {
    return rfid.size() + ranges.size() + (wheel_speed_mps ? 1 : 0) + (compass_yaw_rad ? 1 : 0) +
           (gnss ? 1 : 0);
  }
};

/// Where the output epochs lie.
enum class EpochGrid {
  kAbsolute,        ///< t = k / output_rate_hz (k integer): every method on one clock
  kFromFirstEvent,  ///< t = t0 + n / output_rate_hz, n >= 1, t0 = the first event's time
};

/// Settings of the pipeline.
struct PipelineOptions {
  double output_rate_hz = 10.0;  ///< estimate epochs per second, (0, 1000]
  /// kFromFirstEvent: one estimate every 1 / output_rate_hz after the start (T Tab. IV: T =
  /// 1 s after the first reading), the first one 1 / output_rate_hz after t0.
  EpochGrid epoch_grid = EpochGrid::kAbsolute;
  /// Late readings [s]: an event may arrive up to this long after a later-stamped one and
  /// is still processed in time order (events are held back by this much). 0 = none: an
  /// event older than the previous one is rejected ("time going backwards"), as before.
  /// Events of one time leave the window in the event stream's sensor order (imu <
  /// odometry < wheel < compass < gnss < range < rfid, io/event_stream.hpp), RFID readings
  /// by (tag, antenna), then in arrival order: the order does not depend on which came late.
  double reorder_window_s = 0.0;
  /// true: the measurements of one timestamp go to on_group together, once the instant is
  /// complete. false: each measurement is its own EventGroup, handed over at once in arrival
  /// order (a method that updates with every reading at its own reception time, `tight`).
  bool group_by_time = true;
  /// Events before this time [s] are ignored ("before initial.time_s"); unset = none.
  std::optional<double> start_time_s;
  /// Coasting limit [s]: an epoch more than this long after the last event of any kind is
  /// without fix (counted in epochs_without_fix), whatever the method predicts, and so is
  /// every later one until a position-bearing input arrives (a tag reading, a range, a GNSS
  /// fix): with no input at all a filter only extrapolates its last velocity, and its
  /// position after the gap is that coast. What an epoch publishes as it is emitted; a
  /// smoother's output at the end of the run is left to the smoother. Found with the locate fuzz
  /// target's input in session 17: a 30 m/s drive with a 509 s gap in every input put four methods
  /// 15 km off the map. > 0.
  double max_coast_s = 10.0;
  /// Throws tagnav::Error naming the field.
  void validate() const;
};

/// The pipeline base of a streaming method (see the file comment).
class EventPipeline : public Estimator {
 public:
  EventPipeline(const EstimatorContext& context, const PipelineOptions& options);
  // Not copyable: the counter cache points into this pipeline's own summary.
  EventPipeline(const EventPipeline&) = delete;
  EventPipeline& operator=(const EventPipeline&) = delete;

  void process(const io::Event& event, std::vector<Estimate>& out) final;
  void finish(std::vector<Estimate>& out) final;
  [[nodiscard]] const RunSummary& summary() const final { return summary_; }

 protected:
  /// An IMU sample (checked, in time order, after the groups of earlier instants).
  virtual void on_imu(const io::ImuRecord& imu) = 0;
  /// An odometry sample (speed + yaw rate); default: ignored (kSensorNotUsed).
  virtual void on_odometry(const io::OdometryRecord& odometry);
  /// The measurements of one instant; account for every event with accept(), ignore() or
  /// reject().
  virtual void on_group(const EventGroup& group) = 0;
  /// The estimate at output time t (>= every processed event time), or nullopt (no fix).
  /// Every method implements it unless it overrides on_epoch (default: no fix).
  virtual std::optional<Estimate> estimate_at(double t) {
    static_cast<void>(t);
    return std::nullopt;
  }
  /// The output of epoch t, called once per epoch in time order after every event at or
  /// before t. Default: publish(estimate_at(t), out). A method whose output is delayed (a
  /// fixed-lag smoother, or a start that looks ahead) overrides it and publishes its
  /// estimates when they exist — then, in a later epoch, or in on_finish; every epoch must be
  /// published exactly once (as an estimate or without fix) so that RunSummary::epochs +
  /// epochs_without_fix counts the epochs of the run.
  virtual void on_epoch(double t, std::vector<Estimate>& out) { publish(estimate_at(t), out); }
  /// Called by finish() after the last epoch (and before not_started_reason()): a method
  /// that holds estimates back (a fixed-interval smoother) publishes them here. Default: none.
  virtual void on_finish(std::vector<Estimate>& out) { static_cast<void>(out); }
  /// `count` epochs were skipped without calling on_epoch (an input gap of more than
  /// 100,000 epochs: a corrupt timestamp) and counted without fix. Default: nothing more.
  virtual void on_epochs_skipped(std::size_t count) { static_cast<void>(count); }
  /// Every event as it arrives, before any check or the reorder window (a method that keeps
  /// its input for an offline re-run: tight's self-calibration). Default: nothing, and the
  /// pipeline then stops calling it (no virtual call per event for the methods that do not
  /// override it); an override must therefore not call this default.
  virtual void on_received(const io::Event& event) {
    static_cast<void>(event);
    receiving_ = false;
  }
  /// At the end of the input: empty when the method started, else what it lacked (copied
  /// into RunSummary::not_started_reason so that the CLI can exit non-zero).
  [[nodiscard]] virtual std::string not_started_reason() const { return {}; }

  /// Appends one epoch's estimate to `out` and counts it (RunSummary::epochs), or counts an
  /// epoch without fix when there is none or it is not finite.
  void publish(const std::optional<Estimate>& estimate, std::vector<Estimate>& out);

  /// Replaces the accounting with that of another run of the same input (tight's
  /// self-calibration re-runs the drive and reports its last pass).
  void adopt_summary(const RunSummary& summary) {
    summary_ = summary;
    counters_.clear();  // they pointed into the replaced maps
    last_counter_ = 0;
  }

  void accept(std::size_t events = 1) { summary_.events_used += events; }
  /// Events refused for what they contain (RunSummary::rejected).
  void reject(const std::string& reason, std::size_t events = 1) {
    if (events > 0) summary_.rejected[reason] += events;
  }
  /// As above for a reason with static storage (a string literal, `reasons::*`): its counter
  /// is found by the pointer after the first use (no std::string built, no map searched).
  void reject(const char* reason, std::size_t events = 1) {
    count_cached(summary_.rejected, reason, events);
  }
  /// Valid events this method does not use (RunSummary::ignored); cached like reject().
  void ignore(const char* reason, std::size_t events = 1) {
    count_cached(summary_.ignored, reason, events);
  }
  /// Accounts for one filter update of `events` events: used when applied, else rejected
  /// with the filter's status ("filter: gated", ...). Returns whether it was applied.
  bool account_update(const filter::UpdateResult& result, std::size_t events) {
    if (result.applied()) {
      accept(events);
      return true;
    }
    reject("filter: " + std::string(filter::to_string(result.status)), events);
    return false;
  }
  [[nodiscard]] const EstimatorContext& context() const noexcept { return context_; }
  [[nodiscard]] const PipelineOptions& pipeline_options() const noexcept { return options_; }
  /// Latest compass reading seen so far (any time <= now, wrapped).
  [[nodiscard]] const std::optional<double>& latest_compass() const noexcept { return compass_; }
  /// Latest wheel speed (wheel.csv or odometry.csv) seen so far [m/s].
  [[nodiscard]] const std::optional<double>& latest_wheel() const noexcept { return wheel_; }

 private:
  void count_cached(std::map<std::string, std::size_t>& counts, const char* reason,
                    std::size_t events) {
    if (events == 0) return;
    // A method counts the same reason for event after event (e.g. every IMU sample of a
    // method without a motion model): the last counter used is tried first.
    if (last_counter_ < counters_.size()) {
      const Counter& last = counters_[last_counter_];
      if (last.reason == reason && last.map == &counts) {
        *last.count += events;
        return;
      }
    }
    for (std::size_t i = 0; i < counters_.size(); ++i) {
      if (counters_[i].reason == reason && counters_[i].map == &counts) {
        *counters_[i].count += events;
        last_counter_ = i;
        return;
      }
    }
    std::size_t& count = counts[reason];
    count += events;
    last_counter_ = counters_.size();
    counters_.push_back({reason, &counts, &count});
  }
  /// Checks one event (input_rejection) and delivers it: one visit of the event per call.
  void check_and_deliver(const io::Event& event, std::vector<Estimate>& out);
  /// The event's way to its hook after its checks: start time, groups, epochs, look-ups.
  template <class Record>
  void deliver(const Record& record, std::vector<Estimate>& out);
  void release_until(double t, std::vector<Estimate>& out);
  void flush_pending();
  void emit_until(double t, bool inclusive, std::vector<Estimate>& out);
  [[nodiscard]] double epoch_time(long long k) const;
  /// Tag and lever arm of a reading; nullptr with the rejection counted when unknown.
  const site::Tag* resolve(io::TagId tag_id, int antenna, Eigen::Vector3d& p_antenna_body);
  EventGroup& group_at(double t);

  EstimatorContext context_;
  PipelineOptions options_;
  RunSummary summary_;
  /// The group of the current instant, built in place and reused (its vectors keep their
  /// capacity): valid while has_pending_.
  EventGroup pending_;
  bool has_pending_ = false;
  bool receiving_ = true;         ///< on_received is called (false once the default ran)
  std::optional<double> last_t_;  ///< time of the last dispatched event
  bool coasted_ = false;          ///< an epoch beyond max_coast_s, no position-bearing input since
  bool coasting_epoch_ = false;   ///< the epoch being emitted is coasted_ (publish: no fix)
  /// Events before this are ignored: PipelineOptions::start_time_s, or -inf when unset.
  double start_time_ = 0.0;
  std::optional<long long> next_epoch_;  ///< index k of the next output time k / rate
  double next_epoch_t_ = 0.0;            ///< epoch_time(*next_epoch_), kept with it
  double epoch_origin_ = 0.0;            ///< t0 of EpochGrid::kFromFirstEvent
  std::optional<double> compass_;
  std::optional<double> wheel_;
  struct Held {
    double t;
    std::uint64_t sequence;  ///< arrival order (the last tie-break)
    io::Event event;
  };
  std::vector<Held> held_;  ///< the reorder window, a min-heap (reorder_window_s's order)
  std::uint64_t sequence_ = 0;
  std::optional<double> newest_t_;  ///< latest time received (reorder window)
  struct Counter {
    const char* reason;
    const std::map<std::string, std::size_t>* map;  ///< summary_.ignored or summary_.rejected
    std::size_t* count;                             ///< into *map (map nodes never move)
  };
  std::vector<Counter> counters_;
  std::size_t last_counter_ = 0;  ///< index into counters_ of the last one used
};

}  // namespace tagnav::estimators
