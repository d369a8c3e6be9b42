#include "tagnav/filter/ekf.hpp"

#include <gtest/gtest.h>

#include <random>

#include "tagnav/filter/numerical_jacobian.hpp"
#include "tagnav/math/covariance.hpp"
#include "unit/filter/test_models.hpp"

namespace tagnav::filter {
namespace {

using testing::ConstantVelocity;
using testing::LinearMeasurement;
using testing::RangeAndHeading;
using testing::ReferenceKalman;
using testing::Unicycle;

// Kalman and EKF evaluate the same algebra in a different order (Joseph form, solve instead
// of inverse) on O(1..100) numbers over 50 steps: agreement to ~1e-10 is round-off.
constexpr double kRoundOff = 1e-9;
// Central differences with h = 1e-6 on O(1..10) functions: truncation ~1e-12, round-off ~1e-10.
constexpr double kJacobianTol = 1e-7;

TEST(Ekf, EqualsLinearKalmanFilterOnALinearModel) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Vector<4> x0(1.0, -2.0, 3.0, 0.5);
  const Matrix<4> P0 = Vector<4>(4.0, 4.0, 1.0, 1.0).asDiagonal();
  const ConstantVelocity model;
  Ekf<ConstantVelocity> ekf(model, x0, P0);
  ReferenceKalman<4> reference{x0, P0};

  LinearMeasurement<4> position{MeasurementJacobian<4>::Zero(2, 4),
                                Eigen::Matrix2d::Identity() * 0.25};
  position.H(0, 0) = position.H(1, 1) = 1.0;
  LinearMeasurement<4> stacked{MeasurementJacobian<4>::Zero(3, 4), Eigen::Matrix3d::Identity()};
  stacked.H << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1;
  stacked.R(2, 2) = 0.04;

  for (int k = 0; k < 50; ++k) {
    const double dt = 0.1 + 0.01 * (k % 3);
    const Eigen::Vector2d u(noise(rng), noise(rng));
    ASSERT_TRUE(ekf.predict(u, dt).ok());
    reference.predict(ConstantVelocity::transition(dt), ConstantVelocity::input_matrix(dt) * u,
                      model.noise(x0, u, dt));
    const auto& meas = (k % 2 == 0) ? position : stacked;
    const Eigen::VectorXd z =
        meas.H * reference.x + Eigen::VectorXd::Constant(meas.size(), noise(rng));
    ASSERT_TRUE(ekf.update(meas, z).applied());
    reference.update(meas.H, meas.R, z);
    ASSERT_LT((ekf.state() - reference.x).cwiseAbs().maxCoeff(), kRoundOff) << "step " << k;
    ASSERT_LT((ekf.covariance() - reference.P).cwiseAbs().maxCoeff(), kRoundOff) << "step " << k;
  }
}

TEST(Ekf, SimpleFormEqualsJosephForm) {
  const Vector<4> x0(0.0, 0.0, 1.0, 0.0);
  const Matrix<4> P0 = Matrix<4>::Identity();
  Ekf<ConstantVelocity> joseph(ConstantVelocity{}, x0, P0);
  Ekf<ConstantVelocity> simple(ConstantVelocity{}, x0, P0, EkfOptions{0.0, false});
  LinearMeasurement<4> position{MeasurementJacobian<4>::Zero(2, 4), Eigen::Matrix2d::Identity()};
  position.H(0, 0) = position.H(1, 1) = 1.0;
  for (int k = 0; k < 20; ++k) {
    joseph.predict(Eigen::Vector2d(0.1, 0.0), 0.1);
    simple.predict(Eigen::Vector2d(0.1, 0.0), 0.1);
    const Eigen::Vector2d z(0.1 * k, 0.05);
    joseph.update(position, z);
    simple.update(position, z);
  }
  EXPECT_LT((joseph.state() - simple.state()).cwiseAbs().maxCoeff(), kRoundOff);
  EXPECT_LT((joseph.covariance() - simple.covariance()).cwiseAbs().maxCoeff(), kRoundOff);
}

TEST(Ekf, GateRejectsAnOutlierAndLeavesTheFilterUnchanged) {
  const Vector<3> x0(3.0, 4.0, 0.0);
  Ekf<Unicycle> ekf(Unicycle{}, x0, Matrix<3>::Identity() * 0.01, EkfOptions{0.99, true});
  const RangeAndHeading sensor;
  const auto result = ekf.update(sensor, Eigen::Vector2d(50.0, 0.0));  // true range 5 m
  EXPECT_TRUE(result.gated());
  EXPECT_GT(result.nis, result.gate_threshold);
  EXPECT_NEAR(result.gate_threshold, 9.210340371976184, 1e-9);  // chi2(0.99, 2)
  EXPECT_EQ(ekf.state(), x0);
  const auto accepted = ekf.update(sensor, Eigen::Vector2d(5.05, 0.01));
  EXPECT_TRUE(accepted.applied());
  EXPECT_LT(accepted.nis, accepted.gate_threshold);
}

TEST(Ekf, ReportsANonPositiveDefiniteInnovationCovariance) {
  const Vector<3> x0(3.0, 4.0, 0.0);
  Ekf<Unicycle> ekf(Unicycle{}, x0, Matrix<3>::Identity() * 0.01);
  RangeAndHeading sensor;
  sensor.range_sigma = 0.0;
  sensor.heading_sigma = 0.0;
  Ekf<Unicycle> degenerate(Unicycle{}, x0, Matrix<3>::Zero());
  const auto result = degenerate.update(sensor, Eigen::Vector2d(5.0, 0.0));
  EXPECT_EQ(result.status, UpdateStatus::kInnovationNotPositiveDefinite);
  EXPECT_EQ(degenerate.state(), x0);
  const auto nan = ekf.update(RangeAndHeading{}, Eigen::Vector2d(std::nan(""), 0.0));
  EXPECT_EQ(nan.status, UpdateStatus::kNotFinite);
  EXPECT_EQ(ekf.predict(Eigen::Vector2d(1.0, 0.0), -0.1).status, PredictStatus::kNegativeDt);
  EXPECT_EQ(ekf.state(), x0);
}

TEST(Ekf, WrapsHeadingResidualAcrossPlusMinusPi) {
  // State heading just below +pi, compass just above -pi: the residual is +0.02, not -2pi.
  const double pi = std::numbers::pi;
  const Vector<3> x0(3.0, 4.0, pi - 0.01);
  EkfOptions options;
  options.diagnostics = true;  // the innovation is returned only when asked
  Ekf<Unicycle> ekf(Unicycle{}, x0, Matrix<3>::Identity() * 0.01, options);
  const auto result = ekf.update(RangeAndHeading{}, Eigen::Vector2d(5.0, -pi + 0.01));
  ASSERT_TRUE(result.applied());
  ASSERT_TRUE(result.diagnostics.has_value());
  EXPECT_NEAR(result.diagnostics->innovation(1), 0.02, 1e-12);
  // The estimate moves toward the reading across the cut and stays wrapped.
  EXPECT_TRUE(ekf.state()(2) > pi - 0.01 || ekf.state()(2) < -pi + 0.01);
  EXPECT_LE(std::abs(ekf.state()(2)), pi);
}

TEST(TestModels, AnalyticJacobiansMatchCentralDifferences) {
  const Unicycle model;
  const Eigen::Vector2d u(2.0, 0.3);
  for (double yaw : {0.3, 3.1, -3.1, 1.57}) {
    const Vector<3> x(1.0, -2.0, yaw);
    const auto f = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return model.predict(Vector<3>(v), u, 0.1);
    };
    const Eigen::MatrixXd F_numeric =
        numerical_jacobian(f, x, [](Eigen::Index i) { return i == 2; });
    EXPECT_LT((F_numeric - model.jacobian(x, u, 0.1)).cwiseAbs().maxCoeff(), kJacobianTol);
    const RangeAndHeading sensor{Eigen::Vector2d(4.0, 1.0)};
    const auto h = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return sensor.predict(Vector<3>(v));
    };
    const Eigen::MatrixXd H_numeric =
        numerical_jacobian(h, x, [](Eigen::Index i) { return i == 1; });
    EXPECT_LT((H_numeric - sensor.jacobian(x)).cwiseAbs().maxCoeff(), kJacobianTol);
  }
}

}  // namespace
}  // namespace tagnav::filter
