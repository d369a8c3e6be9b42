// tight's road-offset inequality by truncation (tight::truncation_row, TightOptions::
// RoadConstraint::truncated): the row's Kalman update gives the truncated Gaussian's moments,
// computed here by quadrature.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>

#include "tagnav/estimators/tight_model.hpp"

namespace tagnav::estimators::tight {
namespace {

struct Moments {
  double mean = 0.0;
  double variance = 0.0;
};

// Mean and variance of N(m, s²) restricted to [−limit, limit], by Simpson's rule on 20 000
// intervals.
Moments truncated_by_quadrature(double m, double s, double limit) {
  constexpr int kIntervals = 20000;
  const double h = 2.0 * limit / kIntervals;
  double mass = 0.0, first = 0.0, second = 0.0;
  for (int i = 0; i <= kIntervals; ++i) {
    const double x = -limit + h * i;
    const double weight = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const double density = weight * std::exp(-0.5 * ((x - m) / s) * ((x - m) / s));
    mass += density;
    first += density * x;
    second += density * x * x;
  }
  const double mean = first / mass;
  return {mean, second / mass - mean * mean};
}

// The scalar Kalman update of N(m, s²) with measurement z and noise σ².
Moments updated(double m, double variance, const TruncationRow& row) {
  const double r = row.sigma * row.sigma;
  return {m + variance / (variance + r) * (row.z - m), variance * r / (variance + r)};
}

TEST(TruncationRow, ItsUpdateGivesTheTruncatedGaussiansMoments) {
  struct Case {
    double m, s, limit;
  };
  // Inside near the edge, on it, beyond it (the outage drive: 2.95 m, σ 0.46 m, limit 2.9 m),
  // far beyond, a wide Gaussian cut on both sides, and the lower side.
  for (const Case c : {Case{2.0, 0.46, 2.9}, Case{2.9, 0.3, 2.9}, Case{2.95, 0.46, 2.9},
                       Case{4.0, 0.3, 2.9}, Case{0.5, 3.0, 2.9}, Case{-2.6, 0.5, 2.9}}) {
    const std::optional<TruncationRow> row = truncation_row(c.m, c.s * c.s, c.limit);
    ASSERT_TRUE(row.has_value()) << c.m << " " << c.s;
    const Moments expected = truncated_by_quadrature(c.m, c.s, c.limit);
    const Moments got = updated(c.m, c.s * c.s, *row);
    EXPECT_NEAR(got.mean, expected.mean, 1e-7 * c.s) << c.m << " " << c.s;
    EXPECT_NEAR(got.variance, expected.variance, 1e-6 * c.s * c.s) << c.m << " " << c.s;
    // Truncation keeps the mean inside and never widens.
    EXPECT_LE(std::abs(got.mean), c.limit);
    EXPECT_LT(got.variance, c.s * c.s);
  }
  // The outage drive's case, in numbers: the mean pulled 0.40 m inside, σ 0.46 → 0.27 m (the
  // clamp row gave 2.90 m and 0.18 m).
  const Moments outage = updated(2.95, 0.46 * 0.46, *truncation_row(2.95, 0.46 * 0.46, 2.9));
  EXPECT_NEAR(outage.mean, 2.55, 0.01);
  EXPECT_NEAR(std::sqrt(outage.variance), 0.27, 0.01);
}

TEST(TruncationRow, IsMirrorSymmetricAndAbsentWhereItHasNoEffectOrNoDigits) {
  const std::optional<TruncationRow> upper = truncation_row(2.7, 0.09, 2.9);
  const std::optional<TruncationRow> lower = truncation_row(-2.7, 0.09, 2.9);
  ASSERT_TRUE(upper && lower);
  EXPECT_DOUBLE_EQ(lower->z, -upper->z);
  EXPECT_DOUBLE_EQ(lower->sigma, upper->sigma);
  // Both limits more than kTruncationSigmas away: no row.
  EXPECT_FALSE(truncation_row(0.0, 0.5 * 0.5, 2.9).has_value());
  EXPECT_FALSE(truncation_row(2.9 - 4.1 * 0.2, 0.2 * 0.2, 2.9).has_value());
  EXPECT_TRUE(truncation_row(2.9 - 3.9 * 0.2, 0.2 * 0.2, 2.9).has_value());
  // The mean 20 σ outside: too little mass inside for the moments (the caller clamps).
  EXPECT_FALSE(truncation_row(2.9 + 20 * 0.1, 0.01, 2.9).has_value());
  // Degenerate input.
  EXPECT_FALSE(truncation_row(std::nan(""), 0.1, 2.9).has_value());
  EXPECT_FALSE(truncation_row(1.0, 0.0, 2.9).has_value());
  EXPECT_FALSE(truncation_row(1.0, -1.0, 2.9).has_value());
}

}  // namespace
}  // namespace tagnav::estimators::tight
