// Covariance consistency of evaluate(): NEES and 95 % ellipse coverage (issue 15), on a
// hand-made case and a Monte-Carlo check with a known distribution.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>

#include "tagnav/eval/metrics.hpp"

namespace tagnav::eval {
namespace {

using estimators::Estimate;

std::vector<io::GroundTruthRecord> static_truth(double duration_s) {
  std::vector<io::GroundTruthRecord> truth;
  for (int k = 0; k <= static_cast<int>(duration_s * 10); ++k) {
    io::GroundTruthRecord record;
    record.t = k * 0.1;
    truth.push_back(record);
  }
  return truth;
}

TEST(Consistency, HandComputedNees) {
  // Error (3, 4) with P = diag(9, 16): NEES = 1 + 1 = 2; (0, 6) with P = diag(1, 4): 9 > 5.99.
  Estimate a;
  a.t = 1.0;
  a.position = Eigen::Vector3d(3.0, 4.0, 0.0);
  a.has_covariance = true;
  a.covariance = Eigen::Vector2d(9.0, 16.0).asDiagonal();
  Estimate b = a;
  b.t = 2.0;
  b.position = Eigen::Vector3d(0.0, 6.0, 0.0);
  b.covariance = Eigen::Vector2d(1.0, 4.0).asDiagonal();
  b.signals_used = 3;
  Estimate c = a;  // no covariance: not counted
  c.t = 3.0;
  c.has_covariance = false;
  Estimate d = a;  // not positive definite: counted as such
  d.t = 4.0;
  d.covariance << 1.0, 2.0, 2.0, 1.0;
  const Metrics m = evaluate({a, b, c, d}, static_truth(5.0), nullptr);
  constexpr double kTol = 1e-12;  // a 2x2 solve
  EXPECT_EQ(m.consistency.epochs, 2u);
  EXPECT_EQ(m.consistency.non_pd, 1u);
  EXPECT_NEAR(m.per_epoch[0].nees, 2.0, kTol);
  EXPECT_NEAR(m.per_epoch[1].nees, 9.0, kTol);
  EXPECT_NEAR(m.consistency.nees_mean, 5.5, kTol);
  EXPECT_DOUBLE_EQ(m.consistency.coverage_95, 0.5);
  EXPECT_EQ(m.epochs_without_signal, 3u);  // a, c, d used no RFID signal
}

TEST(Consistency, HonestCovarianceCoversNinetyFivePercent) {
  // Errors drawn from the reported covariance (correlated, anisotropic): coverage -> 0.95 and
  // mean NEES -> 2. 4000 epochs: binomial σ of the coverage = sqrt(0.95·0.05/4000) = 0.0034.
  constexpr int kEpochs = 4000;
  constexpr double kCoverageTol = 4 * 0.0034;  // 4 σ of the binomial share
  constexpr double kNeesTol = 4 * 2.0 / 63.2;  // 4 σ of the mean of χ²₂ (σ = 2, √4000 = 63.2)
  Eigen::Matrix2d P;
  P << 4.0, 1.5, 1.5, 1.0;
  const Eigen::Matrix2d L = P.llt().matrixL();
  std::mt19937_64 rng(15);
  std::normal_distribution<double> normal;
  std::vector<Estimate> estimates;
  for (int k = 0; k < kEpochs; ++k) {
    Estimate e;
    e.t = k * 0.01;
    e.position.head<2>() = L * Eigen::Vector2d(normal(rng), normal(rng));
    e.has_covariance = true;
    e.covariance = P;
    estimates.push_back(e);
  }
  const Metrics m = evaluate(estimates, static_truth(kEpochs * 0.01), nullptr);
  EXPECT_NEAR(m.consistency.coverage_95, 0.95, kCoverageTol);
  EXPECT_NEAR(m.consistency.nees_mean, 2.0, kNeesTol);
  // The same errors with a covariance 4x too small: overconfident, coverage far below 0.95.
  for (auto& e : estimates) e.covariance = P / 4.0;
  EXPECT_LT(evaluate(estimates, static_truth(kEpochs * 0.01), nullptr).consistency.coverage_95,
            0.6);
}

}  // namespace
}  // namespace tagnav::eval
