#include "tagnav/estimators/tight_image.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <complex>
#include <cstdint>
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

// What both forms of the law need of a link: the images across each axis, the wave number,
// the 3-D distance (floored) and the along-track separation that gives the direct ray that
// length (the tunnel unrolled along its axis).
struct LinkRays {
  std::array<Image1d, kMaxImages> ys;  // lateral images (offset, gain)
  std::array<Image1d, kMaxImages> zs;  // vertical images (height, gain)
  std::size_t ny = 0;
  std::size_t nz = 0;
  double k = 0.0;      // 2π f / c [rad/m]
  double d = 0.0;      // 3-D distance, floored at min_distance_m [m]
  double dy0 = 0.0;    // antenna − tag offset [m]
  bool along = false;  // the link has an along-track separation
  double ds2 = 0.0;    // its square [m²] (0 without)
};

LinkRays link_rays(const ImageLaw& law, double distance_m, const ImageLink& link) {
  LinkRays r;
  r.ny = lateral_images(law, link.tag_offset_m, r.ys);
  r.nz = vertical_images(law, link.tag_height_m, r.zs);
  r.k = 2.0 * std::numbers::pi * law.frequency_hz / kSpeedOfLight;
  r.d = std::max(distance_m, law.min_distance_m);
  r.dy0 = link.antenna_offset_m - link.tag_offset_m;
  const double dz0 = link.antenna_height_m - link.tag_height_m;
  const double ds2_raw = r.d * r.d - r.dy0 * r.dy0 - dz0 * dz0;
  r.along = ds2_raw > 0.0;
  r.ds2 = r.along ? ds2_raw : 0.0;
  return r;
}

// One image ray of a link: its gain, its lateral separation from the antenna, its length
// (raw and floored) and, where not floored, ∂L/∂d (offsets held) and ∂L/∂y_a (d held):
// L² = d² − dy0² − dz0² + dy² + dz², so ∂L/∂d = d/L and ∂L/∂y_a = (dy − dy0)/L; without an
// along-track separation ∂L/∂y_a = dy/L.
struct RayPath {
  double gain = 0.0;
  double dy = 0.0;
  double path = 0.0;
  bool sloped = false;  // raw length above min_distance_m: the ray has a slope
  double dl_dd = 0.0;
  double dl_dy = 0.0;
};

// Calls visit(RayPath) for every ray of the link with a non-zero gain.
template <class Visit>
void for_each_ray(const LinkRays& g, const ImageLaw& law, const ImageLink& link, Visit&& visit) {
  for (std::size_t iy = 0; iy < g.ny; ++iy) {
    const double dy = link.antenna_offset_m - g.ys[iy].coordinate;
    for (std::size_t iz = 0; iz < g.nz; ++iz) {
      const double gain = g.ys[iy].gain * g.zs[iz].gain;
      if (gain == 0.0) continue;
      const double dz = link.antenna_height_m - g.zs[iz].coordinate;
      const double raw = std::sqrt(g.ds2 + dy * dy + dz * dz);
      RayPath ray;
      ray.gain = gain;
      ray.dy = dy;
      ray.path = std::max(raw, law.min_distance_m);
      ray.sloped = raw > law.min_distance_m;
      if (ray.sloped) {
        ray.dl_dd = g.along ? g.d / ray.path : 0.0;
        ray.dl_dy = g.along ? (dy - g.dy0) / ray.path : dy / ray.path;
      }
      visit(ray);
    }
  }
}

// e^x for x <= 0 (to about 1e-10 relative; below −700 it is e^−700), branch-free so that the
// ray-pair loop below vectorises: as a scalar call per pair std::exp was half of the averaged
// law's cost (bench/tight_bench.cpp, BM_TightRssiUpdateImageLawAveraged). The floor is
// max(x, −700) written as ½ (x + f + |x − f|), a ternary would be a branch to GCC's
// vectoriser; 2^n by the exponent bits, e^u on |u| <= ln 2 / 2 by its Taylor series to u^9
// (remainder < 3e-10).
inline double exp_non_positive(double x) {
  constexpr double kFloor = -700.0;
  constexpr double kRound = 6755399441055744.0;  // 1.5 · 2^52: t + kRound rounds t to an integer
  const double floored = 0.5 * (x + kFloor + std::abs(x - kFloor));
  const double t = floored * std::numbers::log2e;
  const double shifted = t + kRound;
  const double n = shifted - kRound;
  const double u = (t - n) * std::numbers::ln2;
  double p = 1.0 / 362880.0;
  p = p * u + 1.0 / 40320.0;
  p = p * u + 1.0 / 5040.0;
  p = p * u + 1.0 / 720.0;
  p = p * u + 1.0 / 120.0;
  p = p * u + 1.0 / 24.0;
  p = p * u + 1.0 / 6.0;
  p = p * u + 0.5;
  p = p * u + 1.0;
  p = p * u + 1.0;
  const std::int64_t exponent =
      std::bit_cast<std::int64_t>(shifted) - std::bit_cast<std::int64_t>(kRound);
  return p * std::bit_cast<double>(static_cast<std::uint64_t>(exponent + 1023) << 52);
}

// sin and cos of one angle in one call where the compiler has it (glibc's sincos: the same
// results as sin and cos — 2·10⁷ random angles in [0, 3000) rad compared, no difference — in
// about half their time); they were a fifth of the averaged law.
inline void sin_cos(double angle, double& sine, double& cosine) {
#if defined(__GNUC__) && !defined(__clang__)
  __builtin_sincos(angle, &sine, &cosine);
#else
  sine = std::sin(angle);
  cosine = std::cos(angle);
#endif
}

// The fringe-averaged law (ImageLink::position_covariance): E|F|² over a Gaussian antenna
// position, the path differences linearised about the mean. Per ray: amplitude a = g / L,
// phase φ = k L and their derivatives along the two link coordinates (3-D distance d with the
// offsets held, antenna offset y with d held, as the coherent law's); per pair the coherence
// ρ_ij = exp(−½ (g_i − g_j)ᵀ Σ (g_i − g_j)), g_i = k (∂L_i/∂s, ∂L_i/∂y) the phase gradient
// in road axes (s along the antenna − tag separation). The rays are kept as arrays and each
// pair's terms accumulated per j, so that the inner loop has no reduction and vectorises.
//
// Compiled twice (GCC function multi-versioning, chosen once at load by the CPU): for AVX2 the
// pair loop runs four pairs per instruction instead of two. The results are bit-identical on
// either path: the loop's arithmetic is element-wise (no reduction across lanes, no FMA
// contraction in ISO C++ mode), so the vector width changes nothing but the speed.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
__attribute__((target_clones("avx2", "default")))
#endif
ImageValue
evaluate_image_averaged(const ImageLaw& law, double r1_tag, double distance_m,
                        const ImageLink& link) {
  const LinkRays geometry = link_rays(law, distance_m, link);
  const double k = geometry.k;
  const double ds = std::sqrt(geometry.ds2);
  const Eigen::Matrix2d& sigma = link.position_covariance;
  constexpr std::size_t kMaxRays = kMaxImages * kMaxImages;
  struct Rays {
    // amplitude g / L, cos φ, sin φ; ∂a/∂d, ∂a/∂y; ∂φ/∂d, ∂φ/∂y; k ∇L in road axes (s, y);
    // ½ gᵀΣg (half the ray's phase variance)
    std::array<double, kMaxRays> a, c, s, da_d, da_y, dphi_d, dphi_y, gs, gy, half_q;
    // per-j sums over i < j of the pair terms of Q, ∂Q/∂d, ∂Q/∂y
    std::array<double, kMaxRays> q, q_d, q_y;
  } r;
  std::size_t n = 0;
  for_each_ray(geometry, law, link, [&](const RayPath& ray) {
    const double path = ray.path;
    r.a[n] = ray.gain / path;
    sin_cos(k * path, r.s[n], r.c[n]);
    r.da_d[n] = r.da_y[n] = r.dphi_d[n] = r.dphi_y[n] = r.gs[n] = r.gy[n] = 0.0;
    if (ray.sloped) {
      r.da_d[n] = -r.a[n] / path * ray.dl_dd;
      r.da_y[n] = -r.a[n] / path * ray.dl_dy;
      r.dphi_d[n] = k * ray.dl_dd;
      r.dphi_y[n] = k * ray.dl_dy;
      r.gs[n] = k * ds / path;
      r.gy[n] = k * ray.dy / path;
    }
    r.half_q[n] = 0.5 * (sigma(0, 0) * r.gs[n] * r.gs[n] + 2.0 * sigma(0, 1) * r.gs[n] * r.gy[n] +
                         sigma(1, 1) * r.gy[n] * r.gy[n]);
    r.q[n] = r.q_d[n] = r.q_y[n] = 0.0;
    ++n;
  });
  // Q = Σ_i a_i² + 2 Σ_{i<j} a_i a_j ρ_ij cos(φ_i − φ_j) and its derivatives, ρ held.
  for (std::size_t i = 0; i < n; ++i) {
    const double sgs = sigma(0, 0) * r.gs[i] + sigma(0, 1) * r.gy[i];  // (Σ g_i)_s
    const double sgy = sigma(0, 1) * r.gs[i] + sigma(1, 1) * r.gy[i];  // (Σ g_i)_y
    const double ai = r.a[i], ci = r.c[i], si = r.s[i], hqi = r.half_q[i];
    const double dai_d = r.da_d[i], dai_y = r.da_y[i];
    const double dpi_d = r.dphi_d[i], dpi_y = r.dphi_y[i];
    for (std::size_t j = i + 1; j < n; ++j) {
      // ln ρ_ij = −½ (g_i − g_j)ᵀ Σ (g_i − g_j) <= 0
      const double log_rho = r.gs[j] * sgs + r.gy[j] * sgy - hqi - r.half_q[j];
      const double w = 2.0 * exp_non_positive(log_rho);
      const double cos_ij = ci * r.c[j] + si * r.s[j];  // cos(φ_i − φ_j)
      const double sin_ij = si * r.c[j] - ci * r.s[j];  // sin(φ_i − φ_j)
      const double aa = ai * r.a[j];
      r.q[j] += w * aa * cos_ij;
      r.q_d[j] +=
          w * ((dai_d * r.a[j] + ai * r.da_d[j]) * cos_ij - aa * (dpi_d - r.dphi_d[j]) * sin_ij);
      r.q_y[j] +=
          w * ((dai_y * r.a[j] + ai * r.da_y[j]) * cos_ij - aa * (dpi_y - r.dphi_y[j]) * sin_ij);
    }
  }
  double q = 0.0;
  double dq_d = 0.0;
  double dq_y = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    q += r.a[i] * r.a[i] + r.q[i];
    dq_d += 2.0 * r.a[i] * r.da_d[i] + r.q_d[i];
    dq_y += 2.0 * r.a[i] * r.da_y[i] + r.q_y[i];
  }
  const double floor2 = kMinFieldMagnitude * kMinFieldMagnitude;
  const bool floored = !(q > floor2);
  const double power = floored ? floor2 : q;
  const double scale = law.units_per_db * 10.0 / std::numbers::ln10;
  ImageValue out;
  out.h = r1_tag + law.units_per_db * 10.0 * std::log10(power);
  out.dh_dd = floored ? 0.0 : scale * dq_d / power;
  out.dh_doffset = floored ? 0.0 : scale * dq_y / power;
  return out;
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
  if (!link.position_covariance.isZero(0.0)) {
    return evaluate_image_averaged(law, r1_tag, distance_m, link);
  }
  const LinkRays geometry = link_rays(law, distance_m, link);
  const double k = geometry.k;
  const bool along = geometry.along;
  std::complex<double> field(0.0, 0.0);
  std::complex<double> dfield_dd(0.0, 0.0);
  std::complex<double> dfield_dy(0.0, 0.0);
  for_each_ray(geometry, law, link, [&](const RayPath& ray) {
    const double path = ray.path;
    const std::complex<double> phase(std::cos(k * path), -std::sin(k * path));
    field += (ray.gain / path) * phase;
    if (!ray.sloped) return;  // floored: no slope
    // ∂(g e^{−jkL}/L)/∂L = −g e^{−jkL} (1 + jkL) / L², times ∂L/∂d and ∂L/∂y_a.
    const std::complex<double> dray =
        -ray.gain * phase * std::complex<double>(1.0, k * path) / (path * path);
    if (along) dfield_dd += dray * ray.dl_dd;
    dfield_dy += dray * ray.dl_dy;
  });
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
  if (!reading.state_covariance.isZero(0.0)) {
    // The antenna's horizontal covariance J P Jᵀ (J = [I₂ ∂p_antenna/∂ψ]) in road axes: s
    // along the antenna − tag separation (ImageLink::position_covariance), y the left normal.
    Eigen::Matrix<double, 2, 3> jacobian;
    jacobian << 1.0, 0.0, antenna.d_dyaw.x(), 0.0, 1.0, antenna.d_dyaw.y();
    Eigen::Vector2d along(n.y(), -n.x());
    if (along.dot(delta.head<2>()) < 0.0) along = -along;
    Eigen::Matrix2d axes;
    axes.row(0) = along.transpose();
    axes.row(1) = n.transpose();
    const Eigen::Matrix<double, 2, 3> road_jacobian = axes * jacobian;
    link.position_covariance = road_jacobian * reading.state_covariance * road_jacobian.transpose();
  }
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
