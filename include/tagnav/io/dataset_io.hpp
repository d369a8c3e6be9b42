#pragma once
/// \file
/// Reading, writing and validating dataset directories (docs/dataset-format.md, v1).

#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"

namespace tagnav::io {

/// Result of validating a dataset directory: every problem found, not just the first.
struct ValidationReport {
  std::vector<Issue> errors;    ///< the dataset cannot be used as is
  std::vector<Issue> warnings;  ///< usable, but suspicious (e.g. a sensor file absent)
  [[nodiscard]] bool ok() const noexcept { return errors.empty(); }
};

/// Reads a dataset directory. Collects every problem; throws tagnav::Error carrying all of
/// them when there is any error. Tags given geodetic are converted to ENU via the origin.
[[nodiscard]] Dataset read_dataset(const std::string& directory);

/// Reads and validates without throwing on data errors; `dataset` receives what could be read.
[[nodiscard]] ValidationReport validate_dataset(const std::string& directory, Dataset* dataset = nullptr);

/// Writes a dataset directory (created if missing; existing files overwritten). Output is
/// deterministic: the same Dataset always gives byte-identical files. Absent sensors
/// (empty vectors with SensorInfo::present == false) are not written.
void write_dataset(const Dataset& dataset, const std::string& directory);

}  // namespace tagnav::io
