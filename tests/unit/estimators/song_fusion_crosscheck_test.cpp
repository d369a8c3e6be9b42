// GIVEN a short synthetic drive and fusion-ekf configured with a known initial state,
// WHEN an independent, straightforward re-implementation of S eq. (16)–(17) (plain Eigen,
// written here from the paper, textbook covariance update with an explicit inverse) runs on
// the same inputs, THEN both agree at every output epoch to round-off.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <variant>

#include "tagnav/estimators/fusion_ekf.hpp"
#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

// Same equations, different evaluation order (Joseph vs (I − KH)P, solve vs inverse) over
// ~2000 steps: differences stay at the 1e-12 m level; 1e-9 m is the requirement of issue 6.
constexpr double kAgreementM = 1e-9;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

struct Reference {
  // Settings mirrored from the YAML below.
  double accel_sigma = 0.1, gyro_sigma = 0.2 * M_PI / 180.0;
  double q_p = 0.01, q_v = 0.05, q_psi = 1e-5;
  double range_sigma = 0.3, wheel_sigma = 0.05, compass_sigma = 0.02, r1 = -70.0;

  Eigen::Matrix<double, 5, 1> x;  // [pe, pn, ve, vn, psi]
  Eigen::Matrix<double, 5, 5> P;
  Eigen::Vector3d u = Eigen::Vector3d::Zero();

  static void step(Eigen::Matrix<double, 5, 1>& x, Eigen::Matrix<double, 5, 5>& P,
                   const Eigen::Vector3d& u, double T, const Reference& s) {
    const double psi = x(4), ax = u(0), ay = u(1), wz = u(2);
    const double ae = ax * std::cos(psi) - ay * std::sin(psi);
    const double an = ax * std::sin(psi) + ay * std::cos(psi);
    Eigen::Matrix<double, 5, 5> F = Eigen::Matrix<double, 5, 5>::Identity();
    F(0, 2) = T;
    F(1, 3) = T;
    F(0, 4) = -0.5 * T * T * an;
    F(1, 4) = 0.5 * T * T * ae;
    F(2, 4) = -T * an;
    F(3, 4) = T * ae;
    Eigen::Matrix<double, 5, 3> G = Eigen::Matrix<double, 5, 3>::Zero();
    G << 0.5 * T * T * std::cos(psi), -0.5 * T * T * std::sin(psi), 0,  //
        0.5 * T * T * std::sin(psi), 0.5 * T * T * std::cos(psi), 0,    //
        T * std::cos(psi), -T * std::sin(psi), 0,                       //
        T * std::sin(psi), T * std::cos(psi), 0,                        //
        0, 0, T;
    Eigen::Matrix3d Su = Eigen::Vector3d(s.accel_sigma * s.accel_sigma,
                                         s.accel_sigma * s.accel_sigma, s.gyro_sigma * s.gyro_sigma)
                             .asDiagonal();
    Eigen::Matrix<double, 5, 5> Q = G * Su * G.transpose();
    Q.diagonal() += T * Eigen::Matrix<double, 5, 1>(s.q_p, s.q_p, s.q_v, s.q_v, s.q_psi);
    Eigen::Matrix<double, 5, 1> next;
    next << x(0) + x(2) * T + 0.5 * ae * T * T, x(1) + x(3) * T + 0.5 * an * T * T, x(2) + ae * T,
        x(3) + an * T, wrap(psi + wz * T);
    x = next;
    P = F * P * F.transpose() + Q;
  }

  void update(const std::vector<Eigen::Vector2d>& tags, const std::vector<double>& ranges,
              const double* wheel, const double* compass) {
    const int m = static_cast<int>(ranges.size()) + (wheel ? 1 : 0) + (compass ? 1 : 0);
    if (m == 0) return;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, 5);
    Eigen::VectorXd y(m), Rd(m);
    int row = 0;
    for (std::size_t i = 0; i < ranges.size(); ++i, ++row) {
      const double dx = x(0) - tags[i].x(), dy = x(1) - tags[i].y();
      const double D = std::sqrt(dx * dx + dy * dy);
      H(row, 0) = dx / D;
      H(row, 1) = dy / D;
      y(row) = ranges[i] - D;
      Rd(row) = range_sigma * range_sigma;
    }
    if (wheel) {
      H(row, 2) = std::cos(x(4));
      H(row, 3) = std::sin(x(4));
      H(row, 4) = -x(2) * std::sin(x(4)) + x(3) * std::cos(x(4));
      y(row) = *wheel - (x(2) * std::cos(x(4)) + x(3) * std::sin(x(4)));
      Rd(row++) = wheel_sigma * wheel_sigma;
    }
    if (compass) {
      H(row, 4) = 1.0;
      y(row) = wrap(*compass - x(4));
      Rd(row++) = compass_sigma * compass_sigma;
    }
    const Eigen::MatrixXd S = H * P * H.transpose() + Eigen::MatrixXd(Rd.asDiagonal());
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();  // S eq. (13)
    x += K * y;                                                 // S eq. (14)
    x(4) = wrap(x(4));
    P = (Eigen::Matrix<double, 5, 5>::Identity() - K * H) * P;  // S eq. (15)
  }
};

TEST(FusionEkfCrossCheck, AgreesWithAnIndependentImplementationToRoundOff) {
  testing::DriveOptions drive_options;
  drive_options.duration_s = 20.0;
  drive_options.range_sigma_m = 0.3;
  const testing::Drive drive = testing::make_drive(drive_options);

  const YAML::Node config = YAML::Load(R"(
    output_rate_hz: 10
    ranging: {r1: -70, exponent: 2, range_sigma_m: 0.3, max_range_m: 50}
    initial: {position: [0.5, -0.5], velocity: [7.5, 2.5], yaw: 0.25,
              sigma_position_m: 2, sigma_velocity_mps: 1, sigma_yaw_rad: 0.1}
    process_noise: {q_position_m2ps: 0.01, q_velocity_m2ps3: 0.05, q_yaw_rad2ps: 1.0e-5}
    wheel_sigma_mps: 0.05
    compass_sigma_rad: 0.02
  )");
  auto estimator = make_estimator("fusion-ekf", drive.context(), config);
  const testing::RunOutput output = testing::run(*estimator, drive.events);

  // Independent run: group events by timestamp, predict to each, one stacked update.
  Reference ref;
  ref.x << 0.5, -0.5, 7.5, 2.5, 0.25;
  ref.P = Eigen::Matrix<double, 5, 1>(4.0, 4.0, 1.0, 1.0, 0.01).asDiagonal();
  std::vector<Estimate> expected;
  double t_prev = 0.0;
  long long epoch = 0;
  auto emit_before = [&](double t, bool inclusive) {
    for (;; ++epoch) {
      const double te = static_cast<double>(epoch) / 10.0;
      if (inclusive ? te > t : te >= t) break;
      auto x = ref.x;
      auto P = ref.P;
      if (te > t_prev) Reference::step(x, P, ref.u, te - t_prev, ref);
      Estimate e;
      e.t = te;
      e.position = Eigen::Vector3d(x(0), x(1), 0.0);
      e.velocity = x.segment<2>(2);
      e.yaw = x(4);
      expected.push_back(e);
    }
  };
  std::size_t i = 0;
  while (i < drive.events.size()) {
    const double t = io::event_time(drive.events[i]);
    emit_before(t, false);
    if (t > t_prev) Reference::step(ref.x, ref.P, ref.u, t - t_prev, ref);
    t_prev = t;
    std::vector<Eigen::Vector2d> tags;
    std::vector<double> ranges;
    std::optional<double> wheel, compass;
    std::optional<Eigen::Vector3d> imu;
    for (; i < drive.events.size() && io::event_time(drive.events[i]) == t; ++i) {
      const auto& event = drive.events[i];
      if (const auto* r = std::get_if<io::RfidRecord>(&event)) {
        tags.push_back(drive.tags.find(r->tag_id)->position_enu.head<2>());
        ranges.push_back(std::pow(10.0, (ref.r1 - r->rssi) / 20.0));
      } else if (const auto* w = std::get_if<io::WheelRecord>(&event)) {
        wheel = w->speed;
      } else if (const auto* c = std::get_if<io::CompassRecord>(&event)) {
        compass = c->yaw;
      } else if (const auto* m = std::get_if<io::ImuRecord>(&event)) {
        imu = Eigen::Vector3d(m->accel.x(), m->accel.y(), m->gyro.z());
      }
    }
    ref.update(tags, ranges, wheel ? &*wheel : nullptr, compass ? &*compass : nullptr);
    if (imu) ref.u = *imu;  // zero-order hold from this time on
  }
  emit_before(t_prev, true);

  ASSERT_EQ(output.estimates.size(), expected.size());
  ASSERT_EQ(output.estimates.size(), 201u);  // 0 .. 20 s at 10 Hz
  double worst = 0.0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    ASSERT_DOUBLE_EQ(output.estimates[k].t, expected[k].t);
    worst = std::max(worst, (output.estimates[k].position - expected[k].position).norm());
    EXPECT_LT(std::abs(math::angle_difference(output.estimates[k].yaw, expected[k].yaw)), 1e-9);
  }
  EXPECT_LT(worst, kAgreementM);
  // And the filter tracks the truth (ranges σ 0.3 m, S's sensor noise).
  EXPECT_LT(testing::rms(testing::position_errors(drive, output.estimates)), 0.5);
}

}  // namespace
}  // namespace tagnav::estimators
