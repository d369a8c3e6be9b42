#include "tagnav/ranging/lssvm_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "ranging_test_data.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::ranging {
namespace {

// Known smooth curve: noise-free log-distance data, d(r) = 10^((−40 − r)/22) on Song's grid
// (45 points, 0.1–9 m). An RBF interpolant of a smooth function on this grid resolves it to
// well under a centimetre; 2 cm (0.2 % of the 9 m span) is the stated accuracy.
constexpr double kSmoothFitTol = 0.02;

TEST(LssvmFit, MatchesKnownSmoothFunctionInsideTheRange) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.2, 0.0, 1, 1);
  const auto fit = fit_lssvm(set);
  const auto& model = *fit.model;
  EXPECT_EQ(fit.summary.samples, 45u);
  EXPECT_EQ(fit.summary.search_samples, 45u);
  const LogDistanceModel truth(-40.0, 2.2, 0.0);
  const double r_lo = truth.expected_rssi(9.0), r_hi = truth.expected_rssi(0.1);
  double worst = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double r = r_lo + (r_hi - r_lo) * i / 400.0;
    worst = std::max(worst, std::abs(model.distance(r) - truth.distance(r)));
  }
  EXPECT_LT(worst, kSmoothFitTol);
}

TEST(LssvmModel, ClampsInputsOutsideTheCalibratedRange) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.2, 1.0, 4, 2);
  const auto fit = fit_lssvm(set, testing::fast_options().lssvm);
  const auto& p = fit.model->parameters();
  EXPECT_FALSE(fit.model->in_calibrated_range(p.rssi_min - 1.0));
  EXPECT_TRUE(fit.model->in_calibrated_range(0.5 * (p.rssi_min + p.rssi_max)));
  EXPECT_EQ(fit.model->distance(p.rssi_min - 30.0), fit.model->distance(p.rssi_min));
  EXPECT_EQ(fit.model->distance(p.rssi_max + 30.0), fit.model->distance(p.rssi_max));
  for (const double r : {-1e300, 1e300, static_cast<double>(NAN)}) {
    const double d = fit.model->distance(r);
    EXPECT_TRUE(std::isfinite(d) && d > 0.0);
  }
}

TEST(LssvmModel, SigmaDistanceTracksNoiseByRange) {
  // Shadowing of 2 dB maps to a distance spread growing with d (d ln10 σ/(10 n)): the LOO
  // based σ_d must be larger at far (low-RSSI) bins than at near ones.
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.2, 2.0, 8, 4);
  const auto fit = fit_lssvm(set, testing::fast_options().lssvm);
  const auto& p = fit.model->parameters();
  ASSERT_GE(p.sigma_values.size(), 4u);
  EXPECT_GT(fit.model->sigma_distance(p.rssi_min), 3.0 * fit.model->sigma_distance(p.rssi_max));
}

TEST(LssvmModel, ExpectedRssiInvertsDistance) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.2, 0.0, 1, 1);
  const auto fit = fit_lssvm(set);
  for (const double d : {0.3, 1.0, 2.5, 6.0}) {
    EXPECT_NEAR(fit.model->distance(fit.model->expected_rssi(d)), d, 1e-3) << d;
  }
}

TEST(LssvmModel, RejectsInconsistentParameters) {
  LssvmParameters p;
  p.centres = {0.0, -1.0};
  p.coefficients = {1.0, 1.0};
  p.rssi_min = -80;
  p.rssi_max = -40;
  p.sigma_values = {1.0};
  EXPECT_THAT([&] { LssvmModel m(p); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr("ascending")));
}

TEST(FixedSizeFit, CloseToExactOnRawSamples) {
  // 45 distances × 12 packets with 3 dB shadowing: the fixed-size model on 540 samples
  // and the exact one agree to a small fraction of the noise (RMS distance error ≈ 0.5–1 m).
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.2, 3.0, 12, 8);
  const auto exact = fit_lssvm(set, testing::fast_options().lssvm);
  FixedSizeOptions options = testing::fast_options().fixed_size;
  options.prototypes = 60;
  const auto approx = fit_lssvm_fixed_size(set, options);
  EXPECT_EQ(approx.model->parameters().kind, "fixed-size");
  const auto se = evaluate(*exact.model, set.samples);
  const auto sa = evaluate(*approx.model, set.samples);
  EXPECT_NEAR(sa.distance_error.rms / se.distance_error.rms, 1.0, 0.02);
}

}  // namespace
}  // namespace tagnav::ranging
