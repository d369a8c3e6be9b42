#include "tagnav/ranging/calibration.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "ranging_test_data.hpp"
#include "tagnav/core/error.hpp"

namespace tagnav::ranging {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

TEST(SampleCsv, ReadsHeaderCommentsAndOptionalTagId) {
  std::istringstream in(
      "# Song lab\n\ntag_id, distance ,rssi\n3,0.5,200\n# mid\n4,1.5,180\n5,3,150\n");
  const SampleSet set = read_samples_csv(in, "s.csv");
  ASSERT_EQ(set.samples.size(), 3u);
  EXPECT_EQ(set.samples[1].distance, 1.5);
  EXPECT_EQ(set.samples[1].rssi, 180.0);
  EXPECT_EQ(set.samples[1].tag_id, 4u);
  EXPECT_EQ(set.samples[1].line, 6u);
}

TEST(SampleCsv, BadSamplesGiveClearErrors) {
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n2,nan\n3,-50\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("rssi"), HasSubstr("not a finite number")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n-2,-45\n3,-50\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("distance"), HasSubstr("> 0 m")));
  // Issue 15 "Why" 7: one rule for every model (0 and absurd distances), '+', BOM, 1e400.
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n0,-45\n3,-50\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("distance must be > 0 m")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n1e9,-45\n3,-50\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("<= 1000 m")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n2,-40\n2,-45\n2,-50\n"),
              AllOf(HasSubstr("s.csv:2"), HasSubstr("all 3 samples are at the same distance")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n2,-1e400\n3,-50\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("out of range for a double")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n2,++4\n3,-50\n"),
              HasSubstr("expected a number"));
  {
    std::istringstream in(
        "\xEF\xBB\xBF"
        "distance,rssi\n+1,-40\n2,-45\n3,+5\n");
    const SampleSet set = read_samples_csv(in, "bom.csv");
    ASSERT_EQ(set.samples.size(), 3u);
    EXPECT_EQ(set.samples[0].distance, 1.0);
    EXPECT_EQ(set.samples[2].rssi, 5.0);
  }
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n2,-45\n"),
              HasSubstr("need at least 3 samples to fit a ranging model, found 2"));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n2,-40\n3,-40\n"),
              AllOf(HasSubstr("rssi"), HasSubstr("same RSSI")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40\n2,x\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("expected a number, found 'x'")));
  EXPECT_THAT(testing::first_samples_error("distance,rssi\n1,-40,7\n"),
              AllOf(HasSubstr("s.csv:2"), HasSubstr("fields")));
  EXPECT_THAT(testing::first_samples_error("distance,power\n"),
              AllOf(HasSubstr("s.csv:1"), HasSubstr("power")));
  EXPECT_THAT(testing::first_samples_error("# only comments\n"), HasSubstr("no header"));
}

TEST(SampleCsv, WriteReadRoundTrip) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.0, 2.0, 1, 3);
  std::stringstream text;
  write_samples_csv(text, set.samples);
  const auto back = read_samples_csv(text, "rt");
  ASSERT_EQ(back.samples.size(), set.samples.size());
  for (std::size_t i = 0; i < set.samples.size(); ++i) {
    EXPECT_EQ(back.samples[i].rssi, set.samples[i].rssi);
    EXPECT_EQ(back.samples[i].distance, set.samples[i].distance);
  }
}

TEST(ErrorStats, MeanStdRmsAreConsistent) {
  const ErrorStats s = error_stats({1.0, -1.0, 3.0, 5.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(s.rms, 3.0);
  EXPECT_DOUBLE_EQ(s.max_abs, 5.0);
  EXPECT_NEAR(s.rms * s.rms, s.mean * s.mean + s.std * s.std, 1e-12);
}

TEST(CrossValidation, DeterministicForASeedAndNoBetterThanTraining) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.2, 3.0, 4, 6);
  const auto a = cross_validate(ModelKind::kLogDistance, set);
  const auto b = cross_validate(ModelKind::kLogDistance, set);
  EXPECT_EQ(a.distance_error.rms, b.distance_error.rms);
  EXPECT_EQ(a.distance_error.count, set.samples.size());
  const auto train = evaluate(*fit_log_distance(set).model, set.samples);
  EXPECT_GE(a.rssi_residual.rms, train.rssi_residual.rms);
  CrossValidationOptions cv;
  cv.folds = 1;
  EXPECT_THROW((void)cross_validate(ModelKind::kLogDistance, set, {}, cv), Error);
}

TEST(CompareModels, LssvmBeatsPropagationModelOnANonLogChannel) {
  // A channel the log-distance law cannot follow: a two-slope loss with a 12 dB step at 4 m
  // (a stand-in for multipath; the real channels are the simulator's job).
  auto channel = [](std::uint64_t seed) {
    auto set = testing::log_distance_samples(testing::song_distances(), -40.0, 2.0, 1.0, 4, seed);
    for (auto& s : set.samples) {
      if (s.distance > 4.0) s.rssi -= 12.0;
    }
    return set;
  };
  const auto results =
      compare_models(channel(1), channel(2), {ModelKind::kLogDistance, ModelKind::kLssvm},
                     testing::fast_options());
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[0].kind, ModelKind::kLogDistance);
  EXPECT_LT(results[1].test.distance_error.rms, 0.5 * results[0].test.distance_error.rms);
  EXPECT_LT(results[1].test.rssi_residual.std, results[0].test.rssi_residual.std);
}

TEST(FitLssvm, ExactModelIsTheFullSolveOnQuantisedRssi) {
  // Integer RSSI (as every reader reports it): 45 distances × 6 repeats = 270 samples with
  // far fewer distinct inputs. fit_lssvm solves S eq. (6) on the distinct inputs; the model
  // must be the one of the 270×270 system with the same (γ, σ), equal inputs merged.
  auto set = testing::log_distance_samples(testing::song_distances(), 150.0, 4.5, 3.0, 6, 8);
  for (auto& s : set.samples) s.rssi = std::round(s.rssi);
  const auto fit = fit_lssvm(set, testing::fast_options().lssvm);
  const LssvmParameters& p = fit.model->parameters();
  const auto n = static_cast<Eigen::Index>(set.samples.size());
  Eigen::VectorXd u(n), y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    u[k] = (set.samples[static_cast<std::size_t>(k)].rssi - p.rssi_mean) / p.rssi_scale;
    y[k] = set.samples[static_cast<std::size_t>(k)].distance;
  }
  const lssvm::Solution full =
      lssvm::solve(lssvm::kernel_matrix(u, u, p.kernel_sigma), y, fit.summary.gamma);
  ASSERT_TRUE(full.ok);
  std::vector<std::pair<double, double>> centre_alpha;
  for (Eigen::Index k = 0; k < n; ++k) centre_alpha.emplace_back(u[k], full.alpha[k]);
  std::sort(centre_alpha.begin(), centre_alpha.end());
  std::vector<double> centres, coefficients;
  for (const auto& [c, a] : centre_alpha) {
    if (!centres.empty() && centres.back() == c) {
      coefficients.back() += a;
    } else {
      centres.push_back(c);
      coefficients.push_back(a);
    }
  }
  ASSERT_EQ(p.centres, centres);
  ASSERT_LT(centres.size(), set.samples.size() / 2);
  // With the γ the search picks here the coefficients are O(10³) m with opposite signs
  // (cond(Ω + I/γ) ≤ 1 + Nγ); the two solves agree to ~1e-11 of the largest (measured 2e-11).
  constexpr double kSameModelRelTol = 1e-9;
  double largest = std::abs(full.bias);
  for (const double c : coefficients) largest = std::max(largest, std::abs(c));
  for (std::size_t j = 0; j < centres.size(); ++j) {
    EXPECT_NEAR(p.coefficients[j], coefficients[j], kSameModelRelTol * largest) << "centre " << j;
  }
  EXPECT_NEAR(p.bias, full.bias, kSameModelRelTol * largest);
}

TEST(ModelKindNames, RoundTrip) {
  for (const auto kind : {ModelKind::kFreeSpace, ModelKind::kLogDistance, ModelKind::kLssvm,
                          ModelKind::kLssvmFixedSize}) {
    EXPECT_EQ(parse_model_kind(to_string(kind)), kind);
  }
  EXPECT_THROW((void)parse_model_kind("svm"), Error);
}

}  // namespace
}  // namespace tagnav::ranging
