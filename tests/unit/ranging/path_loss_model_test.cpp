#include "tagnav/ranging/path_loss_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "ranging_test_data.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::ranging {
namespace {

using ::testing::HasSubstr;

// Noise-free data: the centred normal equations lose only a few ulps over ~50 samples.
constexpr double kExactFitTol = 1e-9;

TEST(LogDistanceFit, NoiseFreeDataRecoversR1AndExponent) {
  for (const double n : {1.6, 2.0, 3.3}) {
    const auto set = testing::log_distance_samples(testing::song_distances(), -42.5, n, 0.0, 1, 1);
    const auto fit = fit_log_distance(set);
    EXPECT_NEAR(fit.model->r1(), -42.5, kExactFitTol);
    EXPECT_NEAR(fit.model->exponent(), n, kExactFitTol);
    EXPECT_NEAR(fit.model->sigma_rssi(), 0.0, kExactFitTol);
    const auto stats = evaluate(*fit.model, set.samples);
    EXPECT_LT(stats.distance_error.max_abs, kExactFitTol);
    EXPECT_LT(stats.rssi_residual.max_abs, kExactFitTol);
  }
}

TEST(LogDistanceFit, ShadowingSigmaEstimatedFromResiduals) {
  // 45 distances x 40 repeats with sigma = 4 dB: the estimate's relative standard error is
  // about 1/sqrt(2·1800) ≈ 1.7 %, so 6 % is a > 3-sigma band.
  const auto set = testing::log_distance_samples(testing::song_distances(), -50.0, 2.5, 4.0, 40, 7);
  const auto fit = fit_log_distance(set);
  EXPECT_NEAR(fit.model->sigma_rssi(), 4.0, 0.06 * 4.0);
  EXPECT_NEAR(fit.model->exponent(), 2.5, 0.1);
  EXPECT_NEAR(fit.model->r1(), -50.0, 0.5);
}

TEST(FreeSpace, ReproducesTogashiTableV) {
  // T Table V: r(1) = −70 dB; RSSI −110 … −70 dB → 100 … 1 m, and a +1 dB change.
  const FreeSpaceModel model(-70.0, 0.0);
  constexpr double kTableRounding = 0.006;  // table values are printed to 3 digits
  const double rssi[] = {-110, -100, -90, -80, -70};
  const double d0[] = {100, 31.6, 10, 3.16, 1.0};
  const double d1[] = {89.1, 28.2, 8.91, 2.82, 0.89};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(model.distance(rssi[i]) / d0[i], 1.0, kTableRounding) << rssi[i];
    EXPECT_NEAR(model.distance(rssi[i] + 1.0) / d1[i], 1.0, kTableRounding) << rssi[i];
  }
}

TEST(FreeSpace, FitsR1WithExponentTwoOrUsesFixedR1) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -61.0, 2.0, 0.0, 1, 1);
  EXPECT_NEAR(fit_free_space(set).model->r1(), -61.0, kExactFitTol);
  FreeSpaceOptions fixed;
  fixed.r1 = -60.0;
  const auto fit = fit_free_space(set, fixed);
  EXPECT_EQ(fit.model->r1(), -60.0);
  EXPECT_NEAR(fit.model->sigma_rssi(), 1.0, kExactFitTol);  // every residual is exactly −1 dB
}

TEST(LogDistanceModel, SigmaDistanceMatchesMonteCarloLogNormal) {
  // σ_d is the spread of the true distance given r; simulate r = r(d) + ε at one d and compare
  // the spread of distance(r) relative to d (same log-normal shape), 200k draws → < 1 %.
  const LogDistanceModel model(-40.0, 2.2, 6.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 6.0);
  const double d = 5.0;
  double sum = 0.0, sum2 = 0.0;
  constexpr int kDraws = 200000;
  for (int i = 0; i < kDraws; ++i) {
    const double ratio = model.distance(model.expected_rssi(d) + noise(rng)) / d;
    sum += ratio;
    sum2 += ratio * ratio;
  }
  const double mean = sum / kDraws;
  const double sd = std::sqrt(sum2 / kDraws - mean * mean);
  const double predicted = model.sigma_distance(model.expected_rssi(d)) / d;
  EXPECT_NEAR(sd / predicted, 1.0, 0.03);
}

TEST(LogDistanceModel, DistanceAlwaysFiniteAndPositive) {
  const LogDistanceModel model(-40.0, 2.0, 3.0);
  for (const double r :
       {-1e300, -500.0, 0.0, 500.0, 1e300, HUGE_VAL, -HUGE_VAL, static_cast<double>(NAN)}) {
    const double d = model.distance(r);
    EXPECT_TRUE(std::isfinite(d) && d > 0.0) << r;
    EXPECT_TRUE(std::isfinite(model.sigma_distance(r))) << r;
  }
}

TEST(LogDistanceFit, RejectsUnusableSamples) {
  auto set = testing::log_distance_samples({1.0, 2.0, 3.0}, -40.0, 2.0, 0.0, 1, 1);
  set.samples[1].distance = 0.0;
  EXPECT_THAT([&] { (void)fit_log_distance(set); },
              ::testing::ThrowsMessage<Error>(HasSubstr("distance must be > 0 m")));
  auto same = testing::log_distance_samples({2.0, 2.0, 2.0}, -40.0, 2.0, 0.0, 1, 1);
  same.samples[0].rssi = -41.0;
  EXPECT_THAT([&] { (void)fit_log_distance(same); },
              ::testing::ThrowsMessage<Error>(HasSubstr("same distance")));
  auto rising = testing::log_distance_samples({1.0, 2.0, 4.0}, -40.0, -2.0, 0.0, 1, 1);
  EXPECT_THAT([&] { (void)fit_log_distance(rising); },
              ::testing::ThrowsMessage<Error>(HasSubstr("does not fall")));
}

}  // namespace
}  // namespace tagnav::ranging
