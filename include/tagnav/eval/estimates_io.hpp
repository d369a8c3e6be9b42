#pragma once
/// \file
/// estimates.csv (docs/dataset-format.md, SPEC §2.3): one row per estimate with the columns
///   t,x,y,z,vx,vy,yaw,cov_xx,cov_xy,cov_yy,lane,lane_prob,signals_used
/// Absent values (no velocity, yaw, covariance or lane) are empty fields. Numbers are written
/// in the shortest form that reads back to the same double, so a write/read round trip is
/// exact and the output is deterministic.

#include <iosfwd>
#include <span>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"

namespace tagnav::eval {

/// The header row, without newline.
[[nodiscard]] const std::string& estimates_csv_header();

/// Appends one row per estimate (each ending in '\n', no header) to `text`: the rows of
/// write_estimates_csv, for a caller that formats parts of a run or one row at a time.
void append_estimates_csv_rows(std::string& text, std::span<const estimators::Estimate> estimates);
/// Writes the header and one row per estimate.
void write_estimates_csv(std::ostream& out, const std::vector<estimators::Estimate>& estimates);
/// Same, to a file; throws tagnav::Error naming the file when it cannot be written.
void write_estimates_file(const std::string& path,
                          const std::vector<estimators::Estimate>& estimates);

/// Reads estimates.csv. Lines starting with '#' and blank lines are skipped. The header must
/// name t, x and y; the other standard columns are optional and columns this reader does not
/// know (method-specific ones) are ignored. Rows must be in non-decreasing time. Throws
/// tagnav::Error with `source_name`, the line and the column on any malformed field (bad
/// number, NaN/Inf, missing field, half-given velocity/covariance, lane_prob outside [0, 1]).
[[nodiscard]] std::vector<estimators::Estimate> read_estimates_csv(std::istream& in,
                                                                   const std::string& source_name);
/// Same, from a file; throws tagnav::Error when it cannot be opened.
[[nodiscard]] std::vector<estimators::Estimate> read_estimates_file(const std::string& path);

}  // namespace tagnav::eval
