#include "tagnav/math/chi_square.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tagnav::math {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
constexpr int kMaxSeriesTerms = 10000;  // series converges in O(sqrt(a)) terms for x < a + 1

// P(a, x) by its power series, for x < a + 1 ([NumericalRecipes07] eq. 6.2.5).
double gamma_p_series(double a, double x) {
  double term = 1.0 / a;
  double sum = term;
  for (int n = 1; n < kMaxSeriesTerms; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * kEpsilon) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Q(a, x) by the modified Lentz continued fraction, for x >= a + 1 ([NumericalRecipes07]
// eq. 6.2.7).
double gamma_q_continued_fraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < kMaxSeriesTerms; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEpsilon) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

double chi_square_pdf(double x, double dof) {
  if (x <= 0.0) return 0.0;
  const double a = 0.5 * dof;
  return std::exp((a - 1.0) * std::log(x) - 0.5 * x - a * std::log(2.0) - std::lgamma(a));
}

// Standard normal quantile for the Wilson–Hilferty start only (Acklam's rational
// approximation, relative error < 1.2e-9 — plenty for a starting value).
double normal_quantile_approx(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  if (p < kLow) {
    const double q = std::sqrt(-2.0 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  if (p > 1.0 - kLow) return -normal_quantile_approx(1.0 - p);
  const double q = p - 0.5;
  const double r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

}  // namespace

double regularised_gamma_p(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0) || !std::isfinite(a)) return kNaN;
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  if (x < a + 1.0) return gamma_p_series(a, x);
  return 1.0 - gamma_q_continued_fraction(a, x);
}

double regularised_gamma_q(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0) || !std::isfinite(a)) return kNaN;
  if (x == 0.0) return 1.0;
  if (std::isinf(x)) return 0.0;
  if (x < a + 1.0) return 1.0 - gamma_p_series(a, x);
  return gamma_q_continued_fraction(a, x);
}

double chi_square_cdf(double x, double dof) {
  if (!(dof > 0.0)) return kNaN;
  if (std::isnan(x)) return kNaN;
  if (x <= 0.0) return 0.0;
  return regularised_gamma_p(0.5 * dof, 0.5 * x);
}

double chi_square_quantile(double p, double dof) {
  if (!(dof > 0.0) || !std::isfinite(dof) || !(p >= 0.0) || !(p < 1.0)) return kNaN;
  if (p == 0.0) return 0.0;
  // Residual on the tail that keeps relative accuracy: P below the median, Q above.
  const bool upper = p > 0.5;
  const double target = upper ? 1.0 - p : p;
  auto residual = [&](double x) {
    return upper ? regularised_gamma_q(0.5 * dof, 0.5 * x) - target
                 : regularised_gamma_p(0.5 * dof, 0.5 * x) - target;
  };
  // residual is increasing in x for the lower tail and decreasing for the upper one.
  const double sign = upper ? -1.0 : 1.0;

  // Wilson–Hilferty start: (X/k)^(1/3) is nearly normal with mean 1 - 2/(9k), var 2/(9k).
  const double h = 2.0 / (9.0 * dof);
  const double cube = 1.0 - h + normal_quantile_approx(p) * std::sqrt(h);
  double x = cube > 0.0 ? dof * cube * cube * cube : 0.5 * dof;

  // Bracket [lo, hi] with sign * residual(lo) <= 0 <= sign * residual(hi).
  double lo = 0.0;
  double hi = std::max(2.0 * x, dof + 10.0);
  while (sign * residual(hi) < 0.0) {
    lo = hi;
    hi *= 2.0;
  }
  if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);

  constexpr int kMaxIterations = 200;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    const double f = residual(x);
    if (f == 0.0) return x;
    if (sign * f < 0.0)
      lo = x;
    else
      hi = x;
    const double slope = sign * chi_square_pdf(x, dof);
    double next = (slope != 0.0) ? x - f / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket
    if (std::abs(next - x) <= 4.0 * kEpsilon * std::max(1.0, x) || hi - lo <= kEpsilon * hi) {
      return next;
    }
    x = next;
  }
  return x;
}

ChiSquareInterval chi_square_interval(double probability, double dof) {
  const double tail = 0.5 * (1.0 - probability);
  return {chi_square_quantile(tail, dof), chi_square_quantile(1.0 - tail, dof)};
}

}  // namespace tagnav::math
