// GIVEN a short synthetic drive and fusion-ekf (or ukf) configured with a known initial state,
// WHEN an independent, straightforward re-implementation of S eq. (16)–(17) (plain Eigen,
// written here from the paper, textbook covariance update with an explicit inverse; for ukf a
// textbook Merwe scaled-sigma-point UKF, S eq. 21–33 with the errata corrected) runs on the
// same inputs, THEN both agree at every output epoch to round-off.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/fusion_ekf.hpp"
#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

// Same equations, different evaluation order (Joseph vs (I − KH)P, solve vs inverse) over
// ~2000 steps: differences stay at the 1e-12 m level; 1e-9 m is the requirement of issue 6.
constexpr double kAgreementM = 1e-9;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

struct EkfReference {
  // Settings mirrored from the YAML below.
  double accel_sigma = 0.1, gyro_sigma = 0.2 * M_PI / 180.0;
  double q_p = 0.01, q_v = 0.05, q_psi = 1e-5;
  double range_sigma = 0.3, wheel_sigma = 0.05, compass_sigma = 0.02, r1 = -70.0;

  Eigen::Matrix<double, 5, 1> x;  // [pe, pn, ve, vn, psi]
  Eigen::Matrix<double, 5, 5> P;
  Eigen::Vector3d u = Eigen::Vector3d::Zero();

  static void step(Eigen::Matrix<double, 5, 1>& x, Eigen::Matrix<double, 5, 5>& P,
                   const Eigen::Vector3d& u, double T, const EkfReference& s) {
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

// Textbook UKF (van der Merwe 2004, scaled sigma points; S eq. 21–33 with eq. 30 and 33
// corrected): sigma points from a Cholesky factor, weighted mean and covariance, fresh sigma
// points for the update, one stacked update with an explicit inverse. The angle ψ: weighted
// circular mean, wrapped deviations (the drive's heading stays far from ±π, where this and
// an arithmetic mean coincide anyway).
struct UkfReference : EkfReference {
  double alpha = 0.8, beta = 2.0, kappa = 1.0;  // mirrored from the YAML's ukf: map
  static constexpr int kN = 5;
  using Vec = Eigen::Matrix<double, 5, 1>;
  using Mat = Eigen::Matrix<double, 5, 5>;

  double lambda() const { return alpha * alpha * (kN + kappa) - kN; }
  double wm(int i) const { return i == 0 ? lambda() / (kN + lambda()) : 0.5 / (kN + lambda()); }
  double wc(int i) const { return i == 0 ? wm(0) + 1.0 - alpha * alpha + beta : wm(i); }

  std::vector<Vec> points(const Vec& x, const Mat& P) const {
    const Mat L = Eigen::LLT<Mat>(P).matrixL();
    const double c = std::sqrt(kN + lambda());
    std::vector<Vec> chi(2 * kN + 1, x);
    for (int i = 0; i < kN; ++i) {
      chi[1 + i] += c * L.col(i);
      chi[1 + kN + i] -= c * L.col(i);
    }
    return chi;
  }
  Vec mean(const std::vector<Vec>& chi) const {
    Vec x = Vec::Zero();
    double s = 0.0, co = 0.0;
    for (std::size_t i = 0; i < chi.size(); ++i) {
      x += wm(static_cast<int>(i)) * chi[i];
      s += wm(static_cast<int>(i)) * std::sin(chi[i](4));
      co += wm(static_cast<int>(i)) * std::cos(chi[i](4));
    }
    x(4) = std::atan2(s, co);
    return x;
  }
  Vec deviation(const Vec& a, const Vec& b) const {
    Vec d = a - b;
    d(4) = wrap(d(4));
    return d;
  }

  static void step(Vec& x, Mat& P, const Eigen::Vector3d& u, double T, const UkfReference& s) {
    // Q from the EKF reference (it does not depend on ψ: equal accelerometer σ on both axes).
    Vec x_unused = x;
    Mat Q = Mat::Zero();
    EkfReference::step(x_unused, Q, u, T, s);
    std::vector<Vec> chi = s.points(x, P);
    for (auto& point : chi) {
      Mat ignored = Mat::Zero();
      EkfReference::step(point, ignored, u, T, s);  // f(χ_i), S eq. (24)
    }
    x = s.mean(chi);  // S eq. (25)
    P = Q;
    for (std::size_t i = 0; i < chi.size(); ++i) {
      const Vec d = s.deviation(chi[i], x);
      P += s.wc(static_cast<int>(i)) * d * d.transpose();  // S eq. (26)
    }
  }

  void update(const std::vector<Eigen::Vector2d>& tags, const std::vector<double>& ranges,
              const double* wheel, const double* compass) {
    const int m = static_cast<int>(ranges.size()) + (wheel ? 1 : 0) + (compass ? 1 : 0);
    if (m == 0) return;
    const std::vector<Vec> chi = points(x, P);
    auto h = [&](const Vec& xi) {
      Eigen::VectorXd z(m);
      int row = 0;
      for (std::size_t k = 0; k < ranges.size(); ++k) z(row++) = (xi.head<2>() - tags[k]).norm();
      if (wheel) z(row++) = xi(2) * std::cos(xi(4)) + xi(3) * std::sin(xi(4));
      if (compass) z(row++) = xi(4);
      return z;
    };
    Eigen::VectorXd measured(m), Rd(m);
    int row = 0;
    for (double range : ranges) {
      measured(row) = range;
      Rd(row++) = range_sigma * range_sigma;
    }
    if (wheel) {
      measured(row) = *wheel;
      Rd(row++) = wheel_sigma * wheel_sigma;
    }
    if (compass) {
      measured(row) = *compass;
      Rd(row++) = compass_sigma * compass_sigma;
    }
    std::vector<Eigen::VectorXd> Z;
    Eigen::VectorXd z_mean = Eigen::VectorXd::Zero(m);
    double s = 0.0, co = 0.0;
    for (std::size_t i = 0; i < chi.size(); ++i) {
      Z.push_back(h(chi[i]));                        // S eq. (27)
      z_mean += wm(static_cast<int>(i)) * Z.back();  // S eq. (28)
      s += wm(static_cast<int>(i)) * std::sin(Z.back()(m - 1));
      co += wm(static_cast<int>(i)) * std::cos(Z.back()(m - 1));
    }
    if (compass) z_mean(m - 1) = std::atan2(s, co);
    Eigen::MatrixXd Pzz = Eigen::MatrixXd(Rd.asDiagonal());
    Eigen::MatrixXd Pxz = Eigen::MatrixXd::Zero(kN, m);
    for (std::size_t i = 0; i < chi.size(); ++i) {
      Eigen::VectorXd dz = Z[i] - z_mean;
      if (compass) dz(m - 1) = wrap(dz(m - 1));
      Pzz += wc(static_cast<int>(i)) * dz * dz.transpose();                    // S eq. (29)
      Pxz += wc(static_cast<int>(i)) * deviation(chi[i], x) * dz.transpose();  // S eq. (30)
    }
    const Eigen::MatrixXd K = Pxz * Pzz.inverse();  // S eq. (31)
    Eigen::VectorXd innovation = measured - z_mean;
    if (compass) innovation(m - 1) = wrap(innovation(m - 1));
    x += K * innovation;  // S eq. (32)
    x(4) = wrap(x(4));
    P -= K * Pzz * K.transpose();  // S eq. (33), corrected
  }
};

// The event loop of SongDriver written out: group events by timestamp, predict to each, one
// stacked update, the IMU input held from its own time on; output epochs on the 10 Hz grid
// from a prediction of a copy.
template <class Ref>
std::vector<Estimate> run_reference(Ref ref, const testing::Drive& drive) {
  std::vector<Estimate> expected;
  double t_prev = 0.0;
  long long epoch = 0;
  auto emit_before = [&](double t, bool inclusive) {
    for (;; ++epoch) {
      const double te = static_cast<double>(epoch) / 10.0;
      if (inclusive ? te > t : te >= t) break;
      auto x = ref.x;
      auto P = ref.P;
      if (te > t_prev) Ref::step(x, P, ref.u, te - t_prev, ref);
      Estimate e;
      e.t = te;
      e.position = Eigen::Vector3d(x(0), x(1), 0.0);
      e.velocity = x.template segment<2>(2);
      e.yaw = x(4);
      expected.push_back(e);
    }
  };
  std::size_t i = 0;
  while (i < drive.events.size()) {
    const double t = io::event_time(drive.events[i]);
    emit_before(t, false);
    if (t > t_prev) Ref::step(ref.x, ref.P, ref.u, t - t_prev, ref);
    t_prev = t;
    std::vector<Eigen::Vector2d> tags;
    std::vector<double> ranges;
    std::optional<double> wheel, compass;
    std::optional<Eigen::Vector3d> imu;
    for (; i < drive.events.size() && io::event_time(drive.events[i]) == t; ++i) {
      const auto& event = drive.events[i];
      if (const auto* r = std::get_if<io::RfidRecord>(&event)) {
        tags.push_back(drive.tags.find(r->tag_id)->position_enu.template head<2>());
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
  return expected;
}

// Runs `method` and the reference on the same 20 s drive and compares every epoch.
template <class Ref>
void expect_agreement(const std::string& method, const std::string& extra_yaml) {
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
  )" + extra_yaml);
  auto estimator = make_estimator(method, drive.context(), config);
  const testing::RunOutput output = testing::run(*estimator, drive.events);

  Ref ref;
  ref.x << 0.5, -0.5, 7.5, 2.5, 0.25;
  ref.P = Eigen::Matrix<double, 5, 1>(4.0, 4.0, 1.0, 1.0, 0.01).asDiagonal();
  const std::vector<Estimate> expected = run_reference(ref, drive);

  ASSERT_EQ(output.estimates.size(), expected.size());
  ASSERT_EQ(output.estimates.size(), 201u);  // 0 .. 20 s at 10 Hz
  double worst = 0.0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    ASSERT_DOUBLE_EQ(output.estimates[k].t, expected[k].t);
    worst = std::max(worst, (output.estimates[k].position - expected[k].position).norm());
    EXPECT_LT(std::abs(math::angle_difference(output.estimates[k].yaw, expected[k].yaw)), 1e-9);
    EXPECT_LT((output.estimates[k].velocity - expected[k].velocity).norm(), kAgreementM);
  }
  EXPECT_LT(worst, kAgreementM);
  // And the filter tracks the truth (ranges σ 0.3 m, S's sensor noise).
  EXPECT_LT(testing::rms(testing::position_errors(drive, output.estimates)), 0.5);
}

TEST(FusionEkfCrossCheck, AgreesWithAnIndependentImplementationToRoundOff) {
  expect_agreement<EkfReference>("fusion-ekf", "");
}

// Issue 12.4: the centralised UKF equals a textbook UKF on identical inputs, with sigma-point
// parameters other than the defaults so that the ukf: map is shown to reach the filter.
TEST(FusionUkfCrossCheck, AgreesWithATextbookUkfToRoundOff) {
  // The raw YAML above ends in two spaces of indentation.
  expect_agreement<UkfReference>("ukf", "  ukf: {alpha: 0.8, beta: 2, kappa: 1}\n");
}

TEST(FusionUkfCrossCheck, RejectsTheEkfOnlyJosephKeyAndTheUkfMapForTheEkf) {
  testing::DriveOptions drive_options;
  drive_options.duration_s = 1.0;
  const testing::Drive drive = testing::make_drive(drive_options);
  EXPECT_THROW((void)make_estimator("ukf", drive.context(), YAML::Load("joseph_form: true")),
               Error);
  EXPECT_THROW((void)make_estimator("fusion-ekf", drive.context(), YAML::Load("ukf: {alpha: 1}")),
               Error);
  EXPECT_THROW((void)make_estimator("ukf", drive.context(), YAML::Load("ukf: {alpha: 0}")), Error);
}

}  // namespace
}  // namespace tagnav::estimators
