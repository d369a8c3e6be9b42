#pragma once
/// \file
/// Vehicle displacement over short intervals from a gyro/accelerometer IMU (T Tab. I line 2,
/// eq. (2), eq. (7)): strapdown attitude from the gyro, gravity removed, double integration.
///
/// The IMU alone fixes neither the absolute heading nor the velocity at the start of an
/// interval, so the integrator works in a *level frame* L (z up, x = the body heading at the
/// first sample) and keeps only the acceleration integrals
///   V_a(t) = int_0^t a_L dt,  P_a(t) = int_0^t V_a dt,  a_L = R_body_to_L f + g_L.
/// A caller that knows the ENU velocity v_ref at some time t_ref and the yaw offset psi0
/// (ENU yaw = psi0 + yaw in L) gets the ENU displacement from s to t as
///   v(s, t) = v_ref (t - s) + Rz(psi0) [P_a(t) - P_a(s) - V_a(t_ref) (t - s)],
/// exact for piecewise-linear acceleration between samples. The Togashi estimator takes v_ref
/// and psi0 from its own track of fixes (docs/methods/togashi.md, "Displacement").

#include <Eigen/Core>
#include <cstddef>
#include <deque>

#include "tagnav/io/records.hpp"

namespace tagnav::estimators {

/// Options of the strapdown integrator.
struct ImuDisplacementOptions {
  double gravity_mps2 = 9.80665;  ///< magnitude of gravity removed from the specific force [m/s^2]
  /// true: roll and pitch of L from the accelerometer over the first `tilt_average_s`
  /// (right on slopes at constant speed, wrong by a/g rad if the car accelerates then);
  /// false: the body starts level.
  bool tilt_from_accelerometer = true;
  double tilt_average_s = 0.3;  ///< averaging time for the initial tilt [s], >= 0
  double history_s = 30.0;  ///< samples older than this (before the newest) are dropped [s], > 0
  double max_gap_s = 0.5;   ///< a larger gap between IMU samples is an outage [s], > 0
  double max_extrapolation_s = 0.2;  ///< queries up to this long after the last sample [s], >= 0
  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
};

/// Streaming strapdown integrator with a bounded history for displacement queries.
class ImuDisplacement {
 public:
  explicit ImuDisplacement(ImuDisplacementOptions options = {});

  /// Adds one IMU sample; samples must come in non-decreasing time (an older one is ignored
  /// and counted in rejected()). Non-finite samples are ignored and counted too.
  void add(const io::ImuRecord& sample);

  [[nodiscard]] bool empty() const noexcept { return samples_.empty(); }
  [[nodiscard]] std::size_t rejected() const noexcept { return rejected_; }

  /// True when both times lie within the kept history (the later up to max_extrapolation_s
  /// after the last sample) and no outage lies between them.
  [[nodiscard]] bool covers(double s, double t) const;

  /// The acceleration integrals in L at time t: V_a(t) [m/s] and P_a(t) [m]. Requires
  /// covers(t, t) (checked).
  struct LevelIntegrals {
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
  };
  [[nodiscard]] LevelIntegrals level_integrals(double t) const;

  /// Acceleration-only displacement in L: P_a(t) - P_a(s) - V_a(t_ref) (t - s) [m]. Requires
  /// covers(min(s, t, t_ref), max(...)) (checked).
  [[nodiscard]] Eigen::Vector3d acceleration_displacement_level(double s, double t,
                                                                double t_ref) const;
  /// V_a(t) - V_a(s): velocity change in L [m/s].
  [[nodiscard]] Eigen::Vector3d velocity_change_level(double s, double t) const;
  /// Heading of body x in L at time t [rad] (wrapped).
  [[nodiscard]] double yaw_level(double t) const;

  /// ENU displacement from s to t given the ENU velocity `v_ref_enu` at `t_ref` and the yaw
  /// offset `yaw_offset` = ENU yaw - L yaw [rad] (formula in the file comment).
  [[nodiscard]] Eigen::Vector3d displacement(double s, double t, const Eigen::Vector3d& v_ref_enu,
                                             double t_ref, double yaw_offset) const;
  /// The same displacement from integrals already evaluated at s, t and t_ref (identical
  /// arithmetic): a caller querying many s against one t and t_ref evaluates those once.
  [[nodiscard]] static Eigen::Vector3d displacement_from(const LevelIntegrals& at_s,
                                                         const LevelIntegrals& at_t,
                                                         const LevelIntegrals& at_ref, double s,
                                                         double t, const Eigen::Vector3d& v_ref_enu,
                                                         double yaw_offset);

 private:
  struct State {
    double t = 0.0;
    Eigen::Matrix3d R_body_to_level = Eigen::Matrix3d::Identity();
    Eigen::Vector3d accel_level = Eigen::Vector3d::Zero();  ///< a_L at t [m/s^2]
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();     ///< V_a(t)
    Eigen::Vector3d position = Eigen::Vector3d::Zero();     ///< P_a(t)
    Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
    std::size_t outages = 0;  ///< outages before and including the interval ending here
  };
  using Point = LevelIntegrals;
  [[nodiscard]] Point integrals_at(double t) const;
  [[nodiscard]] std::size_t interval_index(double t) const;  ///< last sample with time <= t
  void start(const io::ImuRecord& sample);

  ImuDisplacementOptions options_;
  std::deque<State> samples_;
  std::deque<io::ImuRecord> tilt_buffer_;  ///< first samples, until the tilt is fixed
  bool started_ = false;
  std::size_t rejected_ = 0;
};

}  // namespace tagnav::estimators
