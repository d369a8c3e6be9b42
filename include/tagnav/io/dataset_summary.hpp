#pragma once
/// \file
/// A one-screen description of a dataset (what `tagnav validate` prints).

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "tagnav/io/dataset.hpp"

namespace tagnav::io {

/// Name of an RSSI unit as written in dataset.yaml: "dbm" or "normalised-255".
[[nodiscard]] std::string_view to_string(RssiUnit unit) noexcept;

/// Counts and timing of one sensor file.
struct SensorSummary {
  std::string name;      ///< "imu", "wheel", "compass", "rfid", "ranges", "gnss", "odometry",
                         ///< "groundtruth"
  bool present = false;  ///< file present (SensorInfo::present) or records given
  std::size_t records = 0;
  double t_first = 0.0;           ///< [s], 0 when no records
  double t_last = 0.0;            ///< [s]
  double measured_rate_hz = 0.0;  ///< (records - 1) / (t_last - t_first); 0 when undefined
  double declared_rate_hz = 0.0;  ///< from dataset.yaml, 0 = not stated
  /// What a reader should know beyond the counts, e.g. "yaw, speed derived from positions"
  /// for a position-only ground truth; empty when nothing.
  std::string note;
};

/// Summary of a whole dataset.
struct DatasetSummary {
  double t_start = 0.0;     ///< earliest record over all sensors [s]
  double t_end = 0.0;       ///< latest record [s]
  double duration_s = 0.0;  ///< t_end - t_start
  /// imu, wheel, compass, rfid, then ranges, gnss, odometry only when present (format
  /// version 2; a version-1 dataset's summary is as before), then groundtruth.
  std::vector<SensorSummary> sensors;
  std::size_t tags = 0;
  std::size_t antennas = 0;
  std::size_t rfid_antennas_heard = 0;  ///< distinct antenna indices in rfid.csv
  std::size_t rfid_tags_heard = 0;      ///< distinct tag ids in rfid.csv
  RssiUnit rssi_unit = RssiUnit::kDbm;
  double rssi_min = 0.0, rssi_max = 0.0;  ///< declared range
  bool has_origin = false;
  bool has_road = false;
  std::size_t lanes = 0;  ///< from the road, 0 when no road
};

/// Computes the summary (one pass over the records).
[[nodiscard]] DatasetSummary summarise(const Dataset& dataset);

}  // namespace tagnav::io
