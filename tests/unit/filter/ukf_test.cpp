#include "tagnav/filter/ukf.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "tagnav/filter/sigma_points.hpp"
#include "unit/filter/test_models.hpp"

namespace tagnav::filter {
namespace {

using testing::ConstantVelocity;
using testing::LinearMeasurement;
using testing::RangeAndHeading;
using testing::ReferenceKalman;
using testing::Unicycle;

constexpr double kPi = std::numbers::pi;
// Sums of 2n + 1 weighted O(1..100) terms over 50 filter steps: round-off ~1e-11.
constexpr double kRoundOff = 1e-9;

TEST(MerweSigmaPoints, WeightsSumToOne) {
  for (const MerweParameters p : {MerweParameters{1.0, 2.0, 0.0}, MerweParameters{1e-3, 2.0, 0.0},
                                  MerweParameters{0.5, 0.0, 1.0}}) {
    const MerweSigmaPoints<5> sigma(p);
    EXPECT_NEAR(sigma.mean_weights().sum(), 1.0, 1e-9) << p.alpha;
    // Covariance weights sum to 1 + (1 - alpha^2 + beta) by construction.
    EXPECT_NEAR(sigma.covariance_weights().sum(), 2.0 - p.alpha * p.alpha + p.beta, 1e-6)
        << p.alpha;
  }
}

TEST(MerweSigmaPoints, ReproduceMeanAndCovarianceThroughALinearMap) {
  // y = A x + b of x ~ N(m, P) is N(A m + b, A P A^T): the unscented transform is exact.
  Matrix<4> A;
  A << 1, 2, 0, -1, 0, 1, 3, 0, 0.5, 0, 1, 0, 0, 0, -2, 1;
  const Vector<4> b(1, -1, 2, 0);
  const Vector<4> m(0.3, -1.2, 4.0, 2.0);
  Matrix<4> root;
  root << 1, 0, 0, 0, 0.5, 2, 0, 0, -0.3, 0.1, 0.7, 0, 0.2, 0.2, 0.2, 1.5;
  const Matrix<4> P = root * root.transpose();
  for (const MerweParameters p : {MerweParameters{}, MerweParameters{1e-2, 2.0, 1.0}}) {
    const MerweSigmaPoints<4> sigma(p);
    MerweSigmaPoints<4>::Points points;
    ASSERT_TRUE(sigma.generate(m, P, points));
    const MerweSigmaPoints<4>::Points mapped = (A * points).colwise() + b;
    const Vector<4> mean = mapped * sigma.mean_weights();
    Matrix<4> cov = Matrix<4>::Zero();
    for (int i = 0; i < MerweSigmaPoints<4>::kCount; ++i) {
      const Vector<4> d = mapped.col(i) - mean;
      cov += sigma.covariance_weights()(i) * d * d.transpose();
    }
    // Small alpha: W_0 ~ -1/alpha^2 cancels against large positive sums, costing digits.
    const double tol = p.alpha < 1.0 ? 1e-7 : 1e-12;
    EXPECT_LT((mean - (A * m + b)).cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((cov - A * P * A.transpose()).cwiseAbs().maxCoeff(), tol * 100.0);
  }
}

TEST(MerweSigmaPoints, ReportsAMatrixWithoutCholeskyFactor) {
  const MerweSigmaPoints<2> sigma;
  MerweSigmaPoints<2>::Points points;
  Matrix<2> P;
  P << 1, 2, 2, 1;  // indefinite
  EXPECT_FALSE(sigma.generate(Vector<2>::Zero(), P, points));
}

TEST(Ukf, EqualsLinearKalmanFilterOnALinearModel) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Vector<4> x0(1.0, -2.0, 3.0, 0.5);
  const Matrix<4> P0 = Vector<4>(4.0, 4.0, 1.0, 1.0).asDiagonal();
  const ConstantVelocity model;
  Ukf<ConstantVelocity> ukf(model, x0, P0);
  ReferenceKalman<4> reference{x0, P0};
  LinearMeasurement<4> meas{MeasurementJacobian<4>::Zero(3, 4), Eigen::Matrix3d::Identity()};
  meas.H << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1;
  meas.R(2, 2) = 0.04;
  for (int k = 0; k < 50; ++k) {
    const double dt = 0.1;
    const Eigen::Vector2d u(noise(rng), noise(rng));
    ASSERT_TRUE(ukf.predict(u, dt).ok());
    reference.predict(ConstantVelocity::transition(dt), ConstantVelocity::input_matrix(dt) * u,
                      model.noise(x0, u, dt));
    const Eigen::VectorXd z =
        meas.H * reference.x + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    ASSERT_TRUE(ukf.update(meas, z).applied());
    reference.update(meas.H, meas.R, z);
    ASSERT_LT((ukf.state() - reference.x).cwiseAbs().maxCoeff(), kRoundOff) << "step " << k;
    ASSERT_LT((ukf.covariance() - reference.P).cwiseAbs().maxCoeff(), kRoundOff) << "step " << k;
  }
}

TEST(Ukf, MeanOfHeadingAcrossPlusMinusPiStaysNearPi) {
  // Heading pi - 0.01 with sigma 0.2 rad: half the sigma points lie beyond -pi. An arithmetic
  // mean would land near 0; the circular mean stays at the true heading.
  const Vector<3> x0(0.0, 0.0, kPi - 0.01);
  const Matrix<3> P0 = Vector<3>(1.0, 1.0, 0.04).asDiagonal();
  UkfOptions options;
  options.diagnostics = true;  // the innovation is returned only when asked
  Ukf<Unicycle> ukf(Unicycle{}, x0, P0, options);
  ASSERT_TRUE(ukf.predict(Eigen::Vector2d(0.0, 0.1), 0.1).ok());  // heading + 0.01
  EXPECT_NEAR(std::abs(ukf.state()(2)), kPi, 1e-9);
  EXPECT_NEAR(ukf.covariance()(2, 2), 0.04 + Unicycle{}.noise(x0, {}, 0.1)(2, 2), 1e-9);
  // Compass reading just past the cut pulls the heading across it, not the long way round.
  const auto result =
      ukf.update(RangeAndHeading{Eigen::Vector2d(10.0, 0.0)}, Eigen::Vector2d(10.0, -kPi + 0.05));
  ASSERT_TRUE(result.applied());
  ASSERT_TRUE(result.diagnostics.has_value());
  EXPECT_NEAR(result.diagnostics->innovation(1), 0.05, 1e-6);
  EXPECT_LT(ukf.state()(2), -kPi + 0.05);
  EXPECT_LT(ukf.covariance()(2, 2), 0.04);
}

TEST(Ukf, FailedCholeskyIsReportedAndStateKept) {
  const Vector<3> x0(1.0, 2.0, 0.0);
  Matrix<3> P;
  P << 1, 2, 0, 2, 1, 0, 0, 0, 1;
  Ukf<Unicycle> ukf(Unicycle{}, x0, P);
  EXPECT_EQ(ukf.predict(Eigen::Vector2d(1.0, 0.0), 0.1).status, PredictStatus::kCholeskyFailed);
  EXPECT_EQ(ukf.update(RangeAndHeading{}, Eigen::Vector2d(2.0, 0.0)).status,
            UpdateStatus::kCholeskyFailed);
  EXPECT_EQ(ukf.state(), x0);
}

TEST(Ukf, GatesAnOutlier) {
  UkfOptions options;
  options.gate_probability = 0.997;
  Ukf<Unicycle> ukf(Unicycle{}, Vector<3>(3.0, 4.0, 0.0), Matrix<3>::Identity() * 0.01, options);
  const auto result = ukf.update(RangeAndHeading{}, Eigen::Vector2d(20.0, 0.0));
  EXPECT_TRUE(result.gated());
  EXPECT_EQ(ukf.state(), Vector<3>(3.0, 4.0, 0.0));
}

}  // namespace
}  // namespace tagnav::filter
