#pragma once
/// \file
/// Lanes as probabilities (docs/methods/tight.md "Lanes"): a hidden Markov model over the
/// lanes of the road. Transition: a change to each neighbouring lane with probability
/// rate · dt per epoch (lane changes are rare and go through the neighbours). Emission: the
/// filter's cross-track distribution N(μ, σ²) read as an observation of the true offset o,
/// uniform within lane i: p(μ | i) = P(o ∈ lane i under N(μ, σ²)) / width_i, tempered by an
/// exponent because consecutive epochs share most of their evidence.

#include <vector>

namespace tagnav::geo {
class Road;
}

namespace tagnav::estimators::tight {

/// Emission likelihoods of every lane (index = lane) for a cross-track offset estimate
/// `offset_m` with 1σ `sigma_m` (> 0), raised to `exponent`. Mass beyond a road edge goes to
/// the edge lane (the car is on the road).
[[nodiscard]] std::vector<double> lane_emission(const geo::Road& road, double offset_m,
                                                double sigma_m, double exponent);

/// Forward filter (and, for whole drives, forward–backward smoother) of the lane HMM.
class LaneHmm {
 public:
  /// `lanes` >= 1; `change_rate_per_s` >= 0.
  LaneHmm(int lanes, double change_rate_per_s);
  /// One epoch dt [s] after the previous (ignored for the first) with its emission; returns
  /// the filtered lane probabilities.
  const std::vector<double>& step(double dt, const std::vector<double>& emission);
  /// Forward–backward over a whole sequence: posteriors per epoch (times in seconds).
  [[nodiscard]] std::vector<std::vector<double>> smooth(
      const std::vector<double>& times, const std::vector<std::vector<double>>& emissions) const;

 private:
  void predict(std::vector<double>& p, double dt) const;
  int lanes_;
  double rate_;
  bool started_ = false;
  std::vector<double> belief_;
};

}  // namespace tagnav::estimators::tight
