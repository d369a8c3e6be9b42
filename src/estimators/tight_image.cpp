#include "tagnav/estimators/tight_image.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <string>
#include <utility>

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

// x^n for the small orders here (n <= 2 · kMaxOrder) by repeated products: std::pow was a tenth
// of the averaged law's cost; the products agree with it to a few ulp (exactly for ±2^-m).
inline double integer_power(double x, int n) {
  double p = 1.0;
  for (int i = 0; i < n; ++i) p *= x;
  return p;
}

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
    if (even <= law.max_order)
      out[n++] = {2.0 * m * w + y_t, integer_power(law.wall_reflection, even)};
    const int odd = std::abs(2 * m - 1);
    if (odd <= law.max_order)
      out[n++] = {2.0 * m * w - y_t - w, integer_power(law.wall_reflection, odd)};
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
    if (2 * k <= law.max_order)
      out[n++] = {2.0 * m * h + z_t, integer_power(gf, k) * integer_power(gc, k)};
    const int n_floor = m >= 1 ? m - 1 : -m + 1;
    const int n_ceiling = m >= 1 ? m : -m;
    if (n_floor + n_ceiling <= law.max_order) {
      out[n++] = {2.0 * m * h - z_t, integer_power(gf, n_floor) * integer_power(gc, n_ceiling)};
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

// Calls visit(gain, dy, dz) for every image of the link with a non-zero gain: its gain and its
// lateral and vertical separation from the antenna.
template <class Visit>
void for_each_image(const LinkRays& g, const ImageLink& link, Visit&& visit) {
  for (std::size_t iy = 0; iy < g.ny; ++iy) {
    const double dy = link.antenna_offset_m - g.ys[iy].coordinate;
    for (std::size_t iz = 0; iz < g.nz; ++iz) {
      const double gain = g.ys[iy].gain * g.zs[iz].gain;
      if (gain == 0.0) continue;
      visit(gain, dy, link.antenna_height_m - g.zs[iz].coordinate);
    }
  }
}

// Calls visit(RayPath) for every ray of the link with a non-zero gain.
template <class Visit>
void for_each_ray(const LinkRays& g, const ImageLaw& law, const ImageLink& link, Visit&& visit) {
  for_each_image(g, link, [&](double gain, double dy, double dz) {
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
  });
}

// c[0] + x (c[1] + x (… + x c[N−1])) by Horner's rule, unrolled at compile time (a fold over
// the indices) so that a loop calling it stays one branch-free body the vectoriser takes. This
// and the two functions below are always inlined: a call left in a loop keeps it scalar.
template <std::size_t N, std::size_t... I>
[[gnu::always_inline]] inline double horner_unrolled(double x, const std::array<double, N>& c,
                                                     std::index_sequence<I...> /*indices*/) {
  double p = c[N - 1];
  ((p = p * x + c[N - 2 - I]), ...);
  return p;
}

template <std::size_t N>
[[gnu::always_inline]] inline double horner(double x, const std::array<double, N>& c) {
  return horner_unrolled(x, c, std::make_index_sequence<N - 1>{});
}

// 2^t for t <= 0 (to about 5e-9 relative; below −1000 it is 2^−1000), branch-free so that the
// ray-pair loop below vectorises: as a scalar call per pair std::exp was half of the averaged
// law's cost (bench/tight_bench.cpp, BM_TightRssiUpdateImageLawAveraged). 2^n by the exponent
// bits, 2^f = e^{f ln 2} on |f| <= ½ by its Taylor series to the 7th power (remainder < 5e-9,
// far below what moves an RSSI prediction: 1e-8 of a coherence changes h by < 1e-6 dB).
[[gnu::always_inline]] inline double exp2_non_positive(double t) {
  constexpr double kRound = 6755399441055744.0;  // 1.5 · 2^52: t + kRound rounds t to an integer
  const double floored = std::max(t, -1000.0);
  const double shifted = floored + kRound;
  const double n = shifted - kRound;
  const double f = floored - n;
  constexpr double c1 = std::numbers::ln2;
  constexpr double c2 = c1 * c1 / 2.0;
  constexpr double c3 = c2 * c1 / 3.0;
  constexpr double c4 = c3 * c1 / 4.0;
  constexpr double c5 = c4 * c1 / 5.0;
  constexpr double c6 = c5 * c1 / 6.0;
  constexpr double c7 = c6 * c1 / 7.0;
  const double p = horner(f, std::array<double, 8>{1.0, c1, c2, c3, c4, c5, c6, c7});
  const std::int64_t exponent =
      std::bit_cast<std::int64_t>(shifted) - std::bit_cast<std::int64_t>(kRound);
  return p * std::bit_cast<double>(static_cast<std::uint64_t>(exponent + 1023) << 52);
}

// Rounds x to the nearest integer (|x| < 2^51) without a call or a branch: adding 1.5 · 2^52
// leaves the integer in the mantissa's low bits. Returns the integer as a double.
inline double round_to_integer(double x) {
  constexpr double kRound = 6755399441055744.0;  // 1.5 · 2^52
  return (x + kRound) - kRound;
}

// sin and cos of 2π t for a phase t in cycles (|t| < 2^48), branch-free so that the per-ray
// loop vectorises: as scalar calls glibc's sincos was a sixth of the averaged law. The
// reduction is exact in cycles (4t − round(4t) is a quarter-cycle remainder f, |f| <= ½, and
// round(4t) mod 4 the quadrant), so nothing of π's rounding enters; sin and cos of r = f π/2
// (|r| <= π/4) by their Taylor series to r^15 and r^16 (remainders < 5e-17 and 3e-18). Against
// glibc the results agree to a few 1e-16 (tight_image_test.cpp checks the whole law against a
// reference written with std::exp and std::cos).
[[gnu::always_inline]] inline void sin_cos_cycles(double t, double& sine, double& cosine) {
  const double t4 = 4.0 * t;
  const double n = round_to_integer(t4);
  const double r = (t4 - n) * (0.5 * std::numbers::pi);
  const double z = r * r;
  constexpr std::array<double, 7> kSin{
      1.0 / 6.0,        1.0 / 120.0,        1.0 / 5040.0,         1.0 / 362880.0,
      1.0 / 39916800.0, 1.0 / 6227020800.0, 1.0 / 1307674368000.0};  // 1/3!, 1/5!, ..., 1/15!
  constexpr std::array<double, 8> kCos{0.5,
                                       1.0 / 24.0,
                                       1.0 / 720.0,
                                       1.0 / 40320.0,
                                       1.0 / 3628800.0,
                                       1.0 / 479001600.0,
                                       1.0 / 87178291200.0,
                                       1.0 / 20922789888000.0};  // 1/2!, 1/4!, ..., 1/16!
  const double sin_r = r - r * z * horner(-z, kSin);
  const double cos_r = 1.0 - z * horner(-z, kCos);
  // The quadrant m = n mod 4 as 0/1 factors (exact products): m odd swaps sin and cos, sin is
  // negative in quadrants 2 and 3, cos in 1 and 2. floor(n / 4) = round((n − 1.5) / 4), never
  // a tie for an integer n.
  const double m = n - 4.0 * round_to_integer((n - 1.5) * 0.25);
  const double high = round_to_integer((m - 0.5) * 0.5);  // 1 in quadrants 2, 3
  const double odd = m - 2.0 * high;                      // 1 in quadrants 1, 3
  const double cos_negative = odd + high - 2.0 * odd * high;
  sine = (sin_r * (1.0 - odd) + cos_r * odd) * (1.0 - 2.0 * high);
  cosine = (cos_r * (1.0 - odd) + sin_r * odd) * (1.0 - 2.0 * cos_negative);
}

// The fringe-averaged law (ImageLink::position_covariance): E|F|² over a Gaussian antenna
// position, the path differences linearised about the mean. Per ray: amplitude a = g / L,
// phase φ = k L and their derivatives along the two link coordinates (3-D distance d with the
// offsets held, antenna offset y with d held, as the coherent law's); per pair the coherence
// ρ_ij = exp(−½ (g_i − g_j)ᵀ Σ (g_i − g_j)), g_i = k (∂L_i/∂s, ∂L_i/∂y) the phase gradient
// in road axes (s along the antenna − tag separation).
//
// With b_i = a_i e^{jφ_i} and v = R b (R = [ρ_ij], ρ_ii = 1), w_i = e^{−jφ_i} v_i:
//     Q = Σ_ij ρ_ij a_i a_j cos(φ_i − φ_j) = Σ_i a_i Re w_i,
//     ∂Q = 2 Σ_ij ρ_ij Re(∂b_i* b_j) = 2 Σ_i (∂a_i Re w_i + a_i ∂φ_i Im w_i)   (ρ held),
// so each pair costs its ρ and two complex multiply-adds (v_i += ρ b_j, v_j += ρ b_i) instead of
// the value and both slopes of its term. The pairs are visited by diagonals (i, i + δ): for a
// fixed δ each v element is written once by the first half and once by the second, so both
// loops are element-wise (no reduction) and vectorise. All loops over rays are branch-free.
//
// Compiled three times (GCC function multi-versioning, chosen once at load by the CPU): the
// loops run eight rays or pairs per instruction with AVX-512, four with AVX2, two without. The
// results are bit-identical on every path (the arithmetic is element-wise: no reduction across
// lanes, and the file is compiled with -ffp-contract=off so that the AVX-512 clone does not
// fuse products and sums; checked over 2·10⁵ random links and covariances compiled for each),
// so the vector width changes nothing but the speed.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
ImageValue
evaluate_image_averaged(const ImageLaw& law, double r1_tag, double distance_m,
                        const ImageLink& link) {
  const LinkRays geometry = link_rays(law, distance_m, link);
  const double k = geometry.k;
  const double cycles_per_m = law.frequency_hz / kSpeedOfLight;
  const double ds = std::sqrt(geometry.ds2);
  const double along = geometry.along ? 1.0 : 0.0;
  const double s00 = link.position_covariance(0, 0);
  const double s01 = link.position_covariance(0, 1);
  const double s11 = link.position_covariance(1, 1);
  // Each pair loop runs to a multiple of 4 (kPad) so that no pair is left to a scalar remainder
  // (a tenth of the pairs, each at four times the cost); the padding rays have b = 0 and a zero
  // gradient, so what they add to a real ray's v is an exact 0, and what is written for them is
  // not read.
  constexpr std::size_t kPad = 4;
  constexpr std::size_t kMaxRays = kMaxImages * kMaxImages + kPad;
  struct Rays {
    // gain, lateral and vertical separation from the antenna (input); amplitude g / L, cos φ,
    // sin φ; ∂a/∂d, ∂a/∂y; ∂φ/∂d, ∂φ/∂y; k ∇L in road axes (s, y) and Σ times it; ½ gᵀΣg
    std::array<double, kMaxRays> gain, dy, dz, a, c, s, da_d, da_y, dphi_d, dphi_y, gs, gy, sgs,
        sgy, half_q;
    // b = a e^{jφ} and v = R b (real, imaginary parts); one diagonal's ρ
    std::array<double, kMaxRays> br, bi, vr, vi, rho;
  } r;
  // The images as arrays (the per-ray loop below is for_each_ray's, branch-free over them).
  std::size_t n = 0;
  for_each_image(geometry, link, [&](double gain, double dy, double dz) {
    r.gain[n] = gain;
    r.dy[n] = dy;
    r.dz[n] = dz;
    ++n;
  });
  for (std::size_t i = n; i < n + kPad; ++i) {
    r.gs[i] = r.gy[i] = r.sgs[i] = r.sgy[i] = r.half_q[i] = 0.0;
    r.br[i] = r.bi[i] = r.vr[i] = r.vi[i] = 0.0;
  }
  // Per ray, as for_each_ray: L² = d² − dy0² − dz0² + dy² + dz²; ∂L/∂d = d/L, ∂L/∂y_a =
  // (dy − dy0)/L with an along-track separation, dy/L without; no slope where L is floored.
  for (std::size_t i = 0; i < n; ++i) {
    const double raw = std::sqrt(geometry.ds2 + r.dy[i] * r.dy[i] + r.dz[i] * r.dz[i]);
    const double sloped = raw > law.min_distance_m ? 1.0 : 0.0;
    const double path = raw * sloped + law.min_distance_m * (1.0 - sloped);
    const double inverse = 1.0 / path;
    const double a = r.gain[i] * inverse;
    const double dl_dd = sloped * along * geometry.d * inverse;
    const double dl_dy = sloped * (r.dy[i] - along * geometry.dy0) * inverse;
    r.a[i] = a;
    sin_cos_cycles(cycles_per_m * path, r.s[i], r.c[i]);
    r.da_d[i] = -a * inverse * dl_dd;
    r.da_y[i] = -a * inverse * dl_dy;
    r.dphi_d[i] = k * dl_dd;
    r.dphi_y[i] = k * dl_dy;
    const double gs = sloped * k * ds * inverse;
    const double gy = sloped * k * r.dy[i] * inverse;
    r.gs[i] = gs;
    r.gy[i] = gy;
    r.sgs[i] = s00 * gs + s01 * gy;  // (Σ g_i)_s
    r.sgy[i] = s01 * gs + s11 * gy;  // (Σ g_i)_y
    r.half_q[i] = 0.5 * (gs * r.sgs[i] + gy * r.sgy[i]);
    // The pair loop works in powers of 2: Σ g and ½ gᵀΣg scaled by log2 e once per ray.
    r.sgs[i] *= std::numbers::log2e;
    r.sgy[i] *= std::numbers::log2e;
    r.half_q[i] *= std::numbers::log2e;
    r.br[i] = r.vr[i] = a * r.c[i];  // v starts as the diagonal's b (ρ_ii = 1)
    r.bi[i] = r.vi[i] = a * r.s[i];
  }
  // v += (R − I) b over the pairs (i, j = i + δ).
  for (std::size_t delta = 1; delta < n; ++delta) {
    const std::size_t m = (n - delta + kPad - 1) / kPad * kPad;  // i + δ < n + kPad
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t j = i + delta;
      // log2 ρ_ij = −½ (g_i − g_j)ᵀ Σ (g_i − g_j) log2 e <= 0
      const double log2_rho = r.gs[j] * r.sgs[i] + r.gy[j] * r.sgy[i] - r.half_q[i] - r.half_q[j];
      const double rho = exp2_non_positive(log2_rho);
      r.rho[i] = rho;
      r.vr[i] += rho * r.br[j];
      r.vi[i] += rho * r.bi[j];
    }
    for (std::size_t i = 0; i < m; ++i) {
      r.vr[i + delta] += r.rho[i] * r.br[i];
      r.vi[i + delta] += r.rho[i] * r.bi[i];
    }
  }
  double q = 0.0;
  double dq_d = 0.0;
  double dq_y = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w_re = r.c[i] * r.vr[i] + r.s[i] * r.vi[i];  // Re(e^{−jφ_i} v_i)
    const double w_im = r.c[i] * r.vi[i] - r.s[i] * r.vr[i];  // Im(e^{−jφ_i} v_i)
    q += r.a[i] * w_re;
    dq_d += 2.0 * (r.da_d[i] * w_re + r.a[i] * r.dphi_d[i] * w_im);
    dq_y += 2.0 * (r.da_y[i] * w_re + r.a[i] * r.dphi_y[i] * w_im);
  }
  const double floor2 = kMinFieldMagnitude * kMinFieldMagnitude;
  const bool floored = !(q > floor2);
  const double power = floored ? floor2 : q;
  const double scale = law.units_per_db * 10.0 / std::numbers::ln10;
  ImageValue out;
  out.h = r1_tag + law.units_per_db * 10.0 * std::log10(power);
  out.dh_dd = floored ? 0.0 : scale * dq_d / power;
  out.dh_doffset = floored ? 0.0 : scale * dq_y / power;
  if (link.fringe_variance && !floored) {
    // ImageValue::fringe_variance: the field coherent with the strongest ray.
    std::size_t ref = 0;
    for (std::size_t i = 1; i < n; ++i) {
      if (std::abs(r.a[i]) > std::abs(r.a[ref])) ref = i;
    }
    double coherent_re = 0.0;
    double coherent_im = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double log2_rho =
          r.gs[ref] * r.sgs[i] + r.gy[ref] * r.sgy[i] - r.half_q[i] - r.half_q[ref];
      const double rho = i == ref ? 1.0 : exp2_non_positive(log2_rho);
      coherent_re += rho * r.br[i];
      coherent_im += rho * r.bi[i];
    }
    const double specular = std::min(coherent_re * coherent_re + coherent_im * coherent_im, q);
    const double diffuse = q - specular;
    constexpr double kRayleighSigmaDb = 5.57;  // σ of 10 log10 of an exponential power
    const double cap = kRayleighSigmaDb * law.units_per_db;
    out.fringe_variance =
        std::min(scale * scale * diffuse * (2.0 * specular + diffuse) / (q * q), cap * cap);
  }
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
  link.fringe_variance = reading.fringe_variance;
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
  out.variance = value.fringe_variance;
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
