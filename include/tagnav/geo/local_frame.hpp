#pragma once
/// \file
/// Geodetic (WGS-84 latitude, longitude, ellipsoidal height) <-> local ENU, through
/// GeographicLib::LocalCartesian (exact ellipsoidal transformation, round-trip error
/// ~1e-9 m within tens of km of the origin). Never a flat-earth approximation.

#include <Eigen/Core>
#include <memory>

namespace tagnav::geo {

class LocalFrame {
 public:
  /// Origin of the ENU frame. latitude in [-90, 90] deg, longitude in [-180, 180] deg,
  /// height in m; throws tagnav::Error when out of range or not finite.
  LocalFrame(double latitude_deg, double longitude_deg, double height_m);
  ~LocalFrame();
  LocalFrame(const LocalFrame&);
  LocalFrame& operator=(const LocalFrame&);

  /// (lat deg, lon deg, h m) -> ENU [m].
  [[nodiscard]] Eigen::Vector3d to_enu(const Eigen::Vector3d& lat_lon_h) const;
  /// ENU [m] -> (lat deg, lon deg, h m).
  [[nodiscard]] Eigen::Vector3d to_geodetic(const Eigen::Vector3d& p_enu) const;

  [[nodiscard]] double latitude_deg() const noexcept { return latitude_deg_; }
  [[nodiscard]] double longitude_deg() const noexcept { return longitude_deg_; }
  [[nodiscard]] double height_m() const noexcept { return height_m_; }

 private:
  double latitude_deg_, longitude_deg_, height_m_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tagnav::geo
