#include "tagnav/estimators/tight_filter.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::tight {
namespace {

// Floor on the eigenvalues when P has to be repaired (a variance of 1e-12 in the unit of
// each state: far below any physical uncertainty, far above round-off of O(1) entries).
constexpr double kMinEigenvalue = 1e-12;

// F M, skipping F's zero entries: the transition is the identity plus ten terms
// (tight_model.cpp propagate), so this is O(n²) where a dense 8 x 8 product is n³.
StateMatrix transition_times(const StateMatrix& F, const StateMatrix& M) {
  StateMatrix out = StateMatrix::Zero();
  for (int i = 0; i < kStateDim; ++i) {
    for (int j = 0; j < kStateDim; ++j) {
      if (F(i, j) != 0.0) out.row(i) += F(i, j) * M.row(j);
    }
  }
  return out;
}

}  // namespace

TightFilter::TightFilter(const State& x, const StateMatrix& P, const ProcessNoise& noise)
    : x_(x), P_(P), noise_(noise) {}

void TightFilter::predict(const ImuInput& u, double dt) {
  if (!(dt > 0.0)) return;
  StateMatrix F;
  const State previous = x_;
  x_ = propagate(previous, u, dt, &F);
  // F P Fᵀ = (F (F P)ᵀ)ᵀ from F's few non-zero terms (a dense 8 x 8 product takes Eigen's
  // blocked GEMM path, sized at run time: it was a third of a 1-hour locate).
  const StateMatrix FP = transition_times(F, P_);
  P_ = transition_times(F, FP.transpose()).transpose() + process_noise(previous, noise_, dt);
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  // Cov(x', x_lag) = F Cov(x, x_lag): the noise is independent of x_lag.
  if (has_epoch_) C_ = transition_times(F, C_);
}

RowOutcome TightFilter::update(const ScalarPrediction& prediction, double z,
                               const RowNoise& noise) {
  RowOutcome outcome;
  double y = z - prediction.value;
  if (noise.angle) y = math::wrap_angle(y);
  const Eigen::Matrix<double, kStateDim, 1> PHt = P_ * prediction.H.transpose();
  const double hph = prediction.H.dot(PHt);
  const double r = noise.sigma * noise.sigma;
  double S = hph + r;
  if (!(S > 0.0) || !std::isfinite(S) || !std::isfinite(y)) {
    outcome.failed = true;
    return outcome;
  }
  outcome.nis = y * y / S;
  const double e = std::sqrt(outcome.nis);
  const double log_norm = -0.5 * std::log(2.0 * std::numbers::pi * S);
  if (noise.gate_nis > 0.0 && outcome.nis > noise.gate_nis) {
    outcome.gated = true;
    outcome.log_likelihood = log_norm - 0.5 * noise.gate_nis;
    log_likelihood_ += outcome.log_likelihood;
    return outcome;
  }
  double r_eff = r;
  if (noise.huber_k > 0.0 && e > noise.huber_k) {
    // Huber: weight k/|e| on the residual = the measurement variance inflated by |e|/k
    // (one IRLS step at the prior; [Huber64]).
    r_eff = r * e / noise.huber_k;
    outcome.log_likelihood =
        log_norm - 0.5 * (2.0 * noise.huber_k * e - noise.huber_k * noise.huber_k);
    S = hph + r_eff;
  } else {
    outcome.log_likelihood = log_norm - 0.5 * outcome.nis;
  }
  log_likelihood_ += outcome.log_likelihood;
  const Eigen::Matrix<double, kStateDim, 1> K = PHt / S;
  x_ += K * y;
  x_(kYaw) = math::wrap_angle(x_(kYaw));
  // Joseph form for a scalar row, (I − K H) P (I − K H)^T + K r K^T, expanded with H P = PHtᵀ
  // (P symmetric): P − K PHtᵀ − PHt Kᵀ + (H P Hᵀ + r) K Kᵀ — the same matrix from outer
  // products, O(n²) instead of two n³ products.
  P_.noalias() -= K * PHt.transpose();
  P_.noalias() -= PHt * K.transpose();
  P_.noalias() += (hph + r_eff) * K * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  if (has_epoch_) {
    // The lagged state x_lag is updated by the same innovation: its gain is Cov(x_lag, y)/S.
    const Eigen::Matrix<double, kStateDim, 1> CtHt = C_.transpose() * prediction.H.transpose();
    const Eigen::Matrix<double, kStateDim, 1> K_lag = CtHt / S;
    x_lag_ += K_lag * y;
    x_lag_(kYaw) = math::wrap_angle(x_lag_(kYaw));
    P_lag_ -= K_lag * S * K_lag.transpose();
    P_lag_ = 0.5 * (P_lag_ + P_lag_.transpose()).eval();
    C_ -= K * S * K_lag.transpose();
  }
  outcome.applied = true;
  return outcome;
}

void TightFilter::shift_position(const Eigen::Vector2d& delta) {
  x_.head<2>() += delta;
  if (has_epoch_) x_lag_.head<2>() += delta;
}

EpochRecord TightFilter::close_epoch(double t) {
  EpochRecord record;
  record.t = t;
  record.x = x_;
  record.P = P_;
  record.signals_used = signals_in_epoch_;
  if (has_epoch_) {
    record.has_previous = true;
    record.x_previous = x_lag_;
    record.P_previous = P_lag_;
    record.C = C_;
  }
  has_epoch_ = true;
  x_lag_ = x_;
  P_lag_ = P_;
  C_ = P_;  // Cov(x_k, x_k) at the start of the next interval
  signals_in_epoch_ = 0;
  return record;
}

bool TightFilter::repair() {
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  const Eigen::LLT<StateMatrix> llt(P_);
  if (llt.info() == Eigen::Success && P_.allFinite()) return false;
  const Eigen::SelfAdjointEigenSolver<StateMatrix> eigen(P_);
  Eigen::Matrix<double, kStateDim, 1> values = eigen.eigenvalues();
  for (int i = 0; i < kStateDim; ++i) {
    values(i) = std::isfinite(values(i)) ? std::max(values(i), kMinEigenvalue) : kMinEigenvalue;
  }
  P_ = eigen.eigenvectors() * values.asDiagonal() * eigen.eigenvectors().transpose();
  return true;
}

}  // namespace tagnav::estimators::tight
