#pragma once
/// \file
/// The measurement records of a tagnav dataset (docs/dataset-format.md, format version 1).
/// Plain value types shared by io, sim, estimators and eval. Frames and units follow
/// docs/conventions.md: ENU metres, body frame x forward / y left / z up, yaw from east
/// counter-clockwise in radians, time in seconds on one clock.

#include <Eigen/Core>
#include <optional>
#include <variant>

#include "tagnav/site/tag_id.hpp"

namespace tagnav::io {

/// A tag identifier (site/tag_id.hpp), as printed in tags.csv / rfid.csv.
using TagId = site::TagId;

/// One received RFID packet at one antenna (rfid.csv row).
struct RfidRecord {
  double t = 0.0;     ///< reception time [s]
  int antenna = 0;    ///< 0-based antenna index into DatasetMeta::antennas
  TagId tag_id = 0;   ///< transmitting tag
  double rssi = 0.0;  ///< received signal strength, in DatasetMeta::rssi_unit
};

/// One IMU sample (imu.csv row): specific force incl. gravity and angular rate, body frame.
struct ImuRecord {
  double t = 0.0;                                   ///< [s]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< specific force [m/s^2]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< angular rate [rad/s]
};

/// Wheel (odometer) speed along body x (wheel.csv row).
struct WheelRecord {
  double t = 0.0;      ///< [s]
  double speed = 0.0;  ///< [m/s], >= 0 forward
};

/// Compass heading (compass.csv row), tagnav yaw convention (from east, CCW, rad).
struct CompassRecord {
  double t = 0.0;    ///< [s]
  double yaw = 0.0;  ///< [rad]
};

/// Ground truth (groundtruth.csv row).
struct GroundTruthRecord {
  double t = 0.0;                                      ///< [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< vehicle centre, ENU [m]
  double yaw = 0.0;                                    ///< [rad]
  double speed = 0.0;                                  ///< [m/s]
  int lane = -1;  ///< lane index (docs/conventions.md), -1 = off road/unknown
};

/// One distance from a ranging radio (UWB, RTT, ...) between a vehicle antenna and a tag or
/// anchor (ranges.csv row, format version 2). Anchors are listed in tags.csv like tags.
struct RangeRecord {
  double t = 0.0;        ///< measurement time [s]
  int antenna = 0;       ///< 0-based antenna index into DatasetMeta::antennas
  TagId tag_id = 0;      ///< the tag / anchor ranged to
  double range_m = 0.0;  ///< measured distance antenna phase centre -> tag [m], >= 0
  double sigma_m = 0.0;  ///< 1-sigma of this range [m]; 0 = not stated (sensor default)
};

/// One GNSS fix (gnss.csv row, format version 2), converted to the local ENU frame on read.
/// A GNSS outage (a tunnel) is the absence of rows.
struct GnssRecord {
  double t = 0.0;                                      ///< fix time [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< antenna position, ENU [m]
  double sigma_h_m = 0.0;            ///< 1-sigma horizontal error per axis [m], > 0
  double sigma_v_m = 0.0;            ///< 1-sigma vertical error [m]; 0 = no usable height
  std::optional<double> speed_mps;   ///< ground speed [m/s], if the receiver gives it
  std::optional<double> course_rad;  ///< course over ground, tagnav yaw convention [rad]
};

/// Wheel odometry with a yaw rate (odometry.csv row, format version 2): enough to dead-reckon
/// a platform without an accelerometer (a robot's differential drive, CAN speed + yaw rate).
struct OdometryRecord {
  double t = 0.0;               ///< [s]
  double speed_mps = 0.0;       ///< speed along body x [m/s]
  double yaw_rate_rad_s = 0.0;  ///< rate of turn about body z, CCW positive [rad/s]
};

/// A measurement event as consumed by the estimators, in time order.
using Event = std::variant<RfidRecord, ImuRecord, WheelRecord, CompassRecord, RangeRecord,
                           GnssRecord, OdometryRecord>;

/// Timestamp of any event.
[[nodiscard]] inline double event_time(const Event& event) {
  return std::visit([](const auto& record) { return record.t; }, event);
}

}  // namespace tagnav::io
