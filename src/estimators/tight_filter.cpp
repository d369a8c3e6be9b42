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

// The rows of F that carry the motion (pe, pn, v, ψ); the sensor-error rows below them are
// the identity (tight_model.cpp propagate: biases and scale are constant over a step).
constexpr int kMotionRows = kYaw + 1;

// F M, skipping F's zero entries: the transition is the identity plus ten terms, all in the
// motion rows (tight_model.cpp propagate), so this is O(n²) where a dense 8 x 8 product is
// n³, and the identity rows are a copy.
StateMatrix transition_times(const StateMatrix& F, const StateMatrix& M) {
  StateMatrix out;
  out.bottomRows<kStateDim - kMotionRows>() = M.bottomRows<kStateDim - kMotionRows>();
  for (int i = 0; i < kMotionRows; ++i) {
    out.row(i).setZero();
    for (int j = 0; j < kStateDim; ++j) {
      if (F(i, j) != 0.0) out.row(i) += F(i, j) * M.row(j);
    }
  }
  return out;
}

// F c for one column (a shared error's cross-covariance): only the motion rows move.
Eigen::Matrix<double, kStateDim, 1> transition_column(
    const StateMatrix& F, const Eigen::Matrix<double, kStateDim, 1>& c) {
  Eigen::Matrix<double, kStateDim, 1> out = c;
  out.head<kMotionRows>() = F.topRows<kMotionRows>() * c;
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
  if (has_epoch_ && track_lag_) C_ = transition_times(F, C_);
  // Cov(x', o) = F Cov(x, o) for every shared error (the noise is independent of o).
  for (Shared& shared : shared_) shared.c = transition_column(F, shared.c);
  odometer_m_ += 0.5 * std::abs(previous(kSpeed) + x_(kSpeed)) * dt;
}

TightFilter::Shared* TightFilter::shared_entry(const SharedError& error) {
  // Forget (marginalise) the errors not seen for their distance: the state never used their
  // value, so dropping the column is exact.
  std::erase_if(shared_, [&](const Shared& s) {
    return odometer_m_ - s.last_odometer_m > s.error.forget_m && s.error.id != error.id;
  });
  for (Shared& s : shared_) {
    if (s.error.id != error.id) continue;
    if (s.error.decorrelation_m > 0.0) {
      // Gauss–Markov in distance: o' = ρ o + √(1 − ρ²) σ w, so Cov(x, o') = ρ Cov(x, o).
      const double rho = std::exp(-(odometer_m_ - s.last_odometer_m) / s.error.decorrelation_m);
      s.c *= rho;
      s.c_lag *= rho;
    }
    s.error = error;
    s.last_odometer_m = odometer_m_;
    return &s;
  }
  Shared& opened = shared_.emplace_back();  // independent of the state so far
  opened.error = error;
  opened.last_odometer_m = odometer_m_;
  return &opened;
}

RowOutcome TightFilter::update(const ScalarPrediction& prediction, double z, const RowNoise& noise,
                               const SharedError* shared) {
  RowOutcome outcome;
  double y = z - prediction.value;
  if (noise.angle) y = math::wrap_angle(y);
  const Shared* own = shared != nullptr ? shared_entry(*shared) : nullptr;
  const Eigen::Matrix<double, kStateDim, 1> PHt = P_ * prediction.H.transpose();
  // M = Cov(x, y) and H P Hᵀ of the innovation y = H e + o + v: with a shared error o,
  // M = P Hᵀ + Cov(x, o) and the variance gains 2 H Cov(x, o) + var(o) (Schmidt-Kalman).
  Eigen::Matrix<double, kStateDim, 1> M = PHt;
  double hph = prediction.H.dot(PHt) + prediction.variance;
  if (own != nullptr) {
    M += own->c;
    hph += 2.0 * prediction.H.dot(own->c) + own->error.variance;
  }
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
    log_likelihood_ += noise.pseudo ? outcome.log_likelihood - log_norm : outcome.log_likelihood;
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
  log_likelihood_ += noise.pseudo ? outcome.log_likelihood - log_norm : outcome.log_likelihood;
  const Eigen::Matrix<double, kStateDim, 1> K = M / S;
  x_ += K * y;
  x_(kYaw) = math::wrap_angle(x_(kYaw));
  // Joseph form for a scalar row, (I − K H) P (I − K H)^T + K r K^T, expanded with H P = Mᵀ
  // (P symmetric): P − K Mᵀ − M Kᵀ + (H P Hᵀ + r) K Kᵀ — the same matrix from outer
  // products, O(n²) instead of two n³ products (with a shared error, the same form on the
  // state joint with it: M and H P Hᵀ as above).
  P_.noalias() -= K * M.transpose();
  P_.noalias() -= M * K.transpose();
  P_.noalias() += (hph + r_eff) * K * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  const bool lag = has_epoch_ && track_lag_;
  Eigen::Matrix<double, kStateDim, 1> K_lag = Eigen::Matrix<double, kStateDim, 1>::Zero();
  if (lag) {
    // The lagged state x_lag is updated by the same innovation: its gain is Cov(x_lag, y)/S.
    Eigen::Matrix<double, kStateDim, 1> CtHt = C_.transpose() * prediction.H.transpose();
    if (own != nullptr) CtHt += own->c_lag;
    K_lag = CtHt / S;
    x_lag_ += K_lag * y;
    x_lag_(kYaw) = math::wrap_angle(x_lag_(kYaw));
    P_lag_ -= K_lag * S * K_lag.transpose();
    P_lag_ = 0.5 * (P_lag_ + P_lag_.transpose()).eval();
    C_ -= K * S * K_lag.transpose();
  }
  // Cov(x', o_j) = Cov(x, o_j) − K Cov(y, o_j), Cov(y, o_j) = H Cov(x, o_j) (+ var(o) for
  // the row's own error: the errors are independent of each other and never updated).
  for (Shared& s : shared_) {
    const double cov_y = prediction.H.dot(s.c) + (&s == own ? s.error.variance : 0.0);
    s.c -= K * cov_y;
    if (lag) s.c_lag -= K_lag * cov_y;
  }
  outcome.applied = true;
  return outcome;
}

void TightFilter::shift_position(const Eigen::Vector2d& delta, bool regress) {
  State step = State::Zero();
  step.head<2>() = delta;
  if (regress) {
    const Eigen::LLT<Eigen::Matrix2d> llt(P_.topLeftCorner<2, 2>());
    if (llt.info() == Eigen::Success) {
      step = P_.leftCols<2>() * llt.solve(delta);
      step.head<2>() = delta;  // exact: the regression's own position block is the identity
    }
  }
  x_ += step;
  if (has_epoch_) x_lag_ += step;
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
  for (Shared& shared : shared_) shared.c_lag = shared.c;  // Cov(x_k, o) starts the interval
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
