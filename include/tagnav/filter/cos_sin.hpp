#pragma once
/// \file
/// cos x and sin x together, inline, for the headings of the filters' models (issue 17: the
/// library sincos, an out-of-line call of ~20–40 ns, was 16 % of the EKF's reference step,
/// two calls per step). Within 1 ulp of std::cos / std::sin (tests/unit/filter/
/// cos_sin_test.cpp: every result of 10⁷ random arguments, and the quadrant boundaries),
/// so a filter on it differs from one on the library functions by round-off only.

#include <cmath>
#include <cstdint>
#include <cstring>

#include "tagnav/filter/detail.hpp"

namespace tagnav::filter {

/// cos x and sin x of one angle.
struct CosSin {
  double c = 1.0;
  double s = 0.0;
};

/// Largest |x| [rad] evaluated by cos_sin's own reduction; beyond it (and for NaN, ±inf)
/// cos_sin returns std::cos, std::sin. A wrapped heading, and every sigma point of one, is
/// far inside.
inline constexpr double kCosSinDirectRangeRad = 8.0;

/// cos x and sin x (radians). For |x| ≤ kCosSinDirectRangeRad: x = n π/2 + r with
/// n = round(2x/π) (|n| ≤ 5, |r| ≤ π/4 + ε) and π/2 in three parts, then the Taylor polynomials of
/// sin r (to r¹⁷) and cos r (to r¹⁸), whose first omitted terms are below 1e-19 on
/// |r| ≤ π/4, evaluated pairwise (Estrin) for a short dependency chain, and the quadrant's
/// signs and swap without a branch on n. cos r as 1 − r²/2 carries the rounding error of
/// 1 − r²/2 (the fdlibm trick), so both results are within 1 ulp.
[[nodiscard]] TAGNAV_FILTER_INLINE CosSin cos_sin(double x) {
  if (!(std::abs(x) <= kCosSinDirectRangeRad)) return {std::cos(x), std::sin(x)};
  if (x == 0.0) return {1.0, x};  // sin(±0) = ±0 (the polynomial would give +0 for −0)
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kHalfPiHigh = 1.57079632673412561417e+00;  // π/2, bits 1–33
  constexpr double kHalfPiMid = 6.07710050630396597660e-11;   // π/2, bits 34–66
  constexpr double kHalfPiLow = 2.02226624879595063154e-21;   // π/2 − the two above
  constexpr double kRoundShift = 6755399441055744.0;          // 1.5 · 2⁵²: round to integer
  const double shifted = x * kTwoOverPi + kRoundShift;
  const double n = shifted - kRoundShift;
  std::uint64_t bits = 0;
  std::memcpy(&bits, &shifted, sizeof bits);
  const unsigned quadrant = static_cast<unsigned>(bits) & 3U;  // n mod 4, also for n < 0
  // n · high and n · mid are exact (33 + 3 bits), x − n · high too (Sterbenz); near a
  // multiple of π/2, where r cancels, (x − n · high) − n · mid is exact as well, so r is
  // accurate relative to itself there (cos, sin near their zeros).
  const double r = ((x - n * kHalfPiHigh) - n * kHalfPiMid) - n * kHalfPiLow;
  const double z = r * r;
  const double z2 = z * z;
  const double z4 = z2 * z2;
  // sin r = r + r z (−1/3! + z/5! − z²/7! + …), cos r = 1 − z/2 + z² (1/4! − z/6! + …).
  const double sin_tail =
      ((-1.0 / 6.0 + z * (1.0 / 120.0)) + z2 * (-1.0 / 5040.0 + z * (1.0 / 362880.0))) +
      z4 * ((-1.0 / 39916800.0 + z * (1.0 / 6227020800.0)) +
            z2 * (-1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0)));
  const double cos_tail =
      ((1.0 / 24.0 + z * (-1.0 / 720.0)) + z2 * (1.0 / 40320.0 + z * (-1.0 / 3628800.0))) +
      z4 * ((1.0 / 479001600.0 + z * (-1.0 / 87178291200.0)) +
            z2 * (1.0 / 20922789888000.0 + z * (-1.0 / 6402373705728000.0)));
  const double sin_r = r + r * z * sin_tail;
  const double half_z = 0.5 * z;
  const double w = 1.0 - half_z;
  const double cos_r = w + (((1.0 - w) - half_z) + z2 * cos_tail);
  // Quadrant q: cos x = (cos r, −sin r, −cos r, sin r), sin x = (sin r, cos r, −sin r, −cos r).
  const bool odd = (quadrant & 1U) != 0U;
  const double c = odd ? sin_r : cos_r;
  const double s = odd ? cos_r : sin_r;
  const bool negate_c = quadrant == 1U || quadrant == 2U;
  const bool negate_s = quadrant >= 2U;
  return {negate_c ? -c : c, negate_s ? -s : s};
}

}  // namespace tagnav::filter
