#include "tagnav/estimators/tight_image.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators::tight {
namespace {

constexpr double kSpeedOfLight = 299792458.0;  // [m/s]
// Largest order accepted: (2 · order + 1)² rays per reading; 6 is 169 rays, beyond which the
// high-order images (|Γ|^7 and less) change h by far less than the shadowing.
constexpr int kMaxOrder = 6;
constexpr std::size_t kMaxImages = 2 * kMaxOrder + 2;
// |F| floor: a perfect null would give h = −∞ and an infinite slope (the simulator's floor).
constexpr double kMinFieldMagnitude = 1e-12;

struct Image1d {
  double coordinate = 0.0;  // image position along the axis (offset or height) [m]
  double gain = 1.0;        // product of the reflection coefficients met
};

// Images of the tag across the walls (y, offsets about the centreline; walls at ±W/2): the
// even images 2mW + y_t (2|m| reflections) and the odd images 2mW − y_t − W (|2m − 1|).
std::size_t lateral_images(const ImageLaw& law, double y_t, std::array<Image1d, kMaxImages>& out) {
  if (!(law.width_m > 0.0)) {
    out[0] = {y_t, 1.0};
    return 1;
  }
  std::size_t n = 0;
  const double w = law.width_m;
  for (int m = -law.max_order; m <= law.max_order; ++m) {
    const int even = 2 * std::abs(m);
    if (even <= law.max_order) out[n++] = {2.0 * m * w + y_t, std::pow(law.wall_reflection, even)};
    const int odd = std::abs(2 * m - 1);
    if (odd <= law.max_order)
      out[n++] = {2.0 * m * w - y_t - w, std::pow(law.wall_reflection, odd)};
  }
  return n;
}

// Images across the floor (height 0) and the ceiling (H): 2mH + z_t with |m| of each, and
// 2mH − z_t with m ceiling + (m − 1) floor reflections for m >= 1, (|m| + 1) floor + |m|
// ceiling for m <= 0. Without a ceiling: the two-ray ground model.
std::size_t vertical_images(const ImageLaw& law, double z_t, std::array<Image1d, kMaxImages>& out) {
  std::size_t n = 0;
  if (!(law.height_m > 0.0)) {
    out[n++] = {z_t, 1.0};
    if (law.max_order >= 1) out[n++] = {-z_t, law.floor_reflection};
    return n;
  }
  const double h = law.height_m;
  const double gf = law.floor_reflection;
  const double gc = law.ceiling_reflection;
  for (int m = -law.max_order; m <= law.max_order; ++m) {
    const int k = std::abs(m);
    if (2 * k <= law.max_order) out[n++] = {2.0 * m * h + z_t, std::pow(gf, k) * std::pow(gc, k)};
    const int n_floor = m >= 1 ? m - 1 : -m + 1;
    const int n_ceiling = m >= 1 ? m : -m;
    if (n_floor + n_ceiling <= law.max_order) {
      out[n++] = {2.0 * m * h - z_t, std::pow(gf, n_floor) * std::pow(gc, n_ceiling)};
    }
  }
  return n;
}

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("tight options", 0, std::string("image.") + field, expected);
}

}  // namespace

void ImageLaw::validate() const {
  require(std::isfinite(width_m) && width_m >= 0.0, "width_m", "expected a width >= 0 m");
  require(std::isfinite(height_m) && height_m >= 0.0, "height_m", "expected a height >= 0 m");
  require(std::abs(wall_reflection) <= 1.0, "wall_reflection", "expected a value in [-1, 1]");
  require(std::abs(floor_reflection) <= 1.0, "floor_reflection", "expected a value in [-1, 1]");
  require(std::abs(ceiling_reflection) <= 1.0, "ceiling_reflection", "expected a value in [-1, 1]");
  require(max_order >= 0 && max_order <= kMaxOrder, "max_order",
          "expected 0 <= max_order <= " + std::to_string(kMaxOrder));
  require(std::isfinite(frequency_hz) && frequency_hz > 1e6 && frequency_hz < 1e11, "frequency_mhz",
          "expected the carrier frequency in (1, 1e5) MHz");
  require(std::isfinite(r1), "r1", "expected a finite RSSI at 1 m");
  require(std::isfinite(units_per_db) && units_per_db > 0.0, "units_per_db",
          "expected RSSI units per dB > 0");
  require(min_distance_m > 0.0, "min_distance_m", "expected a distance floor > 0 m");
}

ImageValue evaluate_image(const ImageLaw& law, double r1_tag, double distance_m,
                          const ImageLink& link) {
  std::array<Image1d, kMaxImages> ys;
  std::array<Image1d, kMaxImages> zs;
  const std::size_t ny = lateral_images(law, link.tag_offset_m, ys);
  const std::size_t nz = vertical_images(law, link.tag_height_m, zs);
  const double k = 2.0 * std::numbers::pi * law.frequency_hz / kSpeedOfLight;
  const double d = std::max(distance_m, law.min_distance_m);
  const double dy0 = link.antenna_offset_m - link.tag_offset_m;
  const double dz0 = link.antenna_height_m - link.tag_height_m;
  // Along-track separation: the one that gives the direct ray the true 3-D length.
  const double ds2_raw = d * d - dy0 * dy0 - dz0 * dz0;
  const bool along = ds2_raw > 0.0;
  const double ds2 = along ? ds2_raw : 0.0;
  std::complex<double> field(0.0, 0.0);
  std::complex<double> dfield_dd(0.0, 0.0);
  std::complex<double> dfield_dy(0.0, 0.0);
  for (std::size_t iy = 0; iy < ny; ++iy) {
    const double dy = link.antenna_offset_m - ys[iy].coordinate;
    for (std::size_t iz = 0; iz < nz; ++iz) {
      const double gain = ys[iy].gain * zs[iz].gain;
      if (gain == 0.0) continue;
      const double dz = link.antenna_height_m - zs[iz].coordinate;
      const double raw = std::sqrt(ds2 + dy * dy + dz * dz);
      const double path = std::max(raw, law.min_distance_m);
      const std::complex<double> phase(std::cos(k * path), -std::sin(k * path));
      field += (gain / path) * phase;
      if (raw <= law.min_distance_m) continue;  // floored: no slope
      // ∂(g e^{−jkL}/L)/∂L = −g e^{−jkL} (1 + jkL) / L².
      const std::complex<double> dray =
          -gain * phase * std::complex<double>(1.0, k * path) / (path * path);
      // L² = d² − dy0² − dz0² + dy² + dz²: ∂L/∂d = d/L; ∂L/∂y_a = (dy − dy0)/L (d held).
      if (along) {
        dfield_dd += dray * (d / path);
        dfield_dy += dray * ((dy - dy0) / path);
      } else {
        dfield_dy += dray * (dy / path);
      }
    }
  }
  const double scale = law.units_per_db * 20.0 / std::numbers::ln10;
  ImageValue out;
  const double magnitude2 = std::max(std::norm(field), kMinFieldMagnitude * kMinFieldMagnitude);
  out.h = r1_tag + law.units_per_db * 10.0 * std::log10(magnitude2);
  // ∂ ln|F| = Re(conj(F) ∂F) / |F|².
  out.dh_dd = scale * std::real(std::conj(field) * dfield_dd) / magnitude2;
  out.dh_doffset = scale * std::real(std::conj(field) * dfield_dy) / magnitude2;
  return out;
}

ScalarPrediction predict_rssi_image(const State& x, const ImageReading& reading,
                                    const ImageLaw& law) {
  const RssiReading& r = reading.reading;
  const AntennaPosition antenna = antenna_position(x, r);
  const Eigen::Vector3d& p_antenna = antenna.p_enu;
  const Eigen::Vector3d delta = p_antenna - r.p_tag_enu;
  const double d = delta.norm();
  const Eigen::Vector2d& n = reading.frame.normal;
  ImageLink link;
  link.tag_offset_m = reading.tag_offset_m;
  link.tag_height_m = reading.tag_height_m;
  link.antenna_offset_m = n.dot(p_antenna.head<2>() - reading.frame.origin);
  link.antenna_height_m = r.p_antenna_body.z();  // the vehicle centre is on the road surface
  const ImageValue value = evaluate_image(law, r.r1, d, link);
  ScalarPrediction out;
  out.value = value.h;
  out.distance_m = std::max(d, law.min_distance_m);
  // ∂h/∂p_antenna (horizontal) = h_d δ/d + h_y n, times ∂p_antenna/∂ψ for the yaw.
  Eigen::Vector2d gradient = value.dh_doffset * n;
  if (d > law.min_distance_m) gradient += value.dh_dd * delta.head<2>() / d;
  out.H(kPe) = gradient.x();
  out.H(kPn) = gradient.y();
  out.H(kYaw) = gradient.x() * antenna.d_dyaw.x() + gradient.y() * antenna.d_dyaw.y();
  return out;
}

}  // namespace tagnav::estimators::tight
