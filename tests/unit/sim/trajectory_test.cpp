// Ground truth of the simulator: closed-form checks on straight and circular roads, the
// derivatives against finite differences, and the decisive one: noise-free IMU samples
// integrated along the drive reproduce the trajectory (specific force and gyro generation).
#include "tagnav/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/sim/centreline.hpp"
#include "tagnav/sim/sensors.hpp"

namespace tagnav::sim {
namespace {

constexpr double kClosedFormTol = 1e-9;  // closed-form vs closed-form, double round-off

CentrelineSpec straight_spec(double length_m, double heading_rad = 0.0) {
  CentrelineSpec spec;
  spec.start_heading_rad = heading_rad;
  spec.segments = {{length_m, 0.0, 0.0}};
  return spec;
}

TEST(Trajectory, StraightRoadAtConstantSpeed) {
  // GIVEN a straight road heading 30 degrees and a constant 10 m/s drive in its centre
  const double heading = math::deg_to_rad(30.0);
  const Centreline centreline(straight_spec(200.0, heading));
  MotionSpec motion;
  motion.initial_speed_mps = 10.0;
  motion.start_station_m = 5.0;
  const Trajectory trajectory(centreline, motion);
  // THEN it ends at the road end and every state is the closed form
  EXPECT_NEAR(trajectory.duration_s(), 19.5, 1e-9);
  const TruthState s = trajectory.at(3.0);
  EXPECT_NEAR(s.position_enu.x(), 35.0 * std::cos(heading), 1e-6);
  EXPECT_NEAR(s.position_enu.y(), 35.0 * std::sin(heading), 1e-6);
  EXPECT_NEAR(s.yaw_rad, heading, kClosedFormTol);
  EXPECT_NEAR(s.speed_mps, 10.0, kClosedFormTol);
  EXPECT_NEAR(s.acceleration_enu.norm(), 0.0, kClosedFormTol);
  const Eigen::Vector3d f = s.specific_force_body();
  EXPECT_NEAR(f.x(), 0.0, kClosedFormTol);
  EXPECT_NEAR(f.y(), 0.0, kClosedFormTol);
  EXPECT_NEAR(f.z(), kGravity, kClosedFormTol);
  EXPECT_NEAR(s.angular_rate_body().norm(), 0.0, kClosedFormTol);
}

TEST(Trajectory, ArcGivesCentripetalForceAndYawRate) {
  // GIVEN a left arc of radius 50 m driven at 12 m/s, 1.5 m left of the centreline
  const double radius = 50.0, v = 12.0, offset = 1.5;
  CentrelineSpec spec;
  spec.segments = {{radius * std::numbers::pi, 1.0 / radius, 1.0 / radius}};
  const Centreline centreline(spec);
  MotionSpec motion;
  motion.initial_speed_mps = v;
  motion.start_offset_m = offset;
  const Trajectory trajectory(centreline, motion);
  const TruthState s = trajectory.at(2.0);
  // THEN the path radius is R - offset, lateral specific force v^2/r to the left, yaw rate v/r
  const double r = radius - offset;
  EXPECT_NEAR(s.speed_mps, v, 1e-9);
  EXPECT_NEAR(s.yaw_rate_radps, v / r, 1e-9);
  const Eigen::Vector3d f = s.specific_force_body();
  EXPECT_NEAR(f.x(), 0.0, 1e-9);
  EXPECT_NEAR(f.y(), v * v / r, 1e-9);
  EXPECT_NEAR(f.z(), kGravity, 1e-9);
  // and the vehicle lies on the circle of radius r about (0, R)
  EXPECT_NEAR((s.position_enu.head<2>() - Eigen::Vector2d(0.0, radius)).norm(), r, 1e-7);
}

TEST(Trajectory, GradientTiltsGravityIntoTheAccelerometer) {
  // GIVEN a straight 5 % climb at constant speed
  CentrelineSpec spec = straight_spec(100.0);
  spec.gradient = {{0.0, 0.05}};
  const Centreline centreline(spec);
  MotionSpec motion;
  motion.initial_speed_mps = 8.0;
  const Trajectory trajectory(centreline, motion);
  const TruthState s = trajectory.at(4.0);
  const double pitch = std::atan(0.05);
  // THEN the pitch is atan(g) and gravity projects as (g sin, 0, g cos) in body axes
  EXPECT_NEAR(s.pitch_rad, pitch, 1e-12);
  const Eigen::Vector3d f = s.specific_force_body();
  EXPECT_NEAR(f.x(), kGravity * std::sin(pitch), 1e-9);
  EXPECT_NEAR(f.z(), kGravity * std::cos(pitch), 1e-9);
  EXPECT_NEAR(s.position_enu.z(), 0.05 * s.position_enu.x(), 1e-9);
}

// A demanding drive: clothoids, arcs both ways, a vertical curve, speed changes, two lane
// changes (one in a curve).
struct Demanding {
  Centreline centreline;
  Trajectory trajectory;
  static CentrelineSpec spec() {
    CentrelineSpec s;
    s.start_heading_rad = 0.3;
    s.segments = {
        {40.0, 0.0, 0.0},         {20.0, 0.0, 1.0 / 60.0},  {50.0, 1.0 / 60.0, 1.0 / 60.0},
        {20.0, 1.0 / 60.0, 0.0},  {30.0, 0.0, -1.0 / 40.0}, {40.0, -1.0 / 40.0, -1.0 / 40.0},
        {30.0, -1.0 / 40.0, 0.0}, {60.0, 0.0, 0.0}};
    s.gradient = {{30.0, 0.0}, {90.0, 0.04}, {180.0, 0.04}, {240.0, -0.02}};
    return s;
  }
  static MotionSpec motion() {
    MotionSpec m;
    m.start_station_m = 2.0;
    m.start_offset_m = -1.75;
    m.initial_speed_mps = 8.0;
    m.phases = {{SpeedPhaseKind::kAccelerate, 6.0, 14.0},
                {SpeedPhaseKind::kConstant, 5.0, 0.0},
                {SpeedPhaseKind::kDecelerate, 5.0, 9.0}};
    m.lane_changes = {{50.0, 30.0, 1.75}, {150.0, 25.0, -1.75}};
    return m;
  }
  Demanding() : centreline(spec()), trajectory(centreline, motion()) {}
};

TEST(Trajectory, DerivativesMatchFiniteDifferences) {
  const Demanding d;
  constexpr double h =
      1e-4;  // central differences: truncation h^2 |x'''| ~ 1e-8, round-off 1e-12/h
  constexpr double kTol = 1e-5;
  for (double t = 0.5; t < d.trajectory.duration_s() - 0.5; t += 0.37) {
    const TruthState s = d.trajectory.at(t);
    const TruthState a = d.trajectory.at(t - h);
    const TruthState b = d.trajectory.at(t + h);
    const Eigen::Vector3d v_fd = (b.position_enu - a.position_enu) / (2 * h);
    const Eigen::Vector3d a_fd = (b.velocity_enu - a.velocity_enu) / (2 * h);
    EXPECT_LT((v_fd - s.velocity_enu).norm(), kTol) << "t=" << t;
    EXPECT_LT((a_fd - s.acceleration_enu).norm(), kTol * 10) << "t=" << t;
    EXPECT_NEAR(math::angle_difference(b.yaw_rad, a.yaw_rad) / (2 * h), s.yaw_rate_radps, kTol)
        << "t=" << t;
    EXPECT_NEAR((b.pitch_rad - a.pitch_rad) / (2 * h), s.pitch_rate_radps, kTol) << "t=" << t;
    EXPECT_NEAR(s.velocity_enu.norm(), s.speed_mps, 1e-9);
    EXPECT_NEAR((b.travelled_m - a.travelled_m) / (2 * h), s.speed_mps, kTol);
  }
}

// Largest change of yaw rate and of acceleration between samples dt apart.
void max_steps(const Trajectory& trajectory, double dt, double* yaw_rate_step, double* accel_step) {
  *yaw_rate_step = *accel_step = 0.0;
  TruthState previous = trajectory.at(0.0);
  const auto n = static_cast<int>(trajectory.duration_s() / dt);
  for (int k = 1; k <= n; ++k) {
    const TruthState s = trajectory.at(k * dt);
    *yaw_rate_step = std::max(*yaw_rate_step, std::abs(s.yaw_rate_radps - previous.yaw_rate_radps));
    *accel_step = std::max(*accel_step, (s.acceleration_enu - previous.acceleration_enu).norm());
    previous = s;
  }
}

TEST(Trajectory, LaneChangesAreSmoothAndReachTheTargetLane) {
  const Demanding d;
  // Continuity of curvature and acceleration: for a continuous, piecewise-differentiable
  // signal the largest sample-to-sample change halves when the step halves; a jump (e.g. a
  // curvature step at a lane change) would not shrink at all.
  double yaw_10, accel_10, yaw_5, accel_5;
  max_steps(d.trajectory, 0.010, &yaw_10, &accel_10);
  max_steps(d.trajectory, 0.005, &yaw_5, &accel_5);
  EXPECT_GT(yaw_10 / yaw_5, 1.8);
  EXPECT_GT(accel_10 / accel_5, 1.8);
  double l, dl, ddl;
  d.trajectory.offset_at(d.centreline.distance_at_station(49.0), &l, &dl, &ddl);
  EXPECT_DOUBLE_EQ(l, -1.75);
  d.trajectory.offset_at(d.centreline.distance_at_station(81.0), &l, &dl, &ddl);
  EXPECT_DOUBLE_EQ(l, 1.75);
  EXPECT_DOUBLE_EQ(dl, 0.0);
  // Half way (in plan distance) through the quintic step: mid offset, steepest slope.
  const double u_mid =
      0.5 * (d.centreline.distance_at_station(50.0) + d.centreline.distance_at_station(80.0));
  d.trajectory.offset_at(u_mid, &l, &dl, &ddl);
  EXPECT_NEAR(l, 0.0, 1e-9);
  EXPECT_NEAR(ddl, 0.0, 1e-9);
}

// Strapdown integration of noise-free IMU samples at `rate_hz` from the true initial state
// (zero roll, as the simulator): yaw' = wz / cos(pitch), pitch' = -wy, a_enu = R f - g;
// trapezoid rule throughout. Returns the largest position error along the drive.
double strapdown_error(const Trajectory& trajectory, double rate_hz, double* end_velocity_error) {
  ImuOptions options;  // defaults: no noise, no bias
  options.rate_hz = rate_hz;
  const auto imu = simulate_imu(trajectory, options, 7);
  const TruthState s0 = trajectory.at(0.0);
  double yaw = s0.yaw_rad, pitch = s0.pitch_rad;
  Eigen::Vector3d v = s0.velocity_enu, p = s0.position_enu;
  auto accel_enu = [](const io::ImuRecord& r, double yaw_rad, double pitch_rad) {
    TruthState attitude;
    attitude.yaw_rad = yaw_rad;
    attitude.pitch_rad = pitch_rad;
    return Eigen::Vector3d(attitude.rotation_body_to_enu() * r.accel -
                           Eigen::Vector3d(0.0, 0.0, kGravity));
  };
  double max_error = 0.0;
  for (std::size_t k = 1; k < imu.size(); ++k) {
    const double dt = imu[k].t - imu[k - 1].t;
    const Eigen::Vector3d a0 = accel_enu(imu[k - 1], yaw, pitch);
    const double pitch_new = pitch - 0.5 * dt * (imu[k - 1].gyro.y() + imu[k].gyro.y());
    const double yaw_new =
        yaw +
        0.5 * dt * (imu[k - 1].gyro.z() / std::cos(pitch) + imu[k].gyro.z() / std::cos(pitch_new));
    const Eigen::Vector3d a1 = accel_enu(imu[k], yaw_new, pitch_new);
    const Eigen::Vector3d v_new = v + 0.5 * dt * (a0 + a1);
    p += 0.5 * dt * (v + v_new);
    v = v_new;
    yaw = yaw_new;
    pitch = pitch_new;
    max_error = std::max(max_error, (p - trajectory.at(imu[k].t).position_enu).norm());
  }
  *end_velocity_error = (v - trajectory.at(imu.back().t).velocity_enu).norm();
  return max_error;
}

TEST(Trajectory, NoiseFreeImuIntegratedAlongTheDriveReproducesTheTrajectory) {
  // GIVEN the demanding drive (lateral accelerations up to ~5 m/s^2 in 2 s lane changes)
  const Demanding d;
  // WHEN noise-free IMU samples are strapdown-integrated at 100 Hz and at 400 Hz
  double v_error_100, v_error_400;
  const double error_100 = strapdown_error(d.trajectory, 100.0, &v_error_100);
  const double error_400 = strapdown_error(d.trajectory, 400.0, &v_error_400);
  // THEN the track converges on the truth at the trapezoid rule's second order (16x per 4x
  // rate; 8x allowed): the specific force and the gyro are the exact derivatives of the
  // trajectory, any inconsistency would leave an error that does not shrink.
  EXPECT_LT(error_400, error_100 / 8.0);
  EXPECT_LT(v_error_400, v_error_100 / 8.0);
  // and at 400 Hz the whole ~30 s drive stays within a centimetre.
  constexpr double kIntegrationTolM = 0.01;
  EXPECT_LT(error_400, kIntegrationTolM);
  EXPECT_LT(error_100, 0.2);  // 100 Hz, this drive: truncation error only (measured 7.6 cm)
}

TEST(Sensors, NoiseFigures) {
  // GIVEN a straight constant-speed drive and noisy sensors
  const Centreline centreline(straight_spec(1000.0));
  MotionSpec motion;
  motion.initial_speed_mps = 10.0;
  const Trajectory trajectory(centreline, motion);
  ImuOptions imu;
  imu.accel_noise_mps2 = 0.1;
  imu.gyro_noise_radps = 0.004;
  const auto samples = simulate_imu(trajectory, imu, 3);
  WheelOptions wheel;
  wheel.noise_mps = 0.05;
  wheel.scale_factor_error = 0.02;
  const auto speeds = simulate_wheel(trajectory, wheel, 3);
  // THEN the sample sigma matches (N ~ 10000: relative error of sigma ~ 1/sqrt(2N) = 0.7 %)
  double sum_a = 0.0, sum_a2 = 0.0, sum_g2 = 0.0, sum_v = 0.0;
  for (const auto& s : samples) {
    sum_a += s.accel.x();
    sum_a2 += s.accel.x() * s.accel.x();
    sum_g2 += s.gyro.z() * s.gyro.z();
  }
  for (const auto& s : speeds) sum_v += s.speed;
  const double n = static_cast<double>(samples.size());
  EXPECT_NEAR(std::sqrt(sum_a2 / n - (sum_a / n) * (sum_a / n)), 0.1, 0.1 * 0.03);
  EXPECT_NEAR(std::sqrt(sum_g2 / n), 0.004, 0.004 * 0.03);
  // and the wheel reads 2 % high on average (noise mean 0.05/sqrt(N) ~ 5e-4)
  EXPECT_NEAR(sum_v / static_cast<double>(speeds.size()), 10.2, 0.002);
  EXPECT_EQ(samples.size(), sample_times(100.0, trajectory.duration_s()).size());
}

TEST(Trajectory, StopAndGoHoldsStillThroughTheStop) {
  // GIVEN a straight drive at 10 m/s that brakes to a standstill over 4 s, stands 20 s and
  // pulls away to 10 m/s over 4 s (the stop-and-go presets)
  const Centreline centreline(straight_spec(300.0));
  MotionSpec motion;
  motion.start_station_m = 5.0;
  motion.initial_speed_mps = 10.0;
  motion.phases = {{SpeedPhaseKind::kConstant, 3.0, 0.0},
                   {SpeedPhaseKind::kDecelerate, 4.0, 0.0},
                   {SpeedPhaseKind::kConstant, 20.0, 0.0},
                   {SpeedPhaseKind::kAccelerate, 4.0, 10.0}};
  motion.duration_s = 40.0;
  const Trajectory trajectory(centreline, motion);
  EXPECT_NEAR(trajectory.duration_s(), 40.0, kClosedFormTol);
  // THEN through the stop [7, 27] s the car does not move, reads no speed, and the IMU feels
  // gravity only (the raised-cosine phases end with zero speed and acceleration)
  const TruthState stop = trajectory.at(7.0);
  // 30 m at 10 m/s, then the braking phase's mean speed 5 m/s over 4 s.
  EXPECT_NEAR(stop.travelled_m, 30.0 + 20.0, 1e-9);
  for (double t = 7.0; t <= 27.0; t += 0.5) {
    const TruthState s = trajectory.at(t);
    EXPECT_NEAR((s.position_enu - stop.position_enu).norm(), 0.0, kClosedFormTol) << t;
    EXPECT_EQ(s.speed_mps, 0.0) << t;
    EXPECT_NEAR(s.acceleration_enu.norm(), 0.0, kClosedFormTol) << t;
    EXPECT_NEAR((s.specific_force_body() - Eigen::Vector3d(0.0, 0.0, kGravity)).norm(), 0.0,
                kClosedFormTol);
    EXPECT_NEAR(s.yaw_rad, 0.0, kClosedFormTol);
  }
  // and it moves again afterwards
  EXPECT_GT(trajectory.at(31.0).travelled_m, stop.travelled_m + 15.0);
  // A noisy odometer reads exactly 0 while the wheel does not turn, and noise when it does.
  WheelOptions wheel;
  wheel.noise_mps = 0.1;
  std::size_t moving_nonzero = 0, moving = 0;
  for (const auto& w : simulate_wheel(trajectory, wheel, 5)) {
    if (w.t > 7.0 + 1e-9 && w.t < 27.0 - 1e-9) {
      EXPECT_EQ(w.speed, 0.0) << w.t;
    } else if (w.t < 6.0 || w.t > 28.0) {
      ++moving;
      moving_nonzero += w.speed > 0.0 ? 1 : 0;
    }
  }
  EXPECT_EQ(moving_nonzero, moving);
}

TEST(Sensors, ImuOutageDropsSamplesAndLeavesTheOthersUnchanged) {
  // GIVEN a noisy IMU with and without a 2 s outage on the same seed
  const Centreline centreline(straight_spec(400.0));
  MotionSpec motion;
  motion.initial_speed_mps = 10.0;
  motion.duration_s = 30.0;
  const Trajectory trajectory(centreline, motion);
  ImuOptions imu;
  imu.accel_noise_mps2 = 0.1;
  imu.gyro_noise_radps = 0.004;
  imu.gyro_bias_walk_radps_per_sqrt_s = 1e-4;
  const auto full = simulate_imu(trajectory, imu, 9);
  imu.outages = {{12.0, 2.0}};
  const auto gap = simulate_imu(trajectory, imu, 9);
  // THEN the samples in [12, 14) s are missing and every other one is identical
  std::size_t j = 0;
  std::size_t dropped = 0;
  for (const auto& sample : full) {
    if (sample.t >= 12.0 && sample.t < 14.0) {
      ++dropped;
      continue;
    }
    ASSERT_LT(j, gap.size());
    EXPECT_EQ(gap[j].t, sample.t);
    EXPECT_EQ(gap[j].accel, sample.accel);
    EXPECT_EQ(gap[j].gyro, sample.gyro);
    ++j;
  }
  EXPECT_EQ(dropped, 200U);  // 2 s at 100 Hz
  EXPECT_EQ(j, gap.size());
  imu.outages = {{-1.0, 2.0}};
  EXPECT_THROW(imu.validate(), Error);
}

}  // namespace
}  // namespace tagnav::sim
