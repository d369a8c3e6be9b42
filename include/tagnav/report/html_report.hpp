#pragma once
/// \file
/// Self-contained HTML report (SPEC §5.3): map of road, lanes and tags with the ground truth
/// and every method's trajectory (zoomable), error over time, error CDF, lane timeline, lane
/// probability timeline, consistency (NEES of the reported covariance over time), received
/// signals over time, and a summary table. plotly.js is inlined, so the file opens
/// offline. The report never breaks on odd input: methods without a fix, missing ground truth
/// or estimates that do not belong to the dataset are shown as messages in the page.

#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/estimators/estimator.hpp"
#include "tagnav/io/dataset.hpp"

namespace tagnav::report {

/// One method's results as the report shows them.
struct MethodResult {
  std::string name;
  std::vector<estimators::Estimate> estimates;
  std::vector<double> error_time_s;  ///< epochs with ground truth
  std::vector<double> error_m;       ///< horizontal error at those epochs [m]
  /// NEES of the reported horizontal covariance at those epochs [-]; NaN where the estimate
  /// has no (positive-definite) covariance (eval::EpochError::nees).
  std::vector<double> nees;
  /// Summary-table cells in display order (label, value); NaN shows as "–".
  std::vector<std::pair<std::string, double>> summary;
  std::vector<std::string> messages;  ///< shown beside the method (e.g. "no fix at all")
};

struct ReportInput {
  std::string title = "tagnav report";
  std::string subtitle;                  ///< e.g. dataset path, scenario, seed
  const io::Dataset* dataset = nullptr;  ///< required: road, tags, ground truth, RFID
  std::vector<MethodResult> methods;
  std::vector<std::string> messages;  ///< report-level notes and warnings
  /// The posterior Cramér–Rao bound of the drive (docs/bound.md), drawn beside the error
  /// curves (filtering and smoothing σ); null = none. Must outlive the call.
  const bound::BoundResult* bound = nullptr;
  std::string bound_source;  ///< shown in the legend (e.g. "computed, dataset defaults")
};

/// Writes the whole HTML document. Throws tagnav::InternalError if dataset is null.
void write_html_report(const ReportInput& input, std::ostream& out);

/// Convenience: writes to a file; throws tagnav::Error when the file cannot be written.
void write_html_report_file(const ReportInput& input, const std::string& path);

}  // namespace tagnav::report
