#include "tagnav/estimators/run.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>

#include "tagnav/core/huge_pages.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/io/event_stream.hpp"

namespace tagnav::estimators {

DatasetContext::DatasetContext(const io::Dataset& dataset, const ranging::RangingModel* ranging) {
  if (dataset.meta.road) road_.emplace(*dataset.meta.road);
  context_.meta = &dataset.meta;
  context_.tags = &dataset.tags;
  context_.road = road_ ? &*road_ : nullptr;
  context_.ranging = ranging;
}

RunResult run_estimator(Estimator& estimator, const io::Dataset& dataset, const geo::Road* road,
                        const RunProgress& progress) {
  return run_estimator(estimator, io::EventStream(dataset), road, progress);
}

namespace {

// A stream shorter than this reserves nothing: its vector's growth costs little.
constexpr std::size_t kReserveMinEvents = 100'000;

void reserve_for_stream(std::vector<Estimate>& estimates, std::size_t fed, std::size_t total) {
  const double per_event = static_cast<double>(estimates.size()) / static_cast<double>(fed);
  const auto expected = static_cast<std::size_t>(per_event * static_cast<double>(total) * 1.02);
  estimates.reserve(expected + 16);
  core::advise_huge_pages(estimates);  // written once, front to back
}

}  // namespace

RunResult run_estimator(Estimator& estimator, const io::EventStream& events, const geo::Road* road,
                        const RunProgress& progress) {
  RunResult result;
  result.method = estimator.name();
  const auto start = std::chrono::steady_clock::now();
  // begin() before size(): over an IMU feed it waits for the first rows, and the size then
  // counts the rows the reader expects.
  auto event = events.begin();
  const auto end = events.end();
  const std::size_t total = events.size();
  const std::size_t progress_step = total / 100 + 1;
  std::size_t fed = 0;
  // The estimates vector's doublings each copy it into fresh pages (page faults are ~4 us
  // each on the VMs measured): on the 1-hour drive ~5 % of fukf's run. Once a thirty-second
  // of a long stream is in, the rows so far, scaled to the whole stream, are reserved once
  // (a method whose rate changes later only grows the vector as before).
  const std::size_t reserve_at = total >= kReserveMinEvents ? total / 32 : 0;
  for (; event != end; ++event) {
    estimator.process((*event).to_event(), result.estimates);
    ++fed;
    if (fed == reserve_at) reserve_for_stream(result.estimates, fed, total);
    if (progress && fed % progress_step == 0)
      progress(std::min(1.0, static_cast<double>(fed) / static_cast<double>(total)));
  }
  estimator.finish(result.estimates);
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (progress) progress(1.0);
  result.events_total = fed;
  result.summary = estimator.summary();
  if (road != nullptr) apply_lane_recognition(*road, result.estimates, {}, /*overwrite=*/false);
  return result;
}

RunResult run_method(const std::string& method, const YAML::Node& config,
                     const io::Dataset& dataset, const DatasetContext& context,
                     const RunProgress& progress) {
  const auto estimator = make_estimator(method, context.context(), config);
  return run_estimator(*estimator, dataset, context.road(), progress);
}

std::string no_estimate_reason(const RunResult& run) {
  if (!run.estimates.empty() || run.events_total == 0) return "";
  if (!run.summary.not_started_reason.empty()) return run.summary.not_started_reason;
  // The method did not say: name the largest reason its events went unused.
  std::pair<std::string, std::size_t> top{"", 0};
  for (const auto* counts : {&run.summary.ignored, &run.summary.rejected}) {
    for (const auto& [reason, count] : *counts) {
      if (count > top.second) top = {reason, count};
    }
  }
  std::string why = "no estimate from " + std::to_string(run.events_total) + " events";
  if (top.second > 0) why += " (" + std::to_string(top.second) + " of them: " + top.first + ")";
  return why;
}

}  // namespace tagnav::estimators
