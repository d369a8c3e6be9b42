#include "tagnav/math/covariance.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <limits>

namespace tagnav::math {
namespace {

TEST(Symmetrise, AveragesOffDiagonalTerms) {
  Eigen::Matrix2d P;
  P << 2.0, 1.0, 0.5, 3.0;
  symmetrise(P);
  EXPECT_DOUBLE_EQ(P(0, 1), 0.75);
  EXPECT_DOUBLE_EQ(P(1, 0), 0.75);
  EXPECT_DOUBLE_EQ(P(0, 0), 2.0);
  EXPECT_TRUE(is_symmetric(P, 0.0));
}

TEST(CheckCovariance, ClassifiesMatrices) {
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  EXPECT_EQ(check_covariance(P), CovarianceStatus::kOk);

  Eigen::Matrix3d asymmetric = P;
  asymmetric(0, 2) = 0.1;
  EXPECT_EQ(check_covariance(asymmetric), CovarianceStatus::kNotSymmetric);

  Eigen::Matrix3d indefinite = P;
  indefinite(1, 1) = -1.0;
  EXPECT_EQ(check_covariance(indefinite), CovarianceStatus::kNotPositiveDefinite);

  Eigen::Matrix3d singular = Eigen::Matrix3d::Zero();
  singular(0, 0) = 1.0;
  EXPECT_EQ(check_covariance(singular), CovarianceStatus::kNotPositiveDefinite);

  Eigen::Matrix3d nan = P;
  nan(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(check_covariance(nan), CovarianceStatus::kNotFinite);

  Eigen::MatrixXd dynamic = Eigen::MatrixXd::Identity(4, 4) * 2.0;
  EXPECT_TRUE(is_symmetric_positive_definite(dynamic));
  EXPECT_STREQ(to_string(CovarianceStatus::kNotPositiveDefinite), "not positive-definite");
}

TEST(MahalanobisSquared, SolvesInsteadOfInverting) {
  Eigen::Matrix2d S;
  S << 4.0, 0.0, 0.0, 9.0;
  const Eigen::Vector2d r(2.0, 3.0);
  EXPECT_NEAR(mahalanobis_squared(S, r), 2.0, 1e-15);  // 4/4 + 9/9
  const Eigen::LLT<Eigen::Matrix2d> llt(S);
  EXPECT_NEAR(mahalanobis_squared(llt, r), 2.0, 1e-15);
  EXPECT_TRUE(std::isnan(mahalanobis_squared(Eigen::Matrix2d(-S), r)));
}

}  // namespace
}  // namespace tagnav::math
