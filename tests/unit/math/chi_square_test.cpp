#include "tagnav/math/chi_square.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace tagnav::math {
namespace {

// Reference quantiles to 16 significant digits, computed independently with mpmath at 30
// digits (root of the regularised incomplete gamma, mpmath.gammainc); they agree with the
// printed tables (NIST/SEMATECH e-Handbook §1.3.6.7.4) to the tables' 3 decimals. The
// implementation is accurate to a few ulps; 1e-10 relative leaves a wide margin over that.
constexpr double kRelTol = 1e-10;

struct Reference {
  double p;
  double dof;
  double quantile;
};

TEST(ChiSquareQuantile, MatchesPublishedTables) {
  const Reference table[] = {
      {0.95, 1, 3.841458820694124},   {0.99, 1, 6.634896601021214},
      {0.95, 2, 5.991464547107979},   {0.95, 3, 7.814727903251178},
      {0.99, 5, 15.08627246938899},   {0.025, 10, 3.246972780236841},
      {0.975, 10, 20.48317735080739}, {0.05, 4, 0.7107230213973241},
      {0.999, 2, 13.81551055796427},  {0.5, 7, 6.345811195521526},
      {0.95, 100, 124.3421134040041}, {0.01, 1, 0.0001570878579097206},
  };
  for (const auto& row : table) {
    EXPECT_NEAR(chi_square_quantile(row.p, row.dof), row.quantile, kRelTol * row.quantile)
        << "p=" << row.p << " dof=" << row.dof;
  }
}

TEST(ChiSquareQuantile, TwoDofHasClosedForm) {
  // chi2(2) is exponential with mean 2: quantile = -2 ln(1 - p).
  for (double p : {1e-6, 0.1, 0.5, 0.9, 0.99, 0.999999}) {
    const double expected = -2.0 * std::log1p(-p);
    EXPECT_NEAR(chi_square_quantile(p, 2.0), expected, kRelTol * expected) << p;
  }
}

TEST(ChiSquareQuantile, InvertsTheCdf) {
  for (double dof : {1.0, 2.0, 3.0, 5.0, 9.0, 20.0, 60.0}) {
    for (double p : {0.001, 0.05, 0.3, 0.5, 0.7, 0.95, 0.9999}) {
      const double x = chi_square_quantile(p, dof);
      EXPECT_NEAR(chi_square_cdf(x, dof), p, 1e-12) << "dof=" << dof << " p=" << p;
    }
  }
}

TEST(ChiSquareCdf, OneDofIsTwoSidedNormal) {
  // P(chi2(1) <= z^2) = erf(z / sqrt(2)).
  for (double z : {0.1, 1.0, 1.959963984540054, 3.0}) {
    EXPECT_NEAR(chi_square_cdf(z * z, 1.0), std::erf(z / std::sqrt(2.0)), 1e-14) << z;
  }
}

TEST(ChiSquare, RejectsOutOfRangeArguments) {
  EXPECT_TRUE(std::isnan(chi_square_quantile(1.0, 2.0)));
  EXPECT_TRUE(std::isnan(chi_square_quantile(-0.1, 2.0)));
  EXPECT_TRUE(std::isnan(chi_square_quantile(0.5, 0.0)));
  EXPECT_EQ(chi_square_quantile(0.0, 3.0), 0.0);
  EXPECT_EQ(chi_square_cdf(-1.0, 3.0), 0.0);
  EXPECT_TRUE(std::isnan(regularised_gamma_p(-1.0, 1.0)));
}

TEST(ChiSquareInterval, HasEqualTails) {
  const auto interval = chi_square_interval(0.95, 10.0);
  EXPECT_NEAR(interval.lower, 3.246972780236841, kRelTol * 3.25);
  EXPECT_NEAR(interval.upper, 20.48317735080739, kRelTol * 20.5);
}

}  // namespace
}  // namespace tagnav::math
