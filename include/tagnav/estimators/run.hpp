#pragma once
/// \file
/// Running an estimator over a whole dataset: the loop every caller (CLI `locate`, `demo`,
/// experiments, benchmarks) would otherwise repeat.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"

namespace tagnav::io {
class EventStream;
}

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// Everything an estimator borrows from a dataset, owned in one place (the road is built
/// from the dataset's RoadSpec when it has one).
class DatasetContext {
 public:
  /// `ranging` may be null (each method then uses its documented default model).
  DatasetContext(const io::Dataset& dataset, const ranging::RangingModel* ranging);
  [[nodiscard]] const EstimatorContext& context() const noexcept { return context_; }
  [[nodiscard]] const geo::Road* road() const noexcept { return road_ ? &*road_ : nullptr; }

 private:
  std::optional<geo::Road> road_;
  EstimatorContext context_;
};

/// Result of one whole run.
struct RunResult {
  std::string method;
  std::vector<Estimate> estimates;
  RunSummary summary;
  double wall_time_s = 0.0;  ///< processing time, excluding dataset loading
  /// Input events: those fed to the estimator (= summary.events_accounted(): used + ignored +
  /// rejected) plus any the caller refused before feeding and added to summary.rejected
  /// (`locate --follow`: malformed lines, timestamps going back), so the sum still holds.
  std::size_t events_total = 0;
};

/// Progress: fraction of events processed, in [0, 1]; called at most ~100 times per run.
using RunProgress = std::function<void(double fraction)>;

/// Feeds every event of `dataset` in stream order (io::EventStream) to `estimator`, then
/// finish(). Lane recognition is applied to every estimate when the context has a road and
/// the method left lane = -1.
[[nodiscard]] RunResult run_estimator(Estimator& estimator, const io::Dataset& dataset,
                                      const geo::Road* road, const RunProgress& progress = {});

/// The same over the events of `events`, e.g. io::DatasetReading::events(), whose IMU
/// records arrive while imu.csv is still being parsed (the loop then waits for them): the
/// estimates are those of the complete dataset's run. events_total counts the events fed;
/// progress fractions are over events.size() once the first event is known (an upper
/// bound while a feed is open); wall_time_s includes any wait for the reader.
[[nodiscard]] RunResult run_estimator(Estimator& estimator, const io::EventStream& events,
                                      const geo::Road* road, const RunProgress& progress = {});

/// Why a run gave no estimate: the method's own reason (RunSummary::not_started_reason), else
/// "no estimate from N events" with the largest reason its events went unused; "" when it
/// gave estimates or had no input.
[[nodiscard]] std::string no_estimate_reason(const RunResult& run);

/// make_estimator + run_estimator.
[[nodiscard]] RunResult run_method(const std::string& method, const YAML::Node& config,
                                   const io::Dataset& dataset, const DatasetContext& context,
                                   const RunProgress& progress = {});

}  // namespace tagnav::estimators
