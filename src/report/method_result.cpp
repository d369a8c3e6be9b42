#include "tagnav/report/method_result.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace tagnav::report {

MethodResult make_method_result(const estimators::RunResult& run, const eval::Metrics& metrics,
                                double drive_duration_s) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  MethodResult result;
  result.name = run.method;
  result.estimates = run.estimates;
  for (const auto& epoch : metrics.per_epoch) {
    result.error_time_s.push_back(epoch.t);
    result.error_m.push_back(epoch.horizontal_m);
    result.nees.push_back(epoch.has_covariance ? epoch.nees : kNaN);
  }
  const bool scored = metrics.epochs_scored > 0;
  const auto stat = [&](double value) { return scored ? value : kNaN; };
  const double lateral_rms = metrics.lateral_abs.count > 0 ? metrics.lateral_abs.rms : kNaN;
  result.summary = {
      {"RMS [m]", stat(metrics.horizontal.rms)},
      {"mean [m]", stat(metrics.horizontal.mean)},
      {"median [m]", stat(metrics.horizontal.median)},
      {"p95 [m]", stat(metrics.horizontal.p95)},
      {"max [m]", stat(metrics.horizontal.max)},
      {"lateral RMS [m]", lateral_rms},
      {"lane rate", metrics.lane_epochs > 0 ? metrics.lane_rate : kNaN},
      {"availability", scored ? metrics.fix_availability : kNaN},
      // Honesty of the reported σ (issue 15): mean NEES (expected 2) and the share of truth
      // inside the reported 95 % ellipse (expected 0.95).
      {"NEES mean", metrics.consistency.epochs > 0 ? metrics.consistency.nees_mean : kNaN},
      {"95 % coverage", metrics.consistency.epochs > 0 ? metrics.consistency.coverage_95 : kNaN},
      {"rate [Hz]", scored ? metrics.output_rate_hz : kNaN},
      {"run time [ms]", run.wall_time_s * 1e3},
      {"x real time", run.wall_time_s > 0 ? drive_duration_s / run.wall_time_s : kNaN},
  };
  if (run.estimates.empty()) {
    result.messages.emplace_back("no fix at all: the method produced no estimate on this drive");
  }
  if (metrics.outside_truth > 0) {
    result.messages.push_back(std::to_string(metrics.outside_truth) +
                              " estimates fall outside the ground truth's time span and were not "
                              "scored (estimates of another dataset?)");
  }
  if (!run.summary.ignored.empty()) {
    // Not a warning: input the method does not use by design or configuration.
    std::string ignored;
    for (const auto& [reason, count] : run.summary.ignored) {
      ignored += (ignored.empty() ? "" : ", ") + std::to_string(count) + " " + reason;
    }
    result.messages.push_back("input events ignored (not used by this method): " + ignored);
  }
  for (const auto& [reason, count] : run.summary.rejected) {
    result.messages.push_back(std::to_string(count) + " input events rejected: " + reason);
  }
  if (run.summary.epochs_without_fix > 0) {
    result.messages.push_back(std::to_string(run.summary.epochs_without_fix) +
                              " output epochs without a fix");
  }
  return result;
}

}  // namespace tagnav::report
