#pragma once
/// \file
/// Turning a run and its metrics into what reports and summary tables show.

#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/report/html_report.hpp"

namespace tagnav::report {

/// Summary cells (RMS, mean, median, max, p95, lateral RMS, lane rate, availability, output
/// rate, run time, real-time multiple) and messages for anything a reader must know: no fix
/// at all, estimates outside the ground truth's time span, rejected input by reason, and one
/// line listing the input the method ignored by design or configuration (not an error).
/// `drive_duration_s` is the span of the input (for the real-time multiple), > 0.
[[nodiscard]] MethodResult make_method_result(const estimators::RunResult& run,
                                              const eval::Metrics& metrics,
                                              double drive_duration_s);

}  // namespace tagnav::report
