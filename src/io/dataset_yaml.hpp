#pragma once
// Internal to tagnav_io: dataset.yaml <-> DatasetMeta (docs/dataset-format.md).

#include <string>
#include <string_view>

#include "issue_log.hpp"
#include "tagnav/io/dataset.hpp"

namespace tagnav::io::detail {

/// What dataset.yaml said besides DatasetMeta: which sensors it declares (to warn when a
/// declared sensor has no file).
struct DeclaredSensors {
  bool imu = false, wheel = false, compass = false, rfid = false;
  bool ranges = false, gnss = false, odometry = false;  ///< format version 2
};

/// Parses dataset.yaml text into `meta`, logging every problem with its line.
void read_meta(std::string_view text, const std::string& file, IssueLog& log, DatasetMeta& meta,
               DeclaredSensors& declared);

/// Deterministic dataset.yaml text for `meta`, declaring `format_version` (the writer picks
/// the lowest version that holds the dataset); throws tagnav::Error on a non-finite value.
[[nodiscard]] std::string write_meta(const DatasetMeta& meta, int format_version,
                                     const std::string& file);

}  // namespace tagnav::io::detail
