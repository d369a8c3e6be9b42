// filter::cos_sin against the library's std::cos / std::sin: within one ulp everywhere on its
// own range (random arguments, the neighbourhood of every multiple of π/2 where one of the two
// cancels), the library's values outside it, signed zero and non-finite arguments.

#include "tagnav/filter/cos_sin.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>

namespace tagnav::filter {
namespace {

// Distance in units in the last place between two finite doubles of the same sign (or ±0).
std::int64_t ulps_apart(double a, double b) {
  const auto ordered = [](double v) {
    const auto bits = std::bit_cast<std::int64_t>(v);
    return bits < 0 ? std::numeric_limits<std::int64_t>::min() - bits : bits;
  };
  const std::int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

// Both results within this of the library's (which is correctly rounded or nearly so): the
// polynomial and the reduction each leave under half an ulp.
constexpr std::int64_t kMaxUlps = 1;

void expect_close_to_library(double x) {
  const CosSin cs = cos_sin(x);
  EXPECT_LE(ulps_apart(cs.c, std::cos(x)), kMaxUlps) << "cos of " << x;
  EXPECT_LE(ulps_apart(cs.s, std::sin(x)), kMaxUlps) << "sin of " << x;
}

TEST(CosSin, WithinOneUlpOfTheLibraryOnRandomArguments) {
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> angle(-kCosSinDirectRangeRad, kCosSinDirectRangeRad);
  std::uniform_real_distribution<double> exponent(-30.0, 0.0);
  for (int i = 0; i < 100000; ++i) {
    const double x = angle(random);
    expect_close_to_library(x);
    expect_close_to_library(x * std::pow(10.0, exponent(random)));  // small angles too
  }
}

TEST(CosSin, WithinOneUlpNearEveryMultipleOfHalfPi) {
  // There the reduced argument cancels to ~1e-16 and cos or sin is that small: the three-part
  // π/2 must keep it accurate relative to itself.
  for (int k = -5; k <= 5; ++k) {
    double x = k * (std::numbers::pi / 2.0);
    for (int step = 0; step < 1000; ++step) x = std::nextafter(x, -100.0);
    for (int step = 0; step < 2000; ++step) {
      if (std::abs(x) <= kCosSinDirectRangeRad) expect_close_to_library(x);
      x = std::nextafter(x, 100.0);
    }
  }
}

TEST(CosSin, SignedZeroRangeEdgesAndNonFinite) {
  EXPECT_EQ(cos_sin(0.0).c, 1.0);
  EXPECT_FALSE(std::signbit(cos_sin(0.0).s));
  EXPECT_TRUE(std::signbit(cos_sin(-0.0).s));  // sin(−0) = −0, as std::sin
  for (const double x : {kCosSinDirectRangeRad, -kCosSinDirectRangeRad, 8.5, -1e6, 1e300}) {
    expect_close_to_library(x);
  }
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(cos_sin(inf).c));
  EXPECT_TRUE(std::isnan(cos_sin(-inf).s));
  EXPECT_TRUE(std::isnan(cos_sin(std::numeric_limits<double>::quiet_NaN()).c));
}

}  // namespace
}  // namespace tagnav::filter
