#pragma once
/// \file
/// The filter of the `tight` method (docs/methods/tight.md): an EKF on the 8-state model of
/// tight_model.hpp with one scalar update per reading (Huber reweighting, χ² gate), and the
/// bookkeeping of the fixed-interval / fixed-lag RTS smoother: across each output interval it
/// carries the previous epoch's state jointly with the current one (the cross-covariance
/// C = Cov(x_k, x_{k−1} | Z_1:k)), so that readings at their own times between epochs keep
/// the smoother exact (tight_smoother.hpp).

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "tagnav/estimators/tight_model.hpp"

namespace tagnav::estimators::tight {

/// Robust update settings of one scalar row.
struct RowNoise {
  double sigma = 1.0;     ///< 1σ of the measurement, > 0
  double huber_k = 0.0;   ///< Huber threshold in σ of the innovation; 0 = Gaussian
  double gate_nis = 0.0;  ///< χ² (1 dof) gate on the NIS; 0 = off
  bool angle = false;     ///< residual wrapped to (−π, π]
  /// true: a pseudo-measurement (the road surface): the row adds only its residual term
  /// −½ y²/S to log_likelihood(), not the normalisation −½ ln(2π S). A row only some
  /// hypotheses get must not reward them for getting it: the road offset row, applied to
  /// the hypotheses at the road's edge alone, gave each of them −½ ln(2π S) ≈ +0.6 per
  /// epoch (docs/methods/tight.md "Session 12"); its residual still costs a hypothesis the
  /// readings push off the road.
  bool pseudo = false;
};

/// An error that several rows share (docs/methods/tight.md "Session 10"): a tag's RSSI offset
/// (its own r(1) and the law's model error at its geometry) is in every antenna's reading of
/// it and in its next packets, so those rows are not independent. The filter carries it as a
/// Schmidt "consider" state: its cross-covariance with the state is propagated and updated,
/// its value is never estimated (zero mean, its prior variance kept), so its rows count
/// once for what they share. It is opened at its first row and forgotten (marginalised:
/// its column dropped) once `forget_m` has been travelled without a row of it.
struct SharedError {
  std::size_t id = 0;            ///< which error (the caller's key, e.g. a tag's index)
  double variance = 0.0;         ///< prior variance [unit² of the row], > 0
  double decorrelation_m = 0.0;  ///< Gauss–Markov length in distance travelled [m]; 0 = constant
  double forget_m = 0.0;         ///< dropped after this distance without a row [m], > 0
};

/// What one scalar update did.
struct RowOutcome {
  bool applied = false;
  bool gated = false;   ///< refused by the χ² gate
  bool failed = false;  ///< non-positive or non-finite innovation variance
  double nis = 0.0;     ///< y² / S (before reweighting)
  /// Robust log-likelihood of the innovation (Huber-penalised Gaussian; a gated row costs
  /// the gate), used to score start hypotheses.
  double log_likelihood = 0.0;
};

/// One output epoch of the filter with what the smoother needs.
struct EpochRecord {
  double t = 0.0;
  State x = State::Zero();              ///< x_k|k
  StateMatrix P = StateMatrix::Zero();  ///< P_k|k
  bool has_previous = false;            ///< false for the first epoch
  State x_previous = State::Zero();     ///< x_k−1|k (previous epoch given readings to k)
  StateMatrix P_previous = StateMatrix::Zero();
  StateMatrix C = StateMatrix::Zero();  ///< Cov(x_k, x_k−1 | Z_1:k)
  int signals_used = 0;                 ///< RSSI rows applied in (t_k−1, t_k]
};

/// EKF with scalar rows and the smoother's lag bookkeeping.
class TightFilter {
 public:
  TightFilter(const State& x, const StateMatrix& P, const ProcessNoise& noise);
  /// The model error of the steps to come (the start search's commit:
  /// Start::committed_q_yaw_rad2ps).
  void set_process_noise(const ProcessNoise& noise) { noise_ = noise; }

  /// Time update over dt >= 0 with the IMU input held (zero-order hold).
  void predict(const ImuInput& u, double dt);
  /// One scalar row: z measured, prediction from the models; `shared` (optional) is the
  /// error the row shares with other rows (z = h(x) + o + v, o that error).
  RowOutcome update(const ScalarPrediction& prediction, double z, const RowNoise& noise,
                    const SharedError* shared = nullptr);
  /// Closes the current output epoch at time t (the filter must be at t) and starts the next.
  [[nodiscard]] EpochRecord close_epoch(double t);
  /// Moves the position by `delta` (ENU [m]), and the lagged epoch's with it: the track
  /// since the last epoch is translated, P and the cross-covariance are kept (the fringe
  /// scan's correction of a wrong lock, TightOptions::Lock).
  /// regress: the other states move too, by their regression on the position under P
  /// (Δx = P_x,p P_p⁻¹ δ: the speed and wheel scale that carried the filter off the track move
  /// back with it); P is kept either way.
  void shift_position(const Eigen::Vector2d& delta, bool regress = false);
  /// Whether the previous epoch is carried for the smoother (default true); a filter whose
  /// epochs are not smoothed skips that bookkeeping (its filtered output is unchanged).
  void set_track_lag(bool track) noexcept { track_lag_ = track; }
  /// Shared errors currently carried (SharedError).
  [[nodiscard]] std::size_t shared_errors() const noexcept { return shared_.size(); }
  /// Adds to the RSSI rows counted in the current epoch.
  void count_signal() { ++signals_in_epoch_; }

  [[nodiscard]] const State& state() const noexcept { return x_; }
  [[nodiscard]] const StateMatrix& covariance() const noexcept { return P_; }
  /// Σ robust log-likelihood of all rows so far.
  [[nodiscard]] double log_likelihood() const noexcept { return log_likelihood_; }
  /// Symmetrises P and restores positive-definiteness after a numerical failure (returns
  /// true when P had to be repaired).
  bool repair();

 private:
  State x_;
  StateMatrix P_;
  ProcessNoise noise_;
  bool has_epoch_ = false;
  State x_lag_ = State::Zero();
  StateMatrix P_lag_ = StateMatrix::Zero();
  StateMatrix C_ = StateMatrix::Zero();  ///< Cov(x_current, x_lag)
  int signals_in_epoch_ = 0;
  double log_likelihood_ = 0.0;
  bool track_lag_ = true;
  // Shared errors (SharedError): Cov(x, o) and Cov(x_lag, o) of each, and the distance
  // travelled (odometer_m_) at its last row.
  struct Shared {
    SharedError error;
    double last_odometer_m = 0.0;
    Eigen::Matrix<double, kStateDim, 1> c = Eigen::Matrix<double, kStateDim, 1>::Zero();
    Eigen::Matrix<double, kStateDim, 1> c_lag = Eigen::Matrix<double, kStateDim, 1>::Zero();
  };
  std::vector<Shared> shared_;
  // The entry of `error` (forgetting the stale ones first), opened at its first row.
  Shared* shared_entry(const SharedError& error);
  double odometer_m_ = 0.0;  ///< distance travelled by the estimate [m]
};

}  // namespace tagnav::estimators::tight
