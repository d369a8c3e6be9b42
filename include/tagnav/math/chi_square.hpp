#pragma once
/// \file
/// Chi-square distribution: CDF and quantiles for the gating and NEES/NIS bounds of the
/// filters (small degrees of freedom, 1 .. a few hundred).
///
/// Method: the chi-square CDF with k degrees of freedom is the regularised lower incomplete
/// gamma function P(k/2, x/2). P is evaluated by its power series for x < a + 1 and by the
/// Lentz continued fraction of the complement Q otherwise ([NumericalRecipes07] §6.2), both
/// accurate to a few ulps; the quantile inverts P (or Q, for p > 1/2, to keep relative
/// accuracy in the upper tail) by Newton's method safeguarded by bisection on a bracket, from
/// the Wilson–Hilferty starting value. The result matches published tables to 1e-10
/// relative (tests/unit/math/chi_square_test.cpp).
///
/// Why not a library: Debian's C++ packages offer this only in Boost.Math, which is not
/// installed on the build machines (libboost-dev absent) and is not a project dependency.

namespace tagnav::math {

/// Regularised lower incomplete gamma P(a, x) = γ(a, x)/Γ(a). a > 0, x >= 0; NaN otherwise.
[[nodiscard]] double regularised_gamma_p(double a, double x);
/// Regularised upper incomplete gamma Q(a, x) = 1 - P(a, x), accurate in the upper tail.
[[nodiscard]] double regularised_gamma_q(double a, double x);

/// CDF of the chi-square distribution with `dof` > 0 degrees of freedom at x >= 0.
[[nodiscard]] double chi_square_cdf(double x, double dof);

/// Quantile x with chi_square_cdf(x, dof) = p, for p in [0, 1) and dof > 0 (p = 0 -> 0).
/// Returns NaN for arguments out of range.
[[nodiscard]] double chi_square_quantile(double p, double dof);

/// Two-sided interval [lower, upper] holding `probability` of the chi-square(dof) mass with
/// equal tails: the classic NEES/NIS consistency bounds ([BarShalom01] §5.4). For an average
/// over N runs pass dof = N * dim and divide the bounds by N.
struct ChiSquareInterval {
  double lower = 0.0;
  double upper = 0.0;
};
[[nodiscard]] ChiSquareInterval chi_square_interval(double probability, double dof);

}  // namespace tagnav::math
