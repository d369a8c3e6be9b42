#include "tagnav/bound/rssi_density.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tagnav/core/error.hpp"

namespace tagnav::bound {
namespace {

// A noise-free link would carry infinite information: the Gaussian part never goes below
// this, which caps J_eq at 1/0.05^2 = 400 /dB^2 (docs/bound.md).
constexpr double kMinGaussianSigmaDb = 0.05;
constexpr double kMaxGridStepDb = 0.02;   // fine against every component's width (>= 0.05 dB)
constexpr double kTailSigmas = 8.0;       // Gaussian mass beyond 8 sigma is 1e-15
constexpr double kFadingSpanDb = 60.0;    // Rayleigh: P(fade < -60 dB) = 1e-6
constexpr int kQuantisationOffsets = 32;  // positions of μ within one step (mean over them)
constexpr double kTinyDensity = 1e-300;

double log_bessel_i0(double z) {
  // ln I0(z): exact below 500 (std::cyl_bessel_i stays finite), asymptotic series above.
  if (z < 500.0) return std::log(std::cyl_bessel_i(0.0, z));
  return z - 0.5 * std::log(2.0 * std::numbers::pi * z) + std::log1p(1.0 / (8.0 * z));
}

// Density of f = 10 log10 w, w = |h|^2 Rician with factor K, E w = 1, at x [dB].
double fading_density_db(double k_linear, double x_db) {
  const double w = std::pow(10.0, x_db / 10.0);
  const double log_pw = std::log(k_linear + 1.0) - k_linear - (k_linear + 1.0) * w +
                        log_bessel_i0(2.0 * std::sqrt(k_linear * (k_linear + 1.0) * w));
  return std::exp(log_pw) * w * std::numbers::ln10 / 10.0;
}

// Discrete convolution with a Gaussian kernel on the same grid (mass-normalised kernel).
std::vector<double> convolve_gaussian(const std::vector<double>& f, double dx, double sigma) {
  const auto half = static_cast<std::ptrdiff_t>(std::ceil(kTailSigmas * sigma / dx));
  std::vector<double> kernel(static_cast<std::size_t>(2 * half + 1));
  double sum = 0.0;
  for (std::ptrdiff_t i = -half; i <= half; ++i) {
    const double u = static_cast<double>(i) * dx / sigma;
    sum += kernel[static_cast<std::size_t>(i + half)] = std::exp(-0.5 * u * u);
  }
  for (double& k : kernel) k /= sum;
  const auto n = static_cast<std::ptrdiff_t>(f.size());
  std::vector<double> out(f.size(), 0.0);
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    if (f[static_cast<std::size_t>(i)] == 0.0) continue;
    const double fi = f[static_cast<std::size_t>(i)];
    const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, i - half);
    const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n - 1, i + half);
    for (std::ptrdiff_t j = lo; j <= hi; ++j) {
      out[static_cast<std::size_t>(j)] += fi * kernel[static_cast<std::size_t>(j - i + half)];
    }
  }
  return out;
}

}  // namespace

RssiNoiseDensity::RssiNoiseDensity(const sim::ChannelOptions& channel, bool r1_known) {
  channel.validate();
  const double spread = r1_known ? 0.0 : channel.r1_spread_db;
  const double gaussian = std::hypot(channel.shadowing_sigma_db, spread);
  const double sigma_g = std::max(gaussian, kMinGaussianSigmaDb);
  const bool fading = channel.fading != sim::FadingModel::kNone;
  const double k_linear = channel.fading == sim::FadingModel::kRician
                              ? std::pow(10.0, channel.rician_k_db / 10.0)
                              : 0.0;
  const double epsilon = channel.outlier_probability;
  const double sigma_o = channel.outlier_sigma_db;
  const double offset_o = channel.outlier_offset_db;
  const bool outliers = epsilon > 0.0 && (sigma_o > 0.0 || offset_o != 0.0);
  step_db_ = channel.quantisation_step;
  if (channel.unit == io::RssiUnit::kNormalised255) {
    step_db_ *= (channel.normalised_dbm_at_255 - channel.normalised_dbm_at_0) / 255.0;
  }

  const double half_width = kTailSigmas * sigma_g + (fading ? kFadingSpanDb : 0.0) +
                            (outliers ? kTailSigmas * sigma_o + std::abs(offset_o) : 0.0) +
                            2.0 * step_db_;
  dx_db_ = std::min(kMaxGridStepDb, sigma_g / 10.0);
  const auto n = static_cast<std::size_t>(std::ceil(2.0 * half_width / dx_db_)) + 1;
  x0_db_ = -half_width;
  auto x_at = [&](std::size_t i) { return x0_db_ + static_cast<double>(i) * dx_db_; };

  // e = g + f: the fading density convolved with the Gaussian, or the Gaussian alone.
  std::vector<double> base(n);
  if (fading) {
    double mass = 0.0;
    for (std::size_t i = 0; i < n; ++i) mass += base[i] = fading_density_db(k_linear, x_at(i));
    for (double& p : base) p /= mass * dx_db_;
    base = convolve_gaussian(base, dx_db_, sigma_g);
  } else {
    const double norm = 1.0 / (std::sqrt(2.0 * std::numbers::pi) * sigma_g);
    for (std::size_t i = 0; i < n; ++i) {
      const double u = x_at(i) / sigma_g;
      base[i] = norm * std::exp(-0.5 * u * u);
    }
  }
  pdf_ = base;
  if (outliers) {
    // The outlier part is the base density shifted by the mean offset and convolved with
    // N(0, σ_o^2) (sim/rfid.cpp adds offset + σ_o n to an outlier): the convolution on a
    // grid ~50 points per σ_o (its kernel is wide and smooth), then interpolated back.
    std::vector<double> wide = base;
    std::size_t factor = 1;
    if (sigma_o > 0.0) {
      factor =
          std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(sigma_o / (50.0 * dx_db_))));
      std::vector<double> coarse(n / factor + 1, 0.0);
      for (std::size_t i = 0; i < n; ++i)
        coarse[i / factor] += base[i] / static_cast<double>(factor);
      wide = convolve_gaussian(coarse, dx_db_ * static_cast<double>(factor), sigma_o);
    }
    const std::size_t wide_n = wide.size();
    for (std::size_t i = 0; i < n; ++i) {
      // Coarse cell c holds the mass of fine points [c f, (c + 1) f): its centre.
      const double fine = static_cast<double>(i) - offset_o / dx_db_;
      const double position =
          (fine - 0.5 * static_cast<double>(factor - 1)) / static_cast<double>(factor);
      double outlier = 0.0;
      if (position >= 0.0 && position <= static_cast<double>(wide_n - 1)) {
        const auto c = std::min(static_cast<std::size_t>(position), wide_n - 2);
        const double w = position - static_cast<double>(c);
        outlier = (1.0 - w) * wide[c] + w * wide[c + 1];
      }
      pdf_[i] = (1.0 - epsilon) * base[i] + epsilon * outlier;
    }
  }
  // Normalise the tabulated density to unit mass (trapezoid) and accumulate its CDF.
  double mass = 0.0;
  for (std::size_t i = 1; i < n; ++i) mass += 0.5 * (pdf_[i - 1] + pdf_[i]) * dx_db_;
  for (double& p : pdf_) p /= mass;
  cdf_.assign(n, 0.0);
  for (std::size_t i = 1; i < n; ++i)
    cdf_[i] = cdf_[i - 1] + 0.5 * (pdf_[i - 1] + pdf_[i]) * dx_db_;
  integrate_information(gaussian);
}

double RssiNoiseDensity::interpolate(const std::vector<double>& table, double x_db) const {
  const double position = (x_db - x0_db_) / dx_db_;
  if (position <= 0.0) return table.front();
  const double last = static_cast<double>(table.size() - 1);
  if (position >= last) return table.back();
  const auto i = static_cast<std::size_t>(position);
  const double w = position - static_cast<double>(i);
  return (1.0 - w) * table[i] + w * table[i + 1];
}

double RssiNoiseDensity::density(double x_db) const {
  const double position = (x_db - x0_db_) / dx_db_;
  if (position < 0.0 || position > static_cast<double>(pdf_.size() - 1)) return 0.0;
  return interpolate(pdf_, x_db);
}

double RssiNoiseDensity::cdf(double x_db) const { return interpolate(cdf_, x_db); }

double RssiNoiseDensity::likelihood(double reading_db, double mean_db) const {
  const double e = reading_db - mean_db;
  if (step_db_ <= 0.0) return density(e);
  return cdf(e + 0.5 * step_db_) - cdf(e - 0.5 * step_db_);
}

void RssiNoiseDensity::integrate_information(double gaussian_sigma_db) {
  const std::size_t n = pdf_.size();
  double fisher = 0.0;
  if (step_db_ <= 0.0) {
    // J = ∫ p'(x)^2 / p(x) dx, p' by central differences on the grid.
    for (std::size_t i = 1; i + 1 < n; ++i) {
      if (pdf_[i] <= kTinyDensity) continue;
      const double slope = (pdf_[i + 1] - pdf_[i - 1]) / (2.0 * dx_db_);
      fisher += slope * slope / pdf_[i] * dx_db_;
    }
  } else {
    // Bin k holds readings whose continuous value falls in [kΔ - Δ/2, kΔ + Δ/2). With μ at
    // offset u within a step, P_k = F(kΔ + Δ/2 - u) - F(kΔ - Δ/2 - u) and
    // dP_k/dμ = p(kΔ - Δ/2 - u) - p(kΔ + Δ/2 - u); J(u) = Σ_k (dP_k/dμ)^2 / P_k, and the
    // reading's information is the mean of J(u) over u (μ is not aligned with the grid).
    const double step = step_db_;
    const double lo = x0_db_;
    const double hi = x0_db_ + static_cast<double>(n - 1) * dx_db_;
    const auto k_lo = static_cast<long long>(std::floor(lo / step)) - 1;
    const auto k_hi = static_cast<long long>(std::ceil(hi / step)) + 1;
    for (int m = 0; m < kQuantisationOffsets; ++m) {
      const double u = step * (static_cast<double>(m) + 0.5) / kQuantisationOffsets;
      double j = 0.0;
      for (long long k = k_lo; k <= k_hi; ++k) {
        const double a = static_cast<double>(k) * step - 0.5 * step - u;
        const double b = a + step;
        const double p = cdf(b) - cdf(a);
        if (p <= kTinyDensity) continue;
        const double dp = density(a) - density(b);
        j += dp * dp / p;
      }
      fisher += j / kQuantisationOffsets;
    }
  }
  TAGNAV_CHECK(std::isfinite(fisher) && fisher > 0.0, "RSSI Fisher information not positive");
  information_.fisher_per_db2 = fisher;
  information_.sigma_eq_db = 1.0 / std::sqrt(fisher);
  information_.gaussian_sigma_db = gaussian_sigma_db;
}

ReadingInformation reading_information(const sim::ChannelOptions& channel, bool r1_known) {
  return RssiNoiseDensity(channel, r1_known).information();
}

}  // namespace tagnav::bound
