#pragma once
/// \file
/// Reading, writing and validating dataset directories (docs/dataset-format.md, versions 1
/// and 2).

#include <cstddef>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"

namespace tagnav::io {

/// Issues kept per file and severity in a ValidationReport; further ones are counted in one
/// "... N more" issue so that a broken 100 MB file gives a readable report.
inline constexpr std::size_t kMaxIssuesPerFile = 50;

/// Plausibility limits applied by the reader (docs/dataset-format.md, "Validation"). A value
/// beyond them is almost surely a unit or column mix-up, so it is an error, not a warning.
namespace limits {
inline constexpr double kMaxAbsTime_s = 1e10;       ///< beyond year 2286 as Unix time
inline constexpr double kMaxAbsSpeed_mps = 100.0;   ///< 360 km/h: no road vehicle
inline constexpr double kMaxAbsAccel_mps2 = 160.0;  ///< 16 g, the largest common MEMS range
inline constexpr double kMaxAbsGyro_radps = 35.0;   ///< ~2000 deg/s, the largest MEMS range
inline constexpr double kMaxAbsYaw_rad = 6.2832;    ///< > 2 pi: degrees written as radians
inline constexpr double kMaxAbsCoordinate_m =
    1e6;  ///< 1000 km: beyond, a local ENU frame is meaningless
inline constexpr double kMaxAbsLeverArm_m = 50.0;  ///< antenna / IMU offset from the vehicle centre
inline constexpr double kMaxRate_hz = 1e5;         ///< declared sensor rate
inline constexpr double kMaxTxInterval_s = 3600.0;  ///< tag transmit interval
inline constexpr double kMaxLaneWidth_m = 20.0;
}  // namespace limits

/// Result of validating a dataset directory: every problem found, not just the first.
struct ValidationReport {
  std::vector<Issue> errors;    ///< the dataset cannot be used as is
  std::vector<Issue> warnings;  ///< usable, but suspicious (e.g. a sensor file absent)
  [[nodiscard]] bool ok() const noexcept { return errors.empty(); }
};

/// Reads a dataset directory. Collects every problem; throws tagnav::Error carrying all of
/// them (errors only, capped per file) when there is any error. Tags given geodetic are
/// converted to ENU via the origin. Missing optional files leave their vectors empty.
[[nodiscard]] Dataset read_dataset(const std::string& directory);

/// Reads only dataset.yaml and tags.csv (validated as read_dataset does); the sensor and
/// ground-truth vectors stay empty. For live input (`tagnav locate --follow`), whose events
/// come from elsewhere. Throws tagnav::Error as read_dataset.
[[nodiscard]] Dataset read_dataset_site(const std::string& directory);

/// Reads what a positioning method takes: dataset.yaml, tags.csv and the sensor files,
/// validated as read_dataset does; groundtruth.csv is not read (no method uses it: it is for
/// `evaluate`), so `groundtruth` stays empty. For `tagnav locate`. Throws as read_dataset.
[[nodiscard]] Dataset read_dataset_inputs(const std::string& directory);

/// Reads and validates without throwing on data errors; `dataset` receives what could be read
/// (rows with an error are left out). Checks: dataset.yaml keys, types and ranges; CSV
/// headers, field counts, numbers (NaN/Inf rejected), time order (strictly increasing,
/// rfid.csv and ranges.csv non-decreasing), limits::* and plausibility::*, unknown /
/// duplicate tag ids, antenna indices, RSSI within the declared range, lane indices against
/// the road, GNSS position columns and heights. A version-1 dataset is read with version 1's
/// rules (its ranges/gnss/odometry files are not read, with a warning); a position-only
/// ground truth (version 2) gets yaw and speed derived from the positions, with a warning.
[[nodiscard]] ValidationReport validate_dataset(const std::string& directory,
                                                Dataset* dataset = nullptr);

/// Writes a dataset directory (created if missing; existing files overwritten). Output is
/// deterministic: the same Dataset always gives byte-identical files (doubles in the
/// shortest text that reads back exactly, std::to_chars). Absent sensors (empty vectors with
/// SensorInfo::present == false) are not written; groundtruth.csv only when non-empty. The
/// format version written is the lowest that holds the data: 1 unless there are ranges, GNSS
/// fixes, odometry (or their SensorInfo::present) or derived ground-truth columns.
/// Tags are written in ENU (x, y, z). Throws tagnav::Error naming file, line and field when a
/// value is not finite (it could not be read back) or a file cannot be written.
void write_dataset(const Dataset& dataset, const std::string& directory);

}  // namespace tagnav::io
