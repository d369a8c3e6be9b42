// Strapdown displacement (T Tab. I line 2, eq. (2)) on analytic motions.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/imu_displacement.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators {
namespace {

constexpr double kGravity = 9.80665;
constexpr double kImuRateHz = 30.0;  // T Tab. IV

Eigen::Vector3d rotate_z(double yaw, const Eigen::Vector3d& v) {
  return {std::cos(yaw) * v.x() - std::sin(yaw) * v.y(),
          std::sin(yaw) * v.x() + std::cos(yaw) * v.y(), v.z()};
}

template <typename Force, typename Rate>
ImuDisplacement integrate(double duration_s, Force force, Rate rate,
                          ImuDisplacementOptions options) {
  ImuDisplacement imu(options);
  const int samples = static_cast<int>(duration_s * kImuRateHz);
  for (int k = 0; k <= samples; ++k) {
    const double t = k / kImuRateHz;
    imu.add(io::ImuRecord{t, force(t), rate(t)});
  }
  return imu;
}

TEST(ImuDisplacement, ConstantAccelerationIsIntegratedExactly) {
  // GIVEN a car accelerating at 1.5 m/s^2 along body x on flat ground from 4 m/s
  static constexpr double kAccel = 1.5;
  static constexpr double kSpeed0 = 4.0;
  ImuDisplacementOptions options;
  options.tilt_from_accelerometer = false;  // an accelerating start would tilt L by a/g
  const ImuDisplacement imu = integrate(
      6.0, [](double) { return Eigen::Vector3d(kAccel, 0, kGravity); },
      [](double) { return Eigen::Vector3d::Zero(); }, options);
  // WHEN the ENU displacement from s to t is asked with the true velocity at t_ref
  const double yaw0 = 2.5;  // L x axis is 2.5 rad from east
  for (const auto& [s, t, t_ref] :
       {std::tuple{1.0, 4.0, 3.0}, {0.2, 5.9, 0.2}, {2.05, 2.95, 5.0}}) {
    const Eigen::Vector3d v_ref = rotate_z(yaw0, {kSpeed0 + kAccel * t_ref, 0, 0});
    const Eigen::Vector3d got = imu.displacement(s, t, v_ref, t_ref, yaw0);
    const double tau = t - s;
    const Eigen::Vector3d expected =
        rotate_z(yaw0, {(kSpeed0 + kAccel * s) * tau + 0.5 * kAccel * tau * tau, 0, 0});
    // THEN it is exact up to round-off (piecewise-linear acceleration is integrated exactly).
    EXPECT_LT((got - expected).norm(), 1e-9) << s << " " << t;
  }
}

TEST(ImuDisplacement, ConstantTurnFollowsTheCircle) {
  // GIVEN a car on a circle: 10 m/s, yaw rate 0.3 rad/s, centripetal specific force V w
  static constexpr double kSpeed = 10.0;
  static constexpr double kYawRate = 0.3;
  ImuDisplacementOptions options;
  options.tilt_from_accelerometer = false;  // the centripetal force would read as roll
  const ImuDisplacement imu = integrate(
      8.0, [](double) { return Eigen::Vector3d(0, kSpeed * kYawRate, kGravity); },
      [](double) { return Eigen::Vector3d(0, 0, kYawRate); }, options);
  const double yaw0 = -2.0;
  auto position = [&](double t) {
    const double yaw = yaw0 + kYawRate * t;
    return Eigen::Vector3d(kSpeed / kYawRate * std::sin(yaw), -kSpeed / kYawRate * std::cos(yaw),
                           0);
  };
  auto velocity = [&](double t) {
    const double yaw = yaw0 + kYawRate * t;
    return Eigen::Vector3d(kSpeed * std::cos(yaw), kSpeed * std::sin(yaw), 0);
  };
  // THEN the level-frame yaw is the integrated rate
  EXPECT_NEAR(math::angle_difference(imu.yaw_level(5.0), kYawRate * 5.0), 0.0, 1e-9);
  EXPECT_NEAR(math::angle_difference(imu.yaw_level(5.01), kYawRate * 5.01), 0.0, 1e-9);
  // AND the displacements over 3 s windows match the circle. Linear interpolation of the
  // rotating acceleration (|a| = 3 m/s^2) errs by a (w dt)^2 / 8 = 3.8e-5 m/s^2, i.e.
  // < 0.5 * 3.8e-5 * 3^2 = 1.7e-4 m after double integration over 3 s: 1 mm bound.
  constexpr double kDiscretisationTol = 1e-3;
  for (const auto& [s, t, t_ref] : {std::tuple{4.0, 7.0, 6.0}, {1.0, 4.0, 4.0}, {5.5, 7.9, 5.5}}) {
    const Eigen::Vector3d got = imu.displacement(s, t, velocity(t_ref), t_ref, yaw0);
    const Eigen::Vector3d expected = position(t) - position(s);
    EXPECT_LT((got - expected).norm(), kDiscretisationTol) << s << " " << t;
    // Without the acceleration term (straight line at v_ref) the error is metres.
    EXPECT_GT((velocity(t_ref) * (t - s) - expected).norm(), 1.0);
  }
}

TEST(ImuDisplacement, SlopeAtConstantSpeedLevelsFromTheAccelerometer) {
  // GIVEN a car climbing a 5 % (0.05 rad) slope at 8 m/s: the specific force is gravity only,
  // seen tilted in the body frame
  static constexpr double kPitch = 0.05;
  static constexpr double kSpeed = 8.0;
  const ImuDisplacement imu = integrate(
      5.0,
      [](double) {
        return Eigen::Vector3d(kGravity * std::sin(kPitch), 0, kGravity * std::cos(kPitch));
      },
      [](double) { return Eigen::Vector3d::Zero(); }, ImuDisplacementOptions{});
  // THEN gravity is removed completely and the climb is the velocity times the time
  EXPECT_LT(imu.acceleration_displacement_level(1.0, 4.0, 2.0).norm(), 1e-9);
  const Eigen::Vector3d v_ref(kSpeed * std::cos(kPitch), 0, kSpeed * std::sin(kPitch));
  const Eigen::Vector3d got = imu.displacement(1.0, 4.0, v_ref, 2.0, 0.0);
  EXPECT_NEAR(got.z(), 3.0 * kSpeed * std::sin(kPitch), 1e-9);
  EXPECT_NEAR(got.x(), 3.0 * kSpeed * std::cos(kPitch), 1e-9);
}

TEST(ImuDisplacement, CoverageStopsAtOutagesAndHistoryEdges) {
  ImuDisplacementOptions options;
  options.tilt_average_s = 0.0;
  ImuDisplacement imu(options);
  EXPECT_TRUE(imu.empty());
  EXPECT_FALSE(imu.covers(0.0, 1.0));
  for (int k = 0; k <= 30; ++k) imu.add(io::ImuRecord{k / 30.0, {0, 0, kGravity}, {0, 0, 0}});
  for (int k = 60; k <= 90; ++k)
    imu.add(io::ImuRecord{k / 30.0, {0, 0, kGravity}, {0, 0, 0}});  // 1 s gap
  imu.add(io::ImuRecord{3.1, {NAN, 0, 0}, {0, 0, 0}});              // non-finite: counted, ignored
  imu.add(io::ImuRecord{0.5, {0, 0, kGravity}, {0, 0, 0}});  // out of order: counted, ignored
  EXPECT_EQ(imu.rejected(), 2u);
  EXPECT_TRUE(imu.covers(0.1, 0.9));
  EXPECT_TRUE(imu.covers(2.1, 3.0));
  EXPECT_TRUE(imu.covers(2.5, 3.0 + 0.1));  // within max_extrapolation_s after the last sample
  EXPECT_FALSE(imu.covers(0.5, 2.5));       // across the outage
  EXPECT_FALSE(imu.covers(1.2, 1.5));       // inside the outage
  EXPECT_FALSE(imu.covers(2.5, 3.5));       // too far after the last sample
  EXPECT_FALSE(imu.covers(-0.1, 0.5));      // before the first sample
  EXPECT_THROW((void)imu.acceleration_displacement_level(0.5, 2.5, 0.5), InternalError);
}

TEST(ImuDisplacement, OptionsAreValidated) {
  ImuDisplacementOptions options;
  options.max_gap_s = 0.0;
  EXPECT_THROW(options.validate(), Error);
  options = {};
  options.history_s = -1.0;
  EXPECT_THROW(ImuDisplacement{options}, Error);
}

}  // namespace
}  // namespace tagnav::estimators
