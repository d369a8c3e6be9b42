#pragma once
// Statistical linearisation of an RSSI row over the filter's position uncertainty
// (TightOptions::Linearisation, docs/methods/tight.md "Session 17").
//
// Why: near a tag the RSSI law is steep (S's roof reader: ~140 units at 2 m, ~100 from 3 m
// to 8 m, the reception floor near 90), so a filter 2 m off along the track, with σ 1 m, is
// linearised on the flat part of the law: H P Hᵀ is a few units², the reading that would
// pull it back (+50 units) is 4.6σ — Huber-weighted to little or gated as an outlier — and
// the slope it is given is the flat part's, while the error grows with the wheel's scale. The
// first-order S does not know that the position's own spread spans the steep part. Statistical
// linear regression (SLR) over sigma points of the position does: the prediction's mean, its
// regression on the position and the residual variance Ω of that linear fit replace the value, the
// position columns of H and add to the row's variance. [SLR: Arasaratnam, Haykin & Elliott,
// "Discrete-time nonlinear filtering algorithms using Gauss–Hermite quadrature", Proc. IEEE 95(5),
// 2007; its use per row as here: García-Fernández, Svensson, Morelande & Särkkä, "Posterior
// linearization filter: principles and implementation using sigma points", IEEE Trans. Signal
// Processing, 2015: H = Ψᵀ P⁻¹, Ω = Φ − H P Hᵀ.]

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>

#include "tagnav/estimators/tight_model.hpp"

namespace tagnav::estimators::tight {

/// The larger eigenvalue of the position block of P [m²].
[[nodiscard]] inline double largest_position_variance(const StateMatrix& P) {
  const double mean = 0.5 * (P(kPe, kPe) + P(kPn, kPn));
  const double half_difference = 0.5 * (P(kPe, kPe) - P(kPn, kPn));
  return mean + std::sqrt(half_difference * half_difference + P(kPe, kPn) * P(kPe, kPn));
}

/// The RSSI prediction statistically linearised over the position block of P: the unscented
/// transform of the 2-D position (n = 2, κ = 1: points at the mean and ±√3 along the columns
/// of P_pos's Cholesky factor, weights 1/3 and 1/6 — exact for quadratics, the law's other
/// states at their mean). `at(state)` is the first-order prediction at a state;
/// `first_order` is at(x) (its value is the mean point's, its H the entries kept for the
/// states other than the position, its own variance kept and Ω added to it). Returns
/// first_order when P_pos is not positive definite.
template <class PredictAt>
[[nodiscard]] ScalarPrediction linearise_over_position(const State& x, const StateMatrix& P,
                                                       const ScalarPrediction& first_order,
                                                       PredictAt at) {
  const Eigen::Matrix2d P_pos = P.block<2, 2>(kPe, kPe);
  const Eigen::LLT<Eigen::Matrix2d> llt(P_pos);
  if (llt.info() != Eigen::Success) return first_order;
  constexpr double kSpread = 1.7320508075688772;  // √(n + κ), n = 2, κ = 1
  constexpr double kWeightMean = 1.0 / 3.0;       // κ / (n + κ)
  constexpr double kWeightPoint = 1.0 / 6.0;      // 1 / (2 (n + κ))
  const Eigen::Matrix2d L = llt.matrixL();
  std::array<Eigen::Vector2d, 4> offsets;
  std::array<double, 4> values{};
  double mean = kWeightMean * first_order.value;
  for (int k = 0; k < 4; ++k) {
    offsets[k] = (k % 2 == 0 ? kSpread : -kSpread) * L.col(k / 2);
    State point = x;
    point.head<2>() += offsets[k];
    values[k] = at(point).value;
    if (!std::isfinite(values[k])) return first_order;
    mean += kWeightPoint * values[k];
  }
  // Φ = var(h), Ψ = Cov(p, h) over the points; H_pos = Ψᵀ P_pos⁻¹, Ω = Φ − Ψᵀ P_pos⁻¹ Ψ.
  const double d0 = first_order.value - mean;
  double phi = kWeightMean * d0 * d0;
  Eigen::Vector2d psi = Eigen::Vector2d::Zero();
  for (int k = 0; k < 4; ++k) {
    const double d = values[k] - mean;
    phi += kWeightPoint * d * d;
    psi += kWeightPoint * d * offsets[k];
  }
  const Eigen::Vector2d gain = llt.solve(psi);  // P_pos⁻¹ Ψ
  ScalarPrediction out = first_order;
  out.value = mean;
  out.H(kPe) = gain.x();
  out.H(kPn) = gain.y();
  out.variance = first_order.variance + std::max(phi - psi.dot(gain), 0.0);
  return out;
}

}  // namespace tagnav::estimators::tight
