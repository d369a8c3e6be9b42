// The event pipeline's epoch schedule and its hooks for methods with delayed output
// (event_pipeline.hpp): EpochGrid::kFromFirstEvent, on_epoch, on_finish, publish.
#include "tagnav/estimators/event_pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace tagnav::estimators {
namespace {

// A method that records what the pipeline asked of it: the time of the newest event seen by
// each estimate_at call, and holds every second estimate back to on_finish when `defer`.
class Recorder final : public EventPipeline {
 public:
  Recorder(const PipelineOptions& options, bool defer)
      : EventPipeline(EstimatorContext{}, options), defer_(defer) {}
  [[nodiscard]] std::string name() const override { return "recorder"; }

  std::vector<double> epoch_times;
  std::vector<double> newest_event_at_epoch;
  bool finish_called_after_last_epoch = false;
  std::vector<std::size_t> group_sizes;  ///< events per on_group call

 private:
  void on_imu(const io::ImuRecord& imu) override {
    newest_ = imu.t;
    accept();
  }
  void on_group(const EventGroup& group) override {
    newest_ = group.t;
    group_sizes.push_back(group.events());
    accept(group.events());
  }
  std::optional<Estimate> estimate_at(double t) override {
    epoch_times.push_back(t);
    newest_event_at_epoch.push_back(newest_);
    Estimate estimate;
    estimate.t = t;
    return estimate;
  }
  void on_epoch(double t, std::vector<Estimate>& out) override {
    const std::optional<Estimate> estimate = estimate_at(t);
    if (defer_ && epoch_times.size() % 2 == 0) {
      held_.push_back(*estimate);  // published in on_finish
      return;
    }
    publish(estimate, out);
  }
  void on_finish(std::vector<Estimate>& out) override {
    finish_called_after_last_epoch = !epoch_times.empty();
    for (const Estimate& estimate : held_) publish(estimate, out);
    held_.clear();
  }

  bool defer_ = false;
  double newest_ = -1.0;
  std::vector<Estimate> held_;
};

std::vector<io::Event> drive(double t0, double t1, double step) {
  std::vector<io::Event> events;
  for (double t = t0; t <= t1 + 1e-12; t += step) {
    io::ImuRecord imu;
    imu.t = t;
    events.emplace_back(imu);
    events.emplace_back(io::WheelRecord{t, 5.0});
  }
  return events;
}

// Tolerance on epoch times built by t0 + n / rate [s] (a few ulps of times around 5 s).
constexpr double kTimeTolerance = 1e-12;

// Feeds `events` and finishes; returns the estimates.
std::vector<Estimate> run(EventPipeline& method, const std::vector<io::Event>& events) {
  std::vector<Estimate> out;
  for (const io::Event& event : events) method.process(event, out);
  method.finish(out);
  return out;
}

// What a 1 Hz run on the given grid asked of the method, over events every 0.25 s from 0.37 s.
struct Asked {
  std::vector<double> epoch_times;
  std::vector<double> newest_event_at_epoch;
  RunSummary summary;
};
Asked run_one_hertz(EpochGrid grid) {
  PipelineOptions options;
  options.output_rate_hz = 1.0;
  options.epoch_grid = grid;
  Recorder method(options, false);
  static_cast<void>(run(method, drive(0.37, 4.87, 0.25)));
  return {method.epoch_times, method.newest_event_at_epoch, method.summary()};
}

TEST(EventPipeline, EpochsFromTheFirstEventStartOneIntervalAfterIt) {
  const Asked method = run_one_hertz(EpochGrid::kFromFirstEvent);
  // THEN the epochs are 1.37, 2.37, 3.37, 4.37 (4.87 + 0.5 is past the last event)
  ASSERT_EQ(method.epoch_times.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_NEAR(method.epoch_times[k], 1.37 + static_cast<double>(k), kTimeTolerance);
    // AND each one saw every event up to its time, none after (events every 0.25 s from 0.37)
    EXPECT_NEAR(method.newest_event_at_epoch[k], 1.37 + static_cast<double>(k), kTimeTolerance);
  }
  EXPECT_EQ(method.summary.epochs, 4u);
  EXPECT_EQ(method.summary.epochs_without_fix, 0u);
}

TEST(EventPipeline, AbsoluteGridIsUnchangedByTheFirstEventTime) {
  const Asked method = run_one_hertz(EpochGrid::kAbsolute);
  // THEN the epochs are k / rate from ceil(0.37): 1, 2, 3, 4
  ASSERT_EQ(method.epoch_times.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(method.epoch_times[k], 1.0 + static_cast<double>(k));
    EXPECT_LE(method.newest_event_at_epoch[k], method.epoch_times[k]);
  }
}

TEST(EventPipeline, DeferredEpochsArePublishedInOnFinishAndCountedOnce) {
  PipelineOptions options;
  options.output_rate_hz = 2.0;
  Recorder method(options, true);
  const std::vector<io::Event> events = drive(0.0, 3.0, 0.1);
  const std::vector<Estimate> out = run(method, events);
  // Epochs 0, 0.5, ..., 3.0: seven, every second one held back to on_finish.
  ASSERT_EQ(method.epoch_times.size(), 7u);
  EXPECT_TRUE(method.finish_called_after_last_epoch);
  ASSERT_EQ(out.size(), 7u);
  EXPECT_EQ(method.summary().epochs, 7u);
  EXPECT_EQ(method.summary().epochs_without_fix, 0u);
  // The immediate ones first (t = 0, 1, 2, 3), then the held ones (0.5, 1.5, 2.5).
  EXPECT_EQ(out[3].t, 3.0);
  EXPECT_EQ(out[4].t, 0.5);
  EXPECT_EQ(method.summary().events_accounted(), events.size());
}

TEST(EventPipeline, NonFiniteEstimateIsAnEpochWithoutFix) {
  PipelineOptions options;
  // A method whose every estimate has a NaN position.
  struct Nan final : EventPipeline {
    explicit Nan(const PipelineOptions& o) : EventPipeline(EstimatorContext{}, o) {}
    [[nodiscard]] std::string name() const override { return "nan"; }
    void on_imu(const io::ImuRecord&) override { accept(); }
    void on_group(const EventGroup& group) override { accept(group.events()); }
    std::optional<Estimate> estimate_at(double) override {
      Estimate e;
      e.position.x() = std::nan("");
      return e;
    }
  } nan_method(options);
  EXPECT_TRUE(run(nan_method, drive(0.0, 0.5, 0.1)).empty());
  EXPECT_EQ(nan_method.summary().epochs, 0u);
  EXPECT_EQ(nan_method.summary().epochs_without_fix, 6u);  // 0, 0.1, ..., 0.5
}

TEST(EventPipeline, UngroupedReadingsArriveOneByOneAtTheirOwnTime) {
  // GIVEN two wheel readings and a compass reading of one instant
  const std::vector<io::Event> events = {io::WheelRecord{1.0, 5.0}, io::WheelRecord{1.0, 5.1},
                                         io::CompassRecord{1.0, 0.2}, io::WheelRecord{2.0, 5.0}};
  PipelineOptions options;
  // WHEN grouped by time THEN one group per instant, the second wheel rejected as a duplicate
  Recorder grouped(options, false);
  static_cast<void>(run(grouped, events));
  EXPECT_EQ(grouped.group_sizes, (std::vector<std::size_t>{2, 1}));
  EXPECT_EQ(grouped.summary().rejected.at(reasons::kDuplicateWheel), 1u);
  // WHEN not grouped THEN every reading is its own group, none refused
  options.group_by_time = false;
  Recorder single(options, false);
  static_cast<void>(run(single, events));
  EXPECT_EQ(single.group_sizes, (std::vector<std::size_t>{1, 1, 1, 1}));
  EXPECT_TRUE(single.summary().rejected.empty());
  EXPECT_EQ(single.summary().events_accounted(), events.size());
}

}  // namespace
}  // namespace tagnav::estimators
