#pragma once
/// \file
/// The PCRB recursion of Tichavský, Muravchik and Nehorai (1998) [Tichavsky98] for a model
/// with additive Gaussian process noise, evaluated along one (true) trajectory:
///   x_{k+1} = f_k(x_k) + w_k,  w_k ~ N(0, Q_k),   z = h(x) + v,  E[(d log p / dx)^2] = H^T J H.
/// Along a given trajectory the expectations of the Jacobians are their values on it, and
/// Tichavský's information recursion J_{k+1} = D22 - D21 (J_k + D11)^-1 D12 equals the
/// Riccati recursion of the covariance P = J^-1 (their eq. (21)-(22) with D11 = F^T Q^-1 F,
/// D12 = -F^T Q^-1, D22 = Q^-1 + H^T R^-1 H). This class keeps the covariance form, which
/// allows a singular Q (a position driven only through the velocity) and states that are
/// not used (zero rows and columns, e.g. the bias of an absent sensor).
///
/// The smoothing bound (the inverse of the full-drive information matrix, marginalised to
/// one epoch) is the two-filter form of the information RTS smoother: a backward
/// information Y_k of the measurements after epoch k, Y_k = F^T (I + Y_{k+1} Q)^-1 Y_{k+1} F,
/// combined as P_s = (I + P_f Y)^-1 P_f. Neither form inverts P, Q or F.

#include <Eigen/Core>
#include <Eigen/LU>

namespace tagnav::bound {

/// Forward (filtering) recursion in covariance form over an N-dimensional state.
template <int N>
class ForwardRecursion {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;

  /// Starts from the prior covariance P0 (the inverse of the prior information J_0).
  explicit ForwardRecursion(const Matrix& P0) : P_(P0) {}

  /// x_{k+1} = F x_k + w, w ~ N(0, Q): P = F P F^T + Q.
  void predict(const Matrix& F, const Matrix& Q) {
    // Coefficient-based (lazy) products: for fixed sizes below ~16 they beat the blocked
    // GEMM kernel several times over.
    const Matrix FP = F.lazyProduct(P_);
    P_ = FP.lazyProduct(F.transpose()) + Q;
    P_ = (0.5 * (P_ + P_.transpose())).eval();
  }

  /// Adds one scalar measurement of Fisher information h h^T / variance (variance > 0).
  /// Rank-one form of P = (P^-1 + h h^T / r)^-1.
  void update(const Vector& h, double variance) {
    const Vector Ph = P_ * h;
    const double s = h.dot(Ph) + variance;
    P_.noalias() -= (Ph / s) * Ph.transpose();
    P_ = (0.5 * (P_ + P_.transpose())).eval();
  }

  [[nodiscard]] const Matrix& covariance() const noexcept { return P_; }

 private:
  Matrix P_;
};

/// Backward information of the measurements after the current time (two-filter smoother).
template <int N>
class BackwardInformation {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;

  BackwardInformation() : Y_(Matrix::Zero()) {}

  /// Adds a scalar measurement (at the current time) to the information.
  void update(const Vector& h, double variance) { Y_.noalias() += (h / variance) * h.transpose(); }

  /// Moves the information back over the step x_{k+1} = F x_k + w, w ~ N(0, Q):
  /// Y_k = F^T (I + Y_{k+1} Q)^-1 Y_{k+1} F (Y may be singular, Q may be singular).
  void retrodict(const Matrix& F, const Matrix& Q) {
    const Matrix M = Matrix::Identity() + Y_.lazyProduct(Q);
    const Matrix G = M.partialPivLu().solve(Y_);  // (I + Y Q)^-1 Y, symmetric
    const Matrix GF = G.lazyProduct(F);
    Y_ = F.transpose().lazyProduct(GF);
    Y_ = (0.5 * (Y_ + Y_.transpose())).eval();
  }

  /// Smoothed covariance from the filtered covariance P_f at the same time:
  /// (P_f^-1 + Y)^-1 = (I + P_f Y)^-1 P_f.
  [[nodiscard]] Matrix smoothed(const Matrix& P_filtered) const {
    const Matrix M = Matrix::Identity() + P_filtered * Y_;
    Matrix P = M.partialPivLu().solve(P_filtered);
    return 0.5 * (P + P.transpose());
  }

  [[nodiscard]] const Matrix& information() const noexcept { return Y_; }

 private:
  Matrix Y_;
};

}  // namespace tagnav::bound
