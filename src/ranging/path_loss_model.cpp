#include "tagnav/ranging/path_loss_model.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

#include "model_text.hpp"
#include "tagnav/core/error.hpp"

namespace tagnav::ranging {

void DistanceLimits::validate() const {
  if (!(std::isfinite(min_m) && min_m > 0.0)) {
    throw Error("", 0, "min_distance", "must be finite and > 0 m");
  }
  if (!(std::isfinite(max_m) && max_m > min_m)) {
    throw Error("", 0, "max_distance", "must be finite and > min_distance");
  }
}

LogDistanceModel::LogDistanceModel(double r1, double n, double sigma_rssi, DistanceLimits limits)
    : r1_(r1), n_(n), sigma_rssi_(sigma_rssi), limits_(limits) {
  if (!std::isfinite(r1)) throw Error("", 0, "r1", "must be finite");
  if (!(std::isfinite(n) && n > 0.0)) {
    throw Error("", 0, "n",
                "path-loss exponent must be finite and > 0 (RSSI must fall with distance)");
  }
  if (!(std::isfinite(sigma_rssi) && sigma_rssi >= 0.0)) {
    throw Error("", 0, "sigma_rssi", "must be finite and >= 0");
  }
  limits_.validate();
}

double LogDistanceModel::distance(double rssi) const {
  // T eq. (1) with the general exponent: d = 10^((r1 − r)/(10 n)). Clamping keeps the result
  // finite and > 0 for any input, including ±inf.
  const double d = std::pow(10.0, (r1_ - rssi) / (10.0 * n_));
  if (std::isnan(d)) return limits_.min_m;
  return std::clamp(d, limits_.min_m, limits_.max_m);
}

double LogDistanceModel::sigma_distance(double rssi) const {
  // Shadowing r = r_true + ε, ε ~ N(0, σ_r²) maps to ln d_true = ln d̂ + ε ln10/(10 n): the true
  // distance is log-normal about the median d̂ with log-σ s, whose standard deviation is
  // d̂ sqrt(e^{s²}(e^{s²} − 1)).
  const double s = sigma_rssi_ * std::log(10.0) / (10.0 * n_);
  const double s2 = s * s;
  return distance(rssi) * std::sqrt(std::exp(s2) * std::expm1(s2));
}

double LogDistanceModel::expected_rssi(double distance_m) const {
  return r1_ - 10.0 * n_ * std::log10(std::max(distance_m, limits_.min_m));
}

void LogDistanceModel::save_body(std::ostream& out) const {
  using detail::format_double;
  out << "r1 " << format_double(r1_) << '\n'
      << "n " << format_double(n_) << '\n'
      << "sigma_rssi " << format_double(sigma_rssi_) << '\n'
      << "min_distance " << format_double(limits_.min_m) << '\n'
      << "max_distance " << format_double(limits_.max_m) << '\n'
      << "end\n";
}

void LogDistanceModel::save(std::ostream& out) const {
  out << "tagnav-ranging-model 1\nmodel log-distance\n";
  save_body(out);
}

void FreeSpaceModel::save(std::ostream& out) const {
  out << "tagnav-ranging-model 1\nmodel free-space\n";
  save_body(out);
}

}  // namespace tagnav::ranging
