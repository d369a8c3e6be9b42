#include "tagnav/geo/local_frame.hpp"

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <string>

#include "tagnav/core/error.hpp"

namespace tagnav::geo {

struct LocalFrame::Impl {
  GeographicLib::LocalCartesian projection;
};

LocalFrame::LocalFrame(double latitude_deg, double longitude_deg, double height_m)
    : latitude_deg_(latitude_deg), longitude_deg_(longitude_deg), height_m_(height_m) {
  if (!std::isfinite(latitude_deg) || std::abs(latitude_deg) > 90.0) {
    throw Error(
        "", 0, "origin.latitude_deg",
        "must be a finite latitude in [-90, 90] degrees, got " + std::to_string(latitude_deg));
  }
  if (!std::isfinite(longitude_deg) || std::abs(longitude_deg) > 180.0) {
    throw Error(
        "", 0, "origin.longitude_deg",
        "must be a finite longitude in [-180, 180] degrees, got " + std::to_string(longitude_deg));
  }
  if (!std::isfinite(height_m)) throw Error("", 0, "origin.height_m", "must be finite");
  impl_ = std::make_unique<Impl>(
      Impl{GeographicLib::LocalCartesian(latitude_deg, longitude_deg, height_m)});
}

LocalFrame::~LocalFrame() = default;
LocalFrame::LocalFrame(const LocalFrame& other)
    : latitude_deg_(other.latitude_deg_),
      longitude_deg_(other.longitude_deg_),
      height_m_(other.height_m_),
      impl_(std::make_unique<Impl>(*other.impl_)) {}
LocalFrame& LocalFrame::operator=(const LocalFrame& other) {
  if (this != &other) {
    latitude_deg_ = other.latitude_deg_;
    longitude_deg_ = other.longitude_deg_;
    height_m_ = other.height_m_;
    impl_ = std::make_unique<Impl>(*other.impl_);
  }
  return *this;
}

Eigen::Vector3d LocalFrame::to_enu(const Eigen::Vector3d& lat_lon_h) const {
  Eigen::Vector3d enu;
  impl_->projection.Forward(lat_lon_h.x(), lat_lon_h.y(), lat_lon_h.z(), enu.x(), enu.y(), enu.z());
  return enu;
}

Eigen::Vector3d LocalFrame::to_geodetic(const Eigen::Vector3d& p_enu) const {
  Eigen::Vector3d llh;
  impl_->projection.Reverse(p_enu.x(), p_enu.y(), p_enu.z(), llh.x(), llh.y(), llh.z());
  return llh;
}

}  // namespace tagnav::geo
