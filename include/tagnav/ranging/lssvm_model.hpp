#pragma once
/// \file
/// A trained LS-SVM regression RSSI → distance (S §3, eq. 9) — exact or fixed-size
/// (Nyström) — as an immutable RangingModel. Training lives in calibration.hpp.

#include <iosfwd>
#include <string>
#include <vector>

#include "tagnav/ranging/path_loss_model.hpp"
#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::ranging {

/// Everything that defines a trained LS-SVM predictor
///   f(r) = Σ_j c_j exp(−(u − u_j)² / (2 σ²)) + b,   u = (clamp(r) − rssi_mean) / rssi_scale
/// (S eq. 8–9 on standardised input). For the exact model the u_j are the training inputs and
/// c_j = α_j; for the fixed-size model they are the retained prototypes and c_j = β_j.
struct LssvmParameters {
  std::string kind = "exact";        ///< "exact" or "fixed-size"
  double rssi_mean = 0.0;            ///< input standardisation offset (RSSI unit)
  double rssi_scale = 1.0;           ///< input standardisation scale (RSSI unit), > 0
  double kernel_sigma = 1.0;         ///< RBF width σ in standardised units, > 0
  double gamma = 1.0;                ///< regularisation γ used in training, > 0 (informative)
  double bias = 0.0;                 ///< b [m]
  std::vector<double> centres;       ///< u_j, standardised, strictly ascending
  std::vector<double> coefficients;  ///< c_j [m], same size as centres
  double rssi_min = 0.0;             ///< calibrated RSSI range; inputs are clamped into it
  double rssi_max = 0.0;
  /// Piecewise-constant 1-σ distance error [m] by RSSI bin: sigma_values[i] applies for
  /// rssi in (sigma_edges[i−1], sigma_edges[i]]; sigma_edges.size() == sigma_values.size() − 1.
  std::vector<double> sigma_edges;
  std::vector<double> sigma_values;
  DistanceLimits limits;
  /// Throws tagnav::Error naming the first inconsistent field.
  void validate() const;
};

/// The LS-SVM ranging model. Outside [rssi_min, rssi_max] the input is clamped to the nearest
/// end of the calibrated range (no extrapolation); in_calibrated_range() tells the caller.
class LssvmModel final : public RangingModel {
 public:
  /// Throws tagnav::Error when `parameters` fail validate().
  explicit LssvmModel(LssvmParameters parameters);

  [[nodiscard]] std::string name() const override { return "lssvm"; }
  [[nodiscard]] double distance(double rssi) const override;
  [[nodiscard]] double sigma_distance(double rssi) const override;
  /// Numerical inverse over the calibrated range: the RSSI on a fine grid (refined linearly
  /// between grid points) whose distance() is closest to `distance_m`.
  [[nodiscard]] double expected_rssi(double distance_m) const override;
  [[nodiscard]] bool in_calibrated_range(double rssi) const override;
  void save(std::ostream& out) const override;

  [[nodiscard]] const LssvmParameters& parameters() const noexcept { return p_; }

 private:
  double raw_prediction(double u) const;  // eq. (9) before the distance limits

  LssvmParameters p_;
  double inv_two_sigma2_ = 0.0;
  double cutoff_ = 0.0;               // |u − u_j| beyond which a kernel term is < 1e-17
  std::vector<double> inverse_rssi_;  // grid for expected_rssi()
  std::vector<double> inverse_distance_;
};

}  // namespace tagnav::ranging
