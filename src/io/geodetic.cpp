#include "tagnav/io/geodetic.hpp"

#include "tagnav/core/error.hpp"
#include "tagnav/io/text_fields.hpp"

namespace tagnav::io {

geo::LocalFrame origin_frame(const DatasetMeta& meta, std::string_view needed_by) {
  if (!meta.origin) {
    throw Error("", 0, "origin",
                "missing: " + std::string(needed_by) + ", which needs a geodetic origin");
  }
  try {
    return geo::LocalFrame(meta.origin->latitude_deg, meta.origin->longitude_deg,
                           meta.origin->height_m);
  } catch (const Error& e) {
    throw Error("", 0, "origin", e.what());  // "origin.latitude_deg: ..." (LocalFrame's words)
  }
}

EnuPosition geodetic_to_enu(const geo::LocalFrame& frame, const Eigen::Vector3d& lat_lon_h) {
  EnuPosition out;
  out.position = frame.to_enu(lat_lon_h);
  if (out.position.cwiseAbs().maxCoeff() > limits::kMaxAbsCoordinate_m) {
    out.error = "position more than " + text::format_double(limits::kMaxAbsCoordinate_m) +
                " m from the dataset origin";
  }
  return out;
}

EnuPosition gnss_fix_to_enu(const geo::LocalFrame& frame, double latitude_deg, double longitude_deg,
                            std::optional<double> height_m) {
  // A 2-D fix is converted at the origin's height (docs/dataset-format.md: the horizontal
  // error of that is Δh · d / R).
  EnuPosition out = geodetic_to_enu(
      frame, Eigen::Vector3d(latitude_deg, longitude_deg, height_m.value_or(frame.height_m())));
  if (!height_m) out.position.z() = 0.0;
  return out;
}

}  // namespace tagnav::io
