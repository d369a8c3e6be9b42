// The Fisher information of one RSSI reading (docs/bound.md "Information per reading").
#include "tagnav/bound/rssi_density.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace tagnav::bound {
namespace {

// Tabulation on a 0.02 dB grid with trapezoid sums: ~1e-5 relative on smooth densities.
constexpr double kGridTolerance = 1e-4;

sim::ChannelOptions gaussian_channel(double sigma_db) {
  sim::ChannelOptions c;
  c.shadowing_sigma_db = sigma_db;
  c.r1_spread_db = 0.0;
  c.fading = sim::FadingModel::kNone;
  c.quantisation_step = 0.0;
  c.outlier_probability = 0.0;
  return c;
}

TEST(RssiNoiseDensity, GaussianGivesInverseVariance) {
  for (const double sigma : {0.5, 2.0, 6.0}) {
    const auto info = reading_information(gaussian_channel(sigma), false);
    EXPECT_NEAR(info.fisher_per_db2 * sigma * sigma, 1.0, kGridTolerance) << sigma;
    EXPECT_NEAR(info.sigma_eq_db, sigma, kGridTolerance * sigma);
    EXPECT_DOUBLE_EQ(info.gaussian_sigma_db, sigma);
  }
}

TEST(RssiNoiseDensity, TagSpreadAddsUnlessR1Known) {
  sim::ChannelOptions c = gaussian_channel(2.0);
  c.r1_spread_db = 1.5;
  EXPECT_NEAR(reading_information(c, false).sigma_eq_db, 2.5, kGridTolerance * 2.5);
  EXPECT_NEAR(reading_information(c, true).sigma_eq_db, 2.0, kGridTolerance * 2.0);
}

TEST(RssiNoiseDensity, QuantisedGaussianMatchesClosedForm) {
  // Quantised N(μ, σ^2) with step Δ: P_k = Φ((b - μ)/σ) - Φ((a - μ)/σ), so
  // J(μ) = Σ_k (φ(a) - φ(b))^2 / (σ^2 P_k); the reading's J_eq is its mean over μ in a step.
  const double sigma = 0.8, step = 1.0;
  sim::ChannelOptions c = gaussian_channel(sigma);
  c.quantisation_step = step;
  const double j = reading_information(c, false).fisher_per_db2;
  auto Phi = [](double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); };
  auto phi = [](double x) { return std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi); };
  constexpr int kOffsets = 2000;
  double expected = 0.0;
  for (int m = 0; m < kOffsets; ++m) {
    const double mu = step * (m + 0.5) / kOffsets;
    double jm = 0.0;
    for (int k = -20; k <= 20; ++k) {
      const double a = (k * step - 0.5 * step - mu) / sigma;
      const double b = (k * step + 0.5 * step - mu) / sigma;
      const double p = Phi(b) - Phi(a);
      if (p > 1e-300) jm += (phi(a) - phi(b)) * (phi(a) - phi(b)) / (sigma * sigma * p);
    }
    expected += jm / kOffsets;
  }
  // 32 offsets in the library against 2000 here: the mean of a smooth periodic function.
  EXPECT_NEAR(j / expected, 1.0, 2e-3);
  EXPECT_LT(j, 1.0 / (sigma * sigma));  // quantisation loses information
}

TEST(RssiNoiseDensity, OutliersAndFadingLoseInformation) {
  const double sigma = 2.0;
  const double gaussian = 1.0 / (sigma * sigma);
  sim::ChannelOptions outliers = gaussian_channel(sigma);
  outliers.outlier_probability = 0.15;
  outliers.outlier_sigma_db = 12.0;
  const double j_out = reading_information(outliers, false).fisher_per_db2;
  // Fisher information is convex in the density: J(mixture) <= Σ w_i J_i.
  const double j_wide = 1.0 / (sigma * sigma + 144.0);
  EXPECT_LT(j_out, gaussian);
  EXPECT_LE(j_out, 0.85 * gaussian + 0.15 * j_wide);
  EXPECT_GT(j_out, 0.5 * gaussian);  // the clean part still dominates

  sim::ChannelOptions rician = gaussian_channel(sigma);
  rician.fading = sim::FadingModel::kRician;
  rician.rician_k_db = 6.0;
  EXPECT_LT(reading_information(rician, false).fisher_per_db2, gaussian);
  sim::ChannelOptions rayleigh = rician;
  rayleigh.fading = sim::FadingModel::kRayleigh;
  EXPECT_LT(reading_information(rayleigh, false).fisher_per_db2,
            reading_information(rician, false).fisher_per_db2);
}

TEST(RssiNoiseDensity, StrongRicianTendsToGaussian) {
  // K = 40 dB: the log-power spread is 10/ln10 * sqrt(2/K) = 0.061 dB, variances add.
  sim::ChannelOptions c = gaussian_channel(1.0);
  c.fading = sim::FadingModel::kRician;
  c.rician_k_db = 40.0;
  const double spread = 10.0 / std::numbers::ln10 * std::sqrt(2.0 / 1e4);
  EXPECT_NEAR(reading_information(c, false).sigma_eq_db, std::hypot(1.0, spread), 1e-3);
}

TEST(RssiNoiseDensity, ScoreOfSimulatorNoiseHasZeroMeanAndVarianceJ) {
  // Samples drawn as the simulator draws them (Gaussian shadowing + Rician fading via
  // sim::fading_gain_db + outliers + rounding to the step), scored with the tabulated
  // likelihood by central differences in μ: E[score] = 0 and E[score^2] = J_eq when the
  // tabulated density is the simulator's. Fixed seed.
  sim::ChannelOptions c = gaussian_channel(2.0);
  c.fading = sim::FadingModel::kRician;
  c.rician_k_db = 6.0;
  c.outlier_probability = 0.1;
  c.outlier_sigma_db = 10.0;
  c.outlier_offset_db = 8.0;  // reflections that add power (sim: outlier_offset_db)
  c.quantisation_step = 1.0;
  const RssiNoiseDensity density(c, true);
  std::mt19937_64 random(20261217);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  constexpr int kSamples = 40000;
  constexpr double kMuStep = 1e-3;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double mu = -70.0 + uniform(random);  // μ anywhere within a step
    double value = mu + c.shadowing_sigma_db * normal(random);
    const double x = normal(random), y = normal(random);
    value += sim::fading_gain_db(c, x, y);
    if (uniform(random) < c.outlier_probability) {
      value += c.outlier_offset_db + c.outlier_sigma_db * normal(random);
    }
    const double reading = std::round(value);
    const double score = (std::log(density.likelihood(reading, mu + kMuStep)) -
                          std::log(density.likelihood(reading, mu - kMuStep))) /
                         (2.0 * kMuStep);
    sum += score;
    sum2 += score * score;
  }
  const double j = density.information().fisher_per_db2;
  const double mean = sum / kSamples;
  const double mean_square = sum2 / kSamples;
  // Monte-Carlo error: sd(score) / sqrt(N) = sqrt(J / N) for the mean; a heavier-tailed
  // score^2 for the second moment, ~3 % at N = 40000 (4 sigma bounds below).
  EXPECT_LT(std::abs(mean), 4.0 * std::sqrt(j / kSamples));
  EXPECT_NEAR(mean_square / j, 1.0, 0.06);
}

}  // namespace
}  // namespace tagnav::bound
