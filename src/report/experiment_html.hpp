#pragma once
// Internal to tagnav_report: report.html of `tagnav reproduce` (write_experiment_outputs).

#include <iosfwd>

#include "tagnav/report/figure.hpp"

namespace tagnav::report::detail {

/// One self-contained page (plotly.js inlined, as the run report): summary, messages, every
/// table as an HTML table and every figure as an interactive chart with its caption. The
/// report must have been validated.
void write_experiment_html(const ExperimentReport& report, std::ostream& out);

}  // namespace tagnav::report::detail
