// Filter invariants as one reusable check run over the EKF and the UKF (STYLE.md Tests):
// P stays symmetric positive-definite after every step, dt = 0 predict is the identity, an
// update with a huge R leaves x unchanged, and nothing ever becomes NaN.
#include <gtest/gtest.h>

#include <random>

#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/ukf.hpp"
#include "tagnav/math/covariance.hpp"
#include "unit/filter/test_models.hpp"

namespace tagnav::filter {
namespace {

using testing::RangeAndHeading;
using testing::Unicycle;

template <typename Filter>
class FilterInvariants : public ::testing::Test {
 protected:
  Filter make() const {
    return Filter(Unicycle{}, Vector<3>(2.0, 1.0, 0.5), Vector<3>(1.0, 1.0, 0.1).asDiagonal());
  }
};

using Filters = ::testing::Types<Ekf<Unicycle>, Ukf<Unicycle>>;
TYPED_TEST_SUITE(FilterInvariants, Filters);

TYPED_TEST(FilterInvariants, CovarianceStaysSymmetricPositiveDefinite) {
  auto filter = this->make();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  const RangeAndHeading beacons[] = {RangeAndHeading{Eigen::Vector2d(10.0, 0.0)},
                                     RangeAndHeading{Eigen::Vector2d(0.0, 10.0)}};
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(filter.predict(Eigen::Vector2d(3.0, 0.2), 0.05).ok());
    if (k % 5 == 0) {
      const auto& sensor = beacons[(k / 5) % 2];
      Eigen::VectorXd z = sensor.predict(filter.state());
      z(0) += 0.5 * noise(rng);
      z(1) += 0.05 * noise(rng);
      ASSERT_TRUE(filter.update(sensor, z).applied());
    }
    ASSERT_TRUE(filter.state().allFinite());
    ASSERT_EQ(math::check_covariance(filter.covariance(), 0.0), math::CovarianceStatus::kOk) << k;
    ASSERT_LE(std::abs(filter.state()(2)), std::numbers::pi);
  }
}

TYPED_TEST(FilterInvariants, ZeroDtPredictIsTheIdentity) {
  auto filter = this->make();
  const auto x = filter.state();
  const auto P = filter.covariance();
  ASSERT_TRUE(filter.predict(Eigen::Vector2d(5.0, 1.0), 0.0).ok());
  EXPECT_EQ(filter.state(), x);
  EXPECT_EQ(filter.covariance(), P);
}

TYPED_TEST(FilterInvariants, HugeMeasurementNoiseLeavesStateUnchanged) {
  auto filter = this->make();
  const auto x = filter.state();
  RangeAndHeading sensor;
  sensor.range_sigma = 1e12;
  sensor.heading_sigma = 1e12;
  // A reading far from the prediction: with sigma 1e12 its weight is ~1e-24.
  ASSERT_TRUE(filter.update(sensor, Eigen::Vector2d(100.0, -2.0)).applied());
  EXPECT_LT((filter.state() - x).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_LT((filter.covariance() - this->make().covariance()).cwiseAbs().maxCoeff(), 1e-18);
}

}  // namespace
}  // namespace tagnav::filter
