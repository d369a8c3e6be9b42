#include "tagnav/math/angles.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace tagnav::math {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;  // a few ulps of 2*pi

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle(0.0), 0.0, kTol);
  EXPECT_NEAR(wrap_angle(kPi), kPi, kTol);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, kTol);  // -pi is outside (-pi, pi]
  EXPECT_NEAR(wrap_angle(3.0 * kPi / 2.0), -kPi / 2.0, kTol);
  EXPECT_NEAR(wrap_angle(-7.0 * kPi), kPi, 1e-9);
  EXPECT_NEAR(wrap_angle(100.0), 100.0 - 16.0 * 2.0 * kPi, 1e-9);
}

TEST(AngleDifference, TakesTheShortWayAcrossPlusMinusPi) {
  EXPECT_NEAR(angle_difference(kPi - 0.1, -kPi + 0.1), -0.2, kTol);
  EXPECT_NEAR(angle_difference(-kPi + 0.1, kPi - 0.1), 0.2, kTol);
}

TEST(DegreeConversion, RoundTrips) {
  EXPECT_NEAR(rad_to_deg(deg_to_rad(123.456)), 123.456, kTol);
  EXPECT_NEAR(deg_to_rad(180.0), kPi, kTol);
}

}  // namespace
}  // namespace tagnav::math
