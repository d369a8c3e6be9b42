// Validation (a) of docs/bound.md: on a linear-Gaussian model the PCRB recursion equals the
// Kalman filter covariance (filtering) and the RTS smoother covariance (smoothing) exactly.
#include "tagnav/bound/information_recursion.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <vector>

namespace tagnav::bound {
namespace {

constexpr int kN = 4;  // [px, py, vx, vy]
using Matrix = Eigen::Matrix<double, kN, kN>;
using Vector = Eigen::Matrix<double, kN, 1>;

// Round-off of ~1000 4x4 products on entries of order 1-100.
constexpr double kExactTolerance = 1e-9;

constexpr double kDt = 0.1;
constexpr double kAccelPsd = 0.3;

Matrix transition_matrix() {
  Matrix F = Matrix::Identity();
  F(0, 2) = F(1, 3) = kDt;
  return F;
}

Matrix process_noise() {
  // White-acceleration (continuous) constant-velocity model, exact discretisation.
  Matrix Q = Matrix::Zero();
  for (int axis = 0; axis < 2; ++axis) {
    Q(axis, axis) = kAccelPsd * kDt * kDt * kDt / 3.0;
    Q(axis, axis + 2) = Q(axis + 2, axis) = kAccelPsd * kDt * kDt / 2.0;
    Q(axis + 2, axis + 2) = kAccelPsd * kDt;
  }
  return Q;
}

struct ScalarMeasurement {
  Vector h;
  double variance;
};

// The reference: the textbook Kalman covariance recursion written out independently of the
// bound's rank-one form (gain K = P h / (h^T P h + r), Joseph update
// P = (I - K h^T) P (I - K h^T)^T + K r K^T).
class TextbookKalman {
 public:
  explicit TextbookKalman(const Matrix& P0) : P_(P0) {}
  void predict(const Matrix& F, const Matrix& Q) { P_ = F * P_ * F.transpose() + Q; }
  void update(const ScalarMeasurement& m) {
    const double s = m.h.dot(P_ * m.h) + m.variance;
    const Vector K = P_ * m.h / s;
    const Matrix I_KH = Matrix::Identity() - K * m.h.transpose();
    P_ = I_KH * P_ * I_KH.transpose() + K * m.variance * K.transpose();
  }
  [[nodiscard]] const Matrix& covariance() const { return P_; }

 private:
  Matrix P_;
};

// Measurements of a varying geometry: direction cosines of a bearing that turns with k.
std::vector<ScalarMeasurement> measurements_at(int k) {
  std::vector<ScalarMeasurement> out;
  if (k % 3 == 0) {
    const double angle = 0.3 * k;
    Vector h = Vector::Zero();
    h(0) = std::cos(angle);
    h(1) = std::sin(angle);
    out.push_back({h, 0.5 + 0.1 * (k % 5)});
  }
  if (k % 7 == 0) {
    Vector h = Vector::Zero();
    h(2) = 1.0;  // a speed sensor
    out.push_back({h, 0.04});
  }
  return out;
}

Matrix prior() {
  Vector d;
  d << 25.0, 16.0, 4.0, 1.0;
  return d.asDiagonal();
}

constexpr int kSteps = 200;

TEST(ForwardRecursion, EqualsKalmanCovarianceOnLinearGaussianModel) {
  ForwardRecursion<kN> bound(prior());
  TextbookKalman kalman(prior());
  for (int k = 1; k <= kSteps; ++k) {
    bound.predict(transition_matrix(), process_noise());
    kalman.predict(transition_matrix(), process_noise());
    for (const auto& m : measurements_at(k)) {
      bound.update(m.h, m.variance);
      kalman.update(m);
    }
    const double difference = (bound.covariance() - kalman.covariance()).cwiseAbs().maxCoeff();
    ASSERT_LT(difference, kExactTolerance) << "step " << k;
  }
}

TEST(BackwardInformation, SmoothedEqualsRtsCovariance) {
  // Forward: store filtered and predicted covariances; reference smoother = covariance-form
  // RTS (Rauch, Tung, Striebel 1965), written out independently here.
  const Matrix F = transition_matrix();
  const Matrix Q = process_noise();
  std::vector<Matrix> filtered, predicted;
  ForwardRecursion<kN> forward(prior());
  for (const auto& m : measurements_at(0)) forward.update(m.h, m.variance);
  filtered.push_back(forward.covariance());
  for (int k = 1; k <= kSteps; ++k) {
    forward.predict(F, Q);
    predicted.push_back(forward.covariance());
    for (const auto& m : measurements_at(k)) forward.update(m.h, m.variance);
    filtered.push_back(forward.covariance());
  }
  std::vector<Matrix> rts(filtered.size());
  rts.back() = filtered.back();
  for (int k = kSteps - 1; k >= 0; --k) {
    const auto ku = static_cast<std::size_t>(k);
    const Matrix C = filtered[ku] * F.transpose() * predicted[ku].inverse();
    rts[ku] = filtered[ku] + C * (rts[ku + 1] - predicted[ku]) * C.transpose();
  }
  BackwardInformation<kN> backward;
  for (int k = kSteps; k >= 0; --k) {
    const auto ku = static_cast<std::size_t>(k);
    const Matrix smoothed = backward.smoothed(filtered[ku]);
    ASSERT_LT((smoothed - rts[ku]).cwiseAbs().maxCoeff(), kExactTolerance) << "epoch " << k;
    // Smoothing never loses information: P_s <= P_f (eigenvalues of P_f - P_s >= 0).
    const Eigen::SelfAdjointEigenSolver<Matrix> gain(filtered[ku] - smoothed);
    EXPECT_GT(gain.eigenvalues().minCoeff(), -kExactTolerance);
    for (const auto& m : measurements_at(k)) backward.update(m.h, m.variance);
    if (k > 0) backward.retrodict(F, Q);
  }
}

TEST(BackwardInformation, SingularProcessNoiseAndUnusedStatesAreAllowed) {
  // A state with zero prior and no noise (an absent sensor's bias) stays exactly zero and
  // does not make the smoother singular.
  Matrix P0 = prior();
  P0(3, 3) = 0.0;
  Matrix F = transition_matrix();
  F(1, 3) = 0.0;
  Matrix Q = Matrix::Zero();
  Q(2, 2) = 0.01;
  ForwardRecursion<kN> forward(P0);
  BackwardInformation<kN> backward;
  Vector h = Vector::Zero();
  h(0) = 1.0;
  forward.predict(F, Q);
  forward.update(h, 1.0);
  backward.update(h, 1.0);
  backward.retrodict(F, Q);
  const Matrix smoothed = backward.smoothed(forward.covariance());
  EXPECT_TRUE(smoothed.allFinite());
  EXPECT_EQ(forward.covariance()(3, 3), 0.0);
  EXPECT_EQ(smoothed(3, 3), 0.0);
}

}  // namespace
}  // namespace tagnav::bound
