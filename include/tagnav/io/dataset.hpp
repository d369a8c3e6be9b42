#pragma once
/// \file
/// A dataset directory held in memory (docs/dataset-format.md, format version 2):
/// dataset.yaml + tags.csv + rfid.csv + imu.csv + wheel.csv + compass.csv + ranges.csv +
/// gnss.csv + odometry.csv + groundtruth.csv.
/// Recorded and simulated drives look the same.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/geo/road.hpp"
#include "tagnav/io/records.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::io {

/// The newest dataset format version this build reads and writes (docs/dataset-format.md:
/// version 2 adds ranges.csv, gnss.csv, odometry.csv and a position-only ground truth).
inline constexpr int kDatasetFormatVersion = 2;
/// The oldest version this build reads: version-1 datasets are read with version 1's rules.
inline constexpr int kMinDatasetFormatVersion = 1;

/// Unit of the RSSI column of rfid.csv.
enum class RssiUnit {
  kDbm,           ///< dBm, valid range [rssi_min, rssi_max] (default -130 .. 0)
  kNormalised255  ///< S's reader: linear 0..255 scale (higher = stronger)
};

/// Geodetic origin of the local ENU frame (WGS-84).
struct GeodeticOrigin {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double height_m = 0.0;  ///< ellipsoidal
};

/// A sensor's nominal rate and noise, as declared in dataset.yaml (informative; estimators
/// take their own noise settings from their config, defaulting to these).
struct SensorInfo {
  bool present = false;
  double rate_hz = 0.0;
  double noise_sigma = 0.0;  ///< 1-sigma white noise in the sensor's unit (0 = not stated)
};

/// Contents of dataset.yaml.
struct DatasetMeta {
  int format_version = kDatasetFormatVersion;
  std::optional<GeodeticOrigin> origin;  ///< required when tags are given geodetic
  RssiUnit rssi_unit = RssiUnit::kDbm;
  double rssi_min = -130.0;  ///< valid RSSI range in rssi_unit (validation)
  double rssi_max = 0.0;
  std::vector<Eigen::Vector3d> antennas;  ///< lever arms in body frame [m], index = antenna id
  Eigen::Vector3d imu_lever_arm = Eigen::Vector3d::Zero();  ///< IMU position, body frame [m]
  SensorInfo imu, wheel, compass, rfid;
  SensorInfo ranges, gnss, odometry;  ///< format version 2 sensors (noise_sigma in m, m, m/s)
  std::optional<geo::RoadSpec> road;  ///< road/tunnel geometry, if known
  std::string provenance;             ///< free text (simulator scenario, seed, recorder ...)
};

/// A whole dataset in memory. Each record vector is sorted by time (validated on read).
struct Dataset {
  DatasetMeta meta;
  site::TagDatabase tags;
  std::vector<RfidRecord> rfid;
  std::vector<ImuRecord> imu;
  std::vector<WheelRecord> wheel;
  std::vector<CompassRecord> compass;
  std::vector<RangeRecord> ranges;             ///< empty when ranges.csv is absent
  std::vector<GnssRecord> gnss;                ///< empty when gnss.csv is absent
  std::vector<OdometryRecord> odometry;        ///< empty when odometry.csv is absent
  std::vector<GroundTruthRecord> groundtruth;  ///< empty when absent
  /// groundtruth.csv had no yaw / speed column (format version 2): those values were derived
  /// from the positions (io/groundtruth.hpp), and write_dataset leaves the column out again.
  bool groundtruth_yaw_derived = false;
  bool groundtruth_speed_derived = false;
};

}  // namespace tagnav::io
