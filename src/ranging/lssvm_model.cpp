#include "tagnav/ranging/lssvm_model.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <utility>

#include "model_text.hpp"
#include "tagnav/core/error.hpp"

namespace tagnav::ranging {
namespace {

// Kernel terms with exp(−z) < 1e-17 are skipped: z_max = 17 ln 10. Their total is below
// 1e-17 Σ|c_j|, far under double round-off of the kept sum for any sane model.
constexpr double kKernelCutoffExponent = 17.0 * 2.302585092994046;
// Grid for the numerical inverse expected_rssi(): 1024 intervals over the calibrated range.
constexpr int kInverseGridIntervals = 1024;

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw Error("", 0, field, what);
}

}  // namespace

void LssvmParameters::validate() const {
  require(kind == "exact" || kind == "fixed-size", "kind", "must be 'exact' or 'fixed-size'");
  require(std::isfinite(rssi_mean), "rssi_mean", "must be finite");
  require(std::isfinite(rssi_scale) && rssi_scale > 0.0, "rssi_scale", "must be finite and > 0");
  require(std::isfinite(kernel_sigma) && kernel_sigma > 0.0, "kernel_sigma",
          "must be finite and > 0");
  require(std::isfinite(gamma) && gamma > 0.0, "gamma", "must be finite and > 0");
  require(std::isfinite(bias), "bias", "must be finite");
  require(!centres.empty(), "centres", "at least one kernel centre is required");
  require(centres.size() == coefficients.size(), "coefficients",
          "must have one coefficient per centre");
  for (std::size_t i = 0; i < centres.size(); ++i) {
    require(std::isfinite(centres[i]) && std::isfinite(coefficients[i]), "centres",
            "centres and coefficients must be finite");
    require(i == 0 || centres[i] > centres[i - 1], "centres", "must be strictly ascending");
  }
  require(std::isfinite(rssi_min) && std::isfinite(rssi_max) && rssi_max > rssi_min, "rssi_max",
          "calibrated RSSI range must be finite with rssi_max > rssi_min");
  require(!sigma_values.empty() && sigma_edges.size() + 1 == sigma_values.size(), "sigma_bins",
          "need B >= 1 values and B - 1 edges");
  for (std::size_t i = 0; i < sigma_values.size(); ++i) {
    require(std::isfinite(sigma_values[i]) && sigma_values[i] > 0.0, "sigma_bins",
            "sigma values must be finite and > 0");
  }
  for (std::size_t i = 0; i < sigma_edges.size(); ++i) {
    require(std::isfinite(sigma_edges[i]) && (i == 0 || sigma_edges[i] > sigma_edges[i - 1]),
            "sigma_bins", "edges must be finite and strictly ascending");
  }
  limits.validate();
}

LssvmModel::LssvmModel(LssvmParameters parameters) : p_(std::move(parameters)) {
  p_.validate();
  inv_two_sigma2_ = 1.0 / (2.0 * p_.kernel_sigma * p_.kernel_sigma);
  cutoff_ = std::sqrt(kKernelCutoffExponent) * std::sqrt(2.0) * p_.kernel_sigma;
  inverse_rssi_.resize(kInverseGridIntervals + 1);
  inverse_distance_.resize(kInverseGridIntervals + 1);
  for (int i = 0; i <= kInverseGridIntervals; ++i) {
    const double r = p_.rssi_min + (p_.rssi_max - p_.rssi_min) * i / kInverseGridIntervals;
    inverse_rssi_[static_cast<std::size_t>(i)] = r;
    inverse_distance_[static_cast<std::size_t>(i)] = distance(r);
  }
}

double LssvmModel::raw_prediction(double u) const {
  // S eq. (9) over the centres within the cutoff window (centres are sorted).
  const auto first = std::lower_bound(p_.centres.begin(), p_.centres.end(), u - cutoff_);
  const auto last = std::upper_bound(first, p_.centres.end(), u + cutoff_);
  double sum = p_.bias;
  for (auto it = first; it != last; ++it) {
    const double du = u - *it;
    sum += p_.coefficients[static_cast<std::size_t>(it - p_.centres.begin())] *
           std::exp(-du * du * inv_two_sigma2_);
  }
  return sum;
}

double LssvmModel::distance(double rssi) const {
  // No extrapolation: the RBF expansion decays to b outside the data, which is not a
  // distance; the input is clamped to the calibrated range instead (docs/methods/ranging.md).
  const double r = std::isnan(rssi) ? p_.rssi_min : std::clamp(rssi, p_.rssi_min, p_.rssi_max);
  const double d = raw_prediction((r - p_.rssi_mean) / p_.rssi_scale);
  return std::clamp(d, p_.limits.min_m, p_.limits.max_m);
}

double LssvmModel::sigma_distance(double rssi) const {
  const auto bin = std::upper_bound(p_.sigma_edges.begin(), p_.sigma_edges.end(), rssi);
  return p_.sigma_values[static_cast<std::size_t>(bin - p_.sigma_edges.begin())];
}

bool LssvmModel::in_calibrated_range(double rssi) const {
  return rssi >= p_.rssi_min && rssi <= p_.rssi_max;
}

double LssvmModel::expected_rssi(double distance_m) const {
  // Closest grid point in distance, refined by linear interpolation on an adjacent interval
  // whose end values bracket distance_m (the curve need not be monotone).
  std::size_t best = 0;
  double best_gap = std::abs(inverse_distance_[0] - distance_m);
  for (std::size_t i = 1; i < inverse_distance_.size(); ++i) {
    const double gap = std::abs(inverse_distance_[i] - distance_m);
    if (gap < best_gap) {
      best_gap = gap;
      best = i;
    }
  }
  for (const std::size_t i : {best, best == 0 ? best : best - 1}) {
    if (i + 1 >= inverse_distance_.size()) continue;
    const double d0 = inverse_distance_[i], d1 = inverse_distance_[i + 1];
    if ((d0 - distance_m) * (d1 - distance_m) <= 0.0 && d0 != d1) {
      const double t = (distance_m - d0) / (d1 - d0);
      return inverse_rssi_[i] + t * (inverse_rssi_[i + 1] - inverse_rssi_[i]);
    }
  }
  return inverse_rssi_[best];
}

void LssvmModel::save(std::ostream& out) const {
  using detail::format_double;
  out << "tagnav-ranging-model 1\nmodel lssvm\n"
      << "kind " << p_.kind << '\n'
      << "rssi_mean " << format_double(p_.rssi_mean) << '\n'
      << "rssi_scale " << format_double(p_.rssi_scale) << '\n'
      << "kernel_sigma " << format_double(p_.kernel_sigma) << '\n'
      << "gamma " << format_double(p_.gamma) << '\n'
      << "bias " << format_double(p_.bias) << '\n'
      << "rssi_min " << format_double(p_.rssi_min) << '\n'
      << "rssi_max " << format_double(p_.rssi_max) << '\n'
      << "min_distance " << format_double(p_.limits.min_m) << '\n'
      << "max_distance " << format_double(p_.limits.max_m) << '\n'
      << "centres " << p_.centres.size() << '\n';
  for (std::size_t i = 0; i < p_.centres.size(); ++i) {
    out << format_double(p_.centres[i]) << ' ' << format_double(p_.coefficients[i]) << '\n';
  }
  out << "sigma_bins " << p_.sigma_values.size() << '\n';
  for (std::size_t i = 0; i < p_.sigma_values.size(); ++i) {
    const double edge = i < p_.sigma_edges.size() ? p_.sigma_edges[i] : HUGE_VAL;
    out << format_double(edge) << ' ' << format_double(p_.sigma_values[i]) << '\n';
  }
  out << "end\n";
}

}  // namespace tagnav::ranging
