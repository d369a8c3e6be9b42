#pragma once
/// \file
/// WGS-84 positions of a dataset in its ENU frame: the one conversion behind the lat,lon,h
/// columns of tags.csv and gnss.csv and the live stream's `gnss_wgs84` line
/// (docs/dataset-format.md). GeographicLib `LocalCartesian` about `dataset.yaml`'s `origin`
/// (geo::LocalFrame; round-trip error ~1e-9 m within tens of km of the origin).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "tagnav/geo/local_frame.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/plausibility.hpp"

namespace tagnav::io {

namespace plausibility {
/// WGS-84 latitude [deg] of tags.csv / gnss.csv / a gnss_wgs84 line.
inline constexpr FieldLimit kLatitude{"lat", -90.0, 90.0, "deg", "valid"};
/// WGS-84 longitude [deg].
inline constexpr FieldLimit kLongitude{"lon", -180.0, 180.0, "deg", "valid"};
/// Ellipsoidal height [m]: inside LocalCartesian's domain.
inline constexpr FieldLimit kGeodeticHeight{"h", -1e5, 1e5, "m"};
}  // namespace plausibility

/// The ENU frame about `meta.origin`. Throws tagnav::Error (field "origin") when the dataset
/// has no origin — the message says that `needed_by` (e.g. "gnss.csv gives lat,lon") needs
/// one — or when the origin is out of range.
[[nodiscard]] geo::LocalFrame origin_frame(const DatasetMeta& meta, std::string_view needed_by);

/// A position converted to ENU, or why it could not be.
struct EnuPosition {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< ENU [m] about the frame's origin
  std::string error;  ///< empty on success; else the message (its field: lat)
};

/// (latitude deg, longitude deg, height m), each within plausibility::kLatitude /
/// kLongitude / kGeodeticHeight, to ENU about `frame`; an error when the point lies more
/// than limits::kMaxAbsCoordinate_m from the origin in any axis.
[[nodiscard]] EnuPosition geodetic_to_enu(const geo::LocalFrame& frame,
                                          const Eigen::Vector3d& lat_lon_h);

/// A GNSS fix as GnssRecord::position: as geodetic_to_enu; a 2-D fix (no `height_m`) is
/// converted at the origin's height and returned with z = 0 (the record's "no height").
[[nodiscard]] EnuPosition gnss_fix_to_enu(const geo::LocalFrame& frame, double latitude_deg,
                                          double longitude_deg, std::optional<double> height_m);

}  // namespace tagnav::io
