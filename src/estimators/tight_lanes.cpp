#include "tagnav/estimators/tight_lanes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tagnav/geo/road.hpp"

namespace tagnav::estimators::tight {
namespace {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

// Floor of an emission or a belief, so that one epoch can never rule a lane out for good.
constexpr double kFloor = 1e-9;

void normalise(std::vector<double>& p) {
  double sum = 0.0;
  for (double& value : p) sum += value = std::max(value, kFloor);
  for (double& value : p) value /= sum;
}

}  // namespace

std::vector<double> lane_emission(const geo::Road& road, double offset_m, double sigma_m,
                                  double exponent) {
  const int lanes = road.lane_count();
  std::vector<double> emission(static_cast<std::size_t>(lanes));
  for (int i = 0; i < lanes; ++i) {
    const double lower = road.boundary_offset_m(i);
    const double upper = road.boundary_offset_m(i + 1);
    const double cdf_lower = i == 0 ? 0.0 : normal_cdf((lower - offset_m) / sigma_m);
    const double cdf_upper = i == lanes - 1 ? 1.0 : normal_cdf((upper - offset_m) / sigma_m);
    const double mass = std::max(cdf_upper - cdf_lower, 0.0);
    emission[static_cast<std::size_t>(i)] = std::pow(mass / (upper - lower), exponent);
  }
  return emission;
}

LaneHmm::LaneHmm(int lanes, double change_rate_per_s)
    : lanes_(std::max(lanes, 1)), rate_(change_rate_per_s) {
  belief_.assign(static_cast<std::size_t>(lanes_), 1.0 / lanes_);
}

void LaneHmm::predict(std::vector<double>& p, double dt) const {
  if (lanes_ < 2 || !(dt > 0.0)) return;
  // Probability of leaving towards each neighbour; capped so that staying keeps >= half.
  const double move = std::min(rate_ * dt, 0.25);
  std::vector<double> next(p.size(), 0.0);
  for (int i = 0; i < lanes_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int neighbours = (i > 0 ? 1 : 0) + (i < lanes_ - 1 ? 1 : 0);
    next[k] += p[k] * (1.0 - move * neighbours);
    if (i > 0) next[k - 1] += p[k] * move;
    if (i < lanes_ - 1) next[k + 1] += p[k] * move;
  }
  p = std::move(next);
}

const std::vector<double>& LaneHmm::step(double dt, const std::vector<double>& emission) {
  if (started_) predict(belief_, dt);
  started_ = true;
  for (std::size_t i = 0; i < belief_.size() && i < emission.size(); ++i) belief_[i] *= emission[i];
  normalise(belief_);
  return belief_;
}

std::vector<std::vector<double>> LaneHmm::smooth(
    const std::vector<double>& times, const std::vector<std::vector<double>>& emissions) const {
  const std::size_t n = emissions.size();
  std::vector<std::vector<double>> forward(n);
  std::vector<double> belief(static_cast<std::size_t>(lanes_), 1.0 / lanes_);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) predict(belief, times[k] - times[k - 1]);
    for (std::size_t i = 0; i < belief.size(); ++i) belief[i] *= emissions[k][i];
    normalise(belief);
    forward[k] = belief;
  }
  // Backward messages β_k(i) = Σ_j T(i, j) e_k+1(j) β_k+1(j); T is symmetric, so the
  // forward prediction applied to e β gives them.
  std::vector<double> beta(static_cast<std::size_t>(lanes_), 1.0);
  std::vector<std::vector<double>> posterior(n);
  for (std::size_t k = n; k-- > 0;) {
    std::vector<double> p = forward[k];
    for (std::size_t i = 0; i < p.size(); ++i) p[i] *= beta[i];
    normalise(p);
    posterior[k] = p;
    if (k == 0) break;
    std::vector<double> message = beta;
    for (std::size_t i = 0; i < message.size(); ++i) message[i] *= emissions[k][i];
    predict(message, times[k] - times[k - 1]);
    normalise(message);
    beta = message;
  }
  return posterior;
}

}  // namespace tagnav::estimators::tight
