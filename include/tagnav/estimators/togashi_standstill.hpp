#pragma once
/// \file
/// Zero-velocity detection for the `togashi` estimator (issue 15 item 3): T's method has no
/// notion of a stopped car — eq. (2) moves the receptions with the track's velocity, which a
/// 20 s stop leaves at up to 1.5 m/s. A wheel that reads 0 says the car stands; without a
/// wheel, a still IMU (|f| ≈ g, no spread beyond the accelerometer noise, small gyro) over a
/// window says the speed is constant, and a stop is entered only if the velocity in use is
/// small as well (a still IMU is also a steady cruise). A stop ends as soon as the wheel turns
/// or the specific force leaves the one measured while stopped (a car cannot leave a standstill
/// without accelerating). docs/methods/togashi.md, "Standstill".

#include <cstddef>
#include <cstdint>
#include <deque>

#include "tagnav/io/records.hpp"

namespace tagnav::estimators::togashi {

/// Options of the zero-velocity detector (YAML map `standstill:` of the togashi options).
struct StandstillOptions {
  bool enabled = true;  ///< hold the position while stopped
  /// Window over which the wheel or the IMU must be still [s], > 0.
  double window_s = 1.0;
  /// Accelerometer white noise, 1 sigma [m/s^2], >= 0; 0 = the dataset's
  /// `sensors.imu.noise_sigma`, or 0.1 (S §6) when the dataset does not state it.
  double accel_sigma_mps2 = 0.0;
  /// Allowed constant offset of |f| from g [m/s^2], >= 0: the accelerometer's bias along the
  /// vertical. 0.06 is 3 sigma of the simulators' PROVISIONAL 0.02 m/s^2 per-axis bias; the
  /// 2-3 m/s^2 decelerations that end a stop still shift |f| by a^2/(2g) = 0.2-0.5 m/s^2.
  double accel_bias_mps2 = 0.06;
  /// Largest mean angular rate of a still IMU [rad/s], > 0 (0.57 deg/s: 10x the window mean
  /// of the 0.2 deg/s noise and 0.05 deg/s bias of T's and S's IMUs, 17x below a 40 m curve
  /// at 25 km/h).
  double gyro_limit_rad_s = 0.01;
  /// A still IMU starts a stop only when the velocity in use is below this [m/s], > 0: T's
  /// drives run at 25-30 km/h (7-8 m/s), the track's speed error at rest was measured up to
  /// 1.5 m/s (docs/reliability.md §5).
  double max_speed_mps = 2.5;
  /// Largest wheel reading of a standing car [m/s], >= 0 (an odometer without pulses reads
  /// exactly 0).
  double wheel_limit_mps = 0.01;
  /// Receptions used while stopped: those since the stop began, up to this age [s], > 0
  /// (3 s = the tags' transmit interval, T Tab. IV: every tag in range once, nothing to move).
  double reception_window_s = 3.0;
  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
};

/// Streaming zero-velocity detector. Feed every IMU and wheel sample in time order, then ask
/// update() once per epoch.
class StandstillDetector {
 public:
  /// `accel_sigma_mps2` > 0: the accelerometer noise in use; `gravity_mps2` the magnitude of g.
  StandstillDetector(StandstillOptions options, double accel_sigma_mps2, double gravity_mps2);

  void add(const io::ImuRecord& sample);
  void add(const io::WheelRecord& sample);

  /// What the sensors say about (t - window_s, t].
  enum class Evidence {
    kUnknown,  ///< too few samples (no wheel, IMU missing or sparse)
    kStill,    ///< wheel at 0, or the IMU still (and, while stopped, unchanged)
    kMoving,
  };
  [[nodiscard]] Evidence evidence(double t) const;

  /// The stop state at epoch t: enters when the evidence is still and (wheel evidence, or
  /// `speed_known` with `speed_mps` below max_speed_mps); leaves on any other evidence.
  /// Returns stopped().
  bool update(double t, bool speed_known, double speed_mps);

  [[nodiscard]] bool stopped() const noexcept { return stopped_; }
  /// Start of the current stop [s] (valid when stopped()): the still window that began it,
  /// extended back over the still windows before it up to reception_window_s.
  [[nodiscard]] double since() const noexcept { return since_; }
  [[nodiscard]] const StandstillOptions& options() const noexcept { return options_; }

 private:
  struct ImuStats {
    std::size_t count = 0;
    Eigen::Vector3d mean_accel = Eigen::Vector3d::Zero();
    Eigen::Vector3d mean_gyro = Eigen::Vector3d::Zero();
    double accel_scatter = 0.0;  ///< sum |f_k - mean f|^2 [m^2/s^4]
  };
  // A wheel sample with the number of moving ones (|speed| > wheel_limit_mps) added before
  // it: the moving samples of any index range are then a difference, not a scan.
  struct WheelSample {
    double t = 0.0;
    std::uint64_t moving_before = 0;
  };
  [[nodiscard]] ImuStats imu_stats(double t) const;
  [[nodiscard]] Evidence imu_evidence(const ImuStats& stats) const;
  void prune(double t);

  StandstillOptions options_;
  double accel_sigma_ = 0.1;
  double gravity_ = 9.80665;
  std::deque<io::ImuRecord> imu_;
  std::deque<WheelSample> wheel_;
  std::uint64_t wheel_moving_ = 0;  ///< moving wheel samples added so far
  bool stopped_ = false;
  double since_ = 0.0;
  bool wheel_stop_ = false;  ///< the current stop was entered on wheel evidence
  // Mean specific force over the current stop (the reference a start must leave).
  Eigen::Vector3d reference_sum_ = Eigen::Vector3d::Zero();
  std::size_t reference_count_ = 0;
  double reference_t_ = 0.0;  ///< samples up to this time are in the reference
};

}  // namespace tagnav::estimators::togashi
