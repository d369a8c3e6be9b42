// tight's statistical linearisation of an RSSI row (tight_linearisation.hpp): the unscented
// transform of the position (n = 2, κ = 1) is exact for a linear and a quadratic prediction,
// so its mean, regression and residual variance are checked against the Gaussian moments by
// hand; and the filter adds the residual variance to the row as measurement noise.

#include <gtest/gtest.h>

#include <cmath>

#include "tagnav/estimators/tight_filter.hpp"
#include "tagnav/estimators/tight_linearisation.hpp"

namespace tagnav::estimators::tight {
namespace {

ScalarPrediction linear_at(const State& x) {
  // h = 7 + 3 pe − 2 pn, with a yaw entry the statistical form must keep.
  ScalarPrediction p;
  p.value = 7.0 + 3.0 * x(kPe) - 2.0 * x(kPn);
  p.H(kPe) = 3.0;
  p.H(kPn) = -2.0;
  p.H(kYaw) = 0.5;
  return p;
}

ScalarPrediction quadratic_at(const State& x) {
  // h = c pe², first order at x: H = 2 c pe.
  constexpr double c = 4.0;
  ScalarPrediction p;
  p.value = c * x(kPe) * x(kPe);
  p.H(kPe) = 2.0 * c * x(kPe);
  return p;
}

StateMatrix covariance(double var_e, double var_n, double cov_en) {
  StateMatrix P = StateMatrix::Identity() * 0.01;
  P(kPe, kPe) = var_e;
  P(kPn, kPn) = var_n;
  P(kPe, kPn) = P(kPn, kPe) = cov_en;
  return P;
}

TEST(TightLinearisation, LinearPredictionIsItsOwnRegressionWithNoResidual) {
  // GIVEN a linear law and a correlated position covariance WHEN linearised statistically
  // THEN the value, the H row (the yaw entry kept) are the first-order ones and Ω = 0.
  State x = State::Zero();
  x(kPe) = 12.0;
  x(kPn) = -1.5;
  const StateMatrix P = covariance(0.8, 0.3, 0.2);
  const ScalarPrediction first = linear_at(x);
  const ScalarPrediction slr = linearise_over_position(x, P, first, linear_at);
  EXPECT_NEAR(slr.value, first.value, 1e-12);
  EXPECT_NEAR(slr.H(kPe), 3.0, 1e-12);
  EXPECT_NEAR(slr.H(kPn), -2.0, 1e-12);
  EXPECT_EQ(slr.H(kYaw), 0.5);
  EXPECT_NEAR(slr.variance, 0.0, 1e-12);
}

TEST(TightLinearisation, QuadraticPredictionHasTheGaussianMoments) {
  // GIVEN h = c pe², pe ~ N(m, s²) WHEN linearised statistically THEN, by the Gaussian
  // moments, E h = c (m² + s²), the regression slope Cov(pe, h) / s² = 2 c m (the first-order
  // slope) and the residual variance var h − (2 c m)² s² = 2 c² s⁴ (var h = c² (4 m² s² +
  // 2 s⁴)): the UT with κ = 3 − n carries the fourth moment exactly.
  constexpr double c = 4.0;
  constexpr double m = 1.2;
  constexpr double s2 = 0.5;
  State x = State::Zero();
  x(kPe) = m;
  const StateMatrix P = covariance(s2, 0.2, 0.0);
  const ScalarPrediction slr = linearise_over_position(x, P, quadratic_at(x), quadratic_at);
  EXPECT_NEAR(slr.value, c * (m * m + s2), 1e-12);
  EXPECT_NEAR(slr.H(kPe), 2.0 * c * m, 1e-12);
  EXPECT_NEAR(slr.H(kPn), 0.0, 1e-12);
  EXPECT_NEAR(slr.variance, 2.0 * c * c * s2 * s2, 1e-12);
  // The first-order prediction at the mean underestimates h by c s² and carries no Ω.
  EXPECT_LT(quadratic_at(x).value, slr.value - 1.0);
}

TEST(TightLinearisation, PositionCovarianceNotPositiveDefiniteKeepsTheFirstOrderRow) {
  State x = State::Zero();
  x(kPe) = 2.0;
  const StateMatrix P = covariance(0.5, 0.5, 0.7);  // |ρ| > 1
  const ScalarPrediction first = quadratic_at(x);
  const ScalarPrediction slr = linearise_over_position(x, P, first, quadratic_at);
  EXPECT_EQ(slr.value, first.value);
  EXPECT_EQ(slr.H, first.H);
  EXPECT_EQ(slr.variance, 0.0);
}

TEST(TightLinearisation, FilterCountsTheResidualVarianceAsNoise) {
  // GIVEN two filters at the same state, one row each with equal H and value, one with Ω = 3
  // and noise σ² = 1, the other without Ω and noise σ² = 4 WHEN updated THEN the same state,
  // covariance and NIS: Ω enters the innovation variance and the Joseph form as noise.
  State x = State::Zero();
  x(kPe) = 5.0;
  x(kSpeed) = 10.0;
  StateMatrix P = covariance(0.7, 0.4, 0.1);
  ProcessNoise q;
  TightFilter with_omega(x, P, q);
  TightFilter plain(x, P, q);
  ScalarPrediction row;
  row.value = 100.0;
  row.H(kPe) = -6.0;
  row.H(kPn) = 1.5;
  ScalarPrediction row_omega = row;
  row_omega.variance = 3.0;
  RowNoise one;
  one.sigma = 1.0;
  RowNoise two;
  two.sigma = 2.0;
  const RowOutcome a = with_omega.update(row_omega, 104.0, one);
  const RowOutcome b = plain.update(row, 104.0, two);
  ASSERT_TRUE(a.applied);
  ASSERT_TRUE(b.applied);
  EXPECT_NEAR(a.nis, b.nis, 1e-12);
  EXPECT_TRUE(with_omega.state().isApprox(plain.state(), 1e-12));
  EXPECT_TRUE(with_omega.covariance().isApprox(plain.covariance(), 1e-12));
}

}  // namespace
}  // namespace tagnav::estimators::tight
