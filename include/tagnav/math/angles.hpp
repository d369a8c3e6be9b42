#pragma once
/// \file
/// Angle helpers. Yaw convention: from east, counter-clockwise, radians (docs/conventions.md).

#include <cmath>
#include <numbers>

namespace tagnav::math {

/// Wraps an angle to (-pi, pi]. Finite input required.
[[nodiscard]] inline double wrap_angle(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * std::numbers::pi);  // in [-pi, pi]
  if (wrapped <= -std::numbers::pi) wrapped += 2.0 * std::numbers::pi;
  return wrapped;
}

/// Smallest signed difference a - b, wrapped to (-pi, pi].
[[nodiscard]] inline double angle_difference(double a_rad, double b_rad) {
  return wrap_angle(a_rad - b_rad);
}

[[nodiscard]] constexpr double deg_to_rad(double degrees) {
  return degrees * std::numbers::pi / 180.0;
}
[[nodiscard]] constexpr double rad_to_deg(double radians) {
  return radians * 180.0 / std::numbers::pi;
}

}  // namespace tagnav::math
