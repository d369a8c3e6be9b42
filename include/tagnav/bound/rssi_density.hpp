#pragma once
/// \file
/// The noise density of one RSSI reading about its mean μ, in dB, as the simulator makes it
/// (sim/channel.hpp, sim/rfid.cpp): reading = quantise(μ + e), e = g + f with probability
/// 1 - ε, g + f + o with probability ε, where
///  - g ~ N(0, σ_shadow^2 + σ_r1^2): log-normal shadowing and, unless each tag's r(1) is
///    known, the tag-to-tag spread of r(1) (counted per reading: docs/bound.md);
///  - f = 10 log10 |h|^2, h Rician with factor K (E|h|^2 = 1; Rayleigh for K = 0);
///  - o ~ N(0, σ_outlier^2), ε = outlier probability;
///  - quantisation to the channel's step (converted to dB for the normalised 0-255 unit).
/// The density of e is tabulated on a fine grid (convolutions by direct summation), and the
/// Fisher information about μ, J_eq = E[(d/dμ log p(reading; μ))^2], is integrated from it
/// (for quantised readings: the bin probabilities, averaged over where μ falls in a step).

#include <vector>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/sim/channel.hpp"

namespace tagnav::bound {

/// Tabulated RSSI noise density (immutable after construction).
class RssiNoiseDensity {
 public:
  /// Builds the density of `channel`'s reading noise; `r1_known` drops the r(1) spread.
  RssiNoiseDensity(const sim::ChannelOptions& channel, bool r1_known);

  /// Density of the continuous noise e (before quantisation) at x [1/dB].
  [[nodiscard]] double density(double x_db) const;
  /// P(e <= x).
  [[nodiscard]] double cdf(double x_db) const;
  /// Quantisation step in dB (0 = continuous readings).
  [[nodiscard]] double step_db() const noexcept { return step_db_; }
  /// Likelihood of a reading (a bin centre when quantised) given the mean, both in dB: the
  /// bin probability when quantised, the density otherwise.
  [[nodiscard]] double likelihood(double reading_db, double mean_db) const;
  /// J_eq and the equivalent σ.
  [[nodiscard]] const ReadingInformation& information() const noexcept { return information_; }

 private:
  [[nodiscard]] double interpolate(const std::vector<double>& table, double x_db) const;
  void integrate_information(double gaussian_sigma_db);

  double x0_db_ = 0.0;  // grid origin
  double dx_db_ = 0.0;  // grid step
  std::vector<double> pdf_;
  std::vector<double> cdf_;
  double step_db_ = 0.0;
  ReadingInformation information_;
};

}  // namespace tagnav::bound
