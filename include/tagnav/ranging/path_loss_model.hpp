#pragma once
/// \file
/// Path-loss ranging models: log-distance r(d) = r(1) − 10 n log10 d and its free-space
/// special case n = 2 (T eq. 1: d = 10^((r(1) − r)/20)). docs/methods/ranging.md.

#include <iosfwd>
#include <string>

#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::ranging {

/// Output limits shared by all models: distance() is clamped into [min_m, max_m] so it is
/// always finite and > 0 (an RSSI far outside the calibrated range would otherwise give 0,
/// inf or a negative LS-SVM value).
struct DistanceLimits {
  double min_m = 0.01;  ///< smallest distance ever returned [m], > 0
  double max_m = 1e5;   ///< largest distance ever returned [m], > min_m
  /// Throws tagnav::Error (field "min_distance"/"max_distance") when the limits are invalid.
  void validate() const;
};

/// Log-distance path-loss model r(d) = r1 − 10 n log10(d) + shadowing N(0, σ_r²).
/// distance(r) = 10^((r1 − r)/(10 n)) is the median distance given r (log-normal error).
class LogDistanceModel : public RangingModel {
 public:
  /// `r1`: RSSI at 1 m (RSSI unit of the samples); `n` > 0: path-loss exponent;
  /// `sigma_rssi` ≥ 0: shadowing standard deviation (RSSI unit). Throws tagnav::Error when
  /// a parameter is out of range.
  LogDistanceModel(double r1, double n, double sigma_rssi, DistanceLimits limits = {});

  [[nodiscard]] std::string name() const override { return "log-distance"; }
  /// d = 10^((r1 − r)/(10 n)), clamped into the distance limits.
  [[nodiscard]] double distance(double rssi) const override;
  /// 1-σ of the true distance given r under log-normal shadowing: with
  /// s = σ_r ln10 / (10 n), σ_d = d sqrt(e^{s²}(e^{s²} − 1)).
  [[nodiscard]] double sigma_distance(double rssi) const override;
  /// r1 − 10 n log10(d); d is floored at the minimum distance limit.
  [[nodiscard]] double expected_rssi(double distance_m) const override;
  void save(std::ostream& out) const override;

  [[nodiscard]] double r1() const noexcept { return r1_; }
  [[nodiscard]] double exponent() const noexcept { return n_; }
  [[nodiscard]] double sigma_rssi() const noexcept { return sigma_rssi_; }
  [[nodiscard]] const DistanceLimits& limits() const noexcept { return limits_; }

 protected:
  /// Writes every line after the header and the "model" line.
  void save_body(std::ostream& out) const;

 private:
  double r1_;
  double n_;
  double sigma_rssi_;
  DistanceLimits limits_;
};

/// Free-space model, T eq. (1): the log-distance model with n = 2 fixed.
class FreeSpaceModel final : public LogDistanceModel {
 public:
  FreeSpaceModel(double r1, double sigma_rssi, DistanceLimits limits = {})
      : LogDistanceModel(r1, 2.0, sigma_rssi, limits) {}
  [[nodiscard]] std::string name() const override { return "free-space"; }
  void save(std::ostream& out) const override;
};

}  // namespace tagnav::ranging
