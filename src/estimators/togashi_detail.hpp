#pragma once
/// \file
/// Internal helpers shared by the files of the `togashi` estimator (src/estimators/togashi*.cpp);
/// not installed.

#include <Eigen/Core>
#include <cmath>

namespace tagnav::estimators::togashi::detail {

/// v rotated about the vertical by `yaw` [rad] (the horizontal part; z unchanged).
inline Eigen::Vector3d rotate_z(double yaw, const Eigen::Vector3d& v) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

}  // namespace tagnav::estimators::togashi::detail
