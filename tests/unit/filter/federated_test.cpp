#include "tagnav/filter/federated.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <numbers>

namespace tagnav::filter {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRoundOff = 1e-12;  // 3x3 Cholesky solves on O(1) numbers

auto no_angles = [](int) { return false; };

TEST(FuseEstimates, EqualsTheInformationWeightedMeanOfTwoIndependentEstimates) {
  // Scalar case by hand: x = (x1/s1 + x2/s2) / (1/s1 + 1/s2), P = 1 / (1/s1 + 1/s2).
  const std::array<LocalEstimate<1>, 2> scalar = {LocalEstimate<1>{Vector<1>(2.0), Matrix<1>(4.0)},
                                                  LocalEstimate<1>{Vector<1>(5.0), Matrix<1>(1.0)}};
  const auto fused1 = fuse_estimates<1>(scalar, no_angles);
  ASSERT_TRUE(fused1.ok());
  EXPECT_NEAR(fused1.P(0, 0), 0.8, kRoundOff);
  EXPECT_NEAR(fused1.x(0), (2.0 / 4.0 + 5.0) * 0.8, kRoundOff);  // 4.4

  // Full covariances: compare with the textbook formula written with explicit inverses.
  Matrix<3> A, B;
  A << 2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5;
  B << 0.5, -0.1, 0.0, -0.1, 3.0, 0.4, 0.0, 0.4, 1.0;
  const Vector<3> xa(1.0, 2.0, 3.0), xb(1.5, 1.0, 2.0);
  const std::array<LocalEstimate<3>, 2> pair = {LocalEstimate<3>{xa, A}, LocalEstimate<3>{xb, B}};
  const auto fused = fuse_estimates<3>(pair, no_angles);
  ASSERT_TRUE(fused.ok());
  const Matrix<3> P_expected = (A.inverse() + B.inverse()).inverse();
  const Vector<3> x_expected = P_expected * (A.inverse() * xa + B.inverse() * xb);
  EXPECT_LT((fused.P - P_expected).cwiseAbs().maxCoeff(), kRoundOff);
  EXPECT_LT((fused.x - x_expected).cwiseAbs().maxCoeff(), kRoundOff);
  // Fusing never loses information: P_g <= each P_j.
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix<3>>(A - fused.P).eigenvalues().minCoeff(), 0.0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix<3>>(B - fused.P).eigenvalues().minCoeff(), 0.0);
}

TEST(FuseEstimates, FusesYawAcrossPlusMinusPi) {
  // Equal weights on pi - 0.1 and -pi + 0.1: the fused yaw is pi, not 0.
  const auto is_yaw = [](int i) { return i == 1; };
  const std::array<LocalEstimate<2>, 2> pair = {
      LocalEstimate<2>{Vector<2>(1.0, kPi - 0.1), Matrix<2>::Identity()},
      LocalEstimate<2>{Vector<2>(3.0, -kPi + 0.1), Matrix<2>::Identity()}};
  const auto fused = fuse_estimates<2>(pair, is_yaw);
  ASSERT_TRUE(fused.ok());
  EXPECT_NEAR(fused.x(0), 2.0, kRoundOff);
  EXPECT_NEAR(std::abs(fused.x(1)), kPi, 1e-12);
  // Unequal weights 1:3 -> pi - 0.1 + 0.75 * 0.2 = pi + 0.05 -> wraps to -pi + 0.05.
  const std::array<LocalEstimate<2>, 2> skewed = {
      LocalEstimate<2>{Vector<2>(1.0, kPi - 0.1), Matrix<2>::Identity() * 3.0},
      LocalEstimate<2>{Vector<2>(3.0, -kPi + 0.1), Matrix<2>::Identity()}};
  EXPECT_NEAR(fuse_estimates<2>(skewed, is_yaw).x(1), -kPi + 0.05, 1e-12);
}

TEST(FuseEstimates, ReportsBadCovariances) {
  const std::array<LocalEstimate<1>, 2> bad = {LocalEstimate<1>{Vector<1>(0.0), Matrix<1>(-1.0)},
                                               LocalEstimate<1>{Vector<1>(0.0), Matrix<1>(1.0)}};
  EXPECT_EQ(fuse_estimates<1>(bad, no_angles).status, FusionStatus::kLocalNotPositiveDefinite);
  EXPECT_EQ(fuse_estimates<1>(std::span<const LocalEstimate<1>>{}, no_angles).status,
            FusionStatus::kEmpty);
}

TEST(InformationSharing, SplitsInformationSoThatFusionRestoresIt) {
  // Giving P_g / beta_j to each filter and fusing again returns P_g (S eq. 34-36, beta_m = 0).
  Matrix<2> Pg;
  Pg << 2.0, 0.5, 0.5, 1.0;
  const std::array<double, 2> betas = {0.05, 0.95};
  ASSERT_TRUE(InformationSharing::valid(betas));
  EXPECT_FALSE(InformationSharing::valid(std::array<double, 2>{0.5, 0.6}));
  EXPECT_FALSE(InformationSharing::valid(std::array<double, 2>{0.0, 1.0}));
  const Vector<2> xg(1.0, -1.0);
  const std::array<LocalEstimate<2>, 2> shared = {
      LocalEstimate<2>{xg, InformationSharing::local_covariance<2>(Pg, betas[0])},
      LocalEstimate<2>{xg, InformationSharing::local_covariance<2>(Pg, betas[1])}};
  const auto fused = fuse_estimates<2>(shared, no_angles);
  EXPECT_LT((fused.P - Pg).cwiseAbs().maxCoeff(), kRoundOff);
  EXPECT_LT((fused.x - xg).cwiseAbs().maxCoeff(), kRoundOff);
  EXPECT_DOUBLE_EQ(InformationSharing::process_noise_scale(0.05), 20.0);
}

}  // namespace
}  // namespace tagnav::filter
