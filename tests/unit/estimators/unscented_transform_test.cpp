// The closed-form unscented time update of the Song motion model
// (MotionModel::unscented_transform, filter::UnscentedTransformModel; issue 17) against the
// sigma-point recursion it replaces: propagated points, weighted means, weighted outer
// products, in long double; the UKF on it against the UKF on the points; and the cases where
// it declines.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "tagnav/estimators/song_measurements.hpp"
#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/filter/sigma_points.hpp"
#include "tagnav/filter/ukf.hpp"

namespace tagnav::estimators::song {
namespace {

constexpr int kPoints = 2 * kStateDim + 1;
using LongState = Eigen::Matrix<long double, kStateDim, 1>;
using LongMatrix = Eigen::Matrix<long double, kStateDim, kStateDim>;

// The model without its closed form: the UKF propagates the 11 points (predict_points).
struct PointsOnly {
  static constexpr int kStateDim = song::kStateDim;
  using State = song::State;
  using Input = MotionInput;
  MotionModel model;
  static constexpr bool is_angle(int i) { return MotionModel::is_angle(i); }
  State predict(const State& x, const Input& u, double dt) const { return model.predict(x, u, dt); }
  StateMatrix noise(const State& x, const Input& u, double dt) const {
    return model.noise(x, u, dt);
  }
  void predict_points(Eigen::Matrix<double, kStateDim, kPoints>& points, const Input& u,
                      double dt) const {
    model.predict_points(points, u, dt);
  }
};
static_assert(filter::UnscentedTransformModel<MotionModel>);
static_assert(!filter::UnscentedTransformModel<PointsOnly>);

StateMatrix random_covariance(std::mt19937& rng, double yaw_sigma) {
  std::normal_distribution<double> n(0.0, 1.0);
  StateMatrix A;
  for (int i = 0; i < kStateDim * kStateDim; ++i) A(i) = n(rng);
  const filter::Vector<kStateDim> scale(3.0, 3.0, 0.8, 0.8, yaw_sigma);
  StateMatrix P =
      scale.asDiagonal() * (0.2 * A * A.transpose() + StateMatrix::Identity()) * scale.asDiagonal();
  return 0.5 * (P + P.transpose());
}

// The sigma-point recursion in long double: points from L, f per point with std::cos/sin,
// weighted means (the heading's spread is small here: its arithmetic mean is the circular
// one), weighted outer products of the deviations.
void reference_transform(const MotionModel&, const State& x, const StateMatrix& L,
                         const filter::MerweSigmaPoints<kStateDim>& sigma, const MotionInput& u,
                         double dt, LongState& mean, LongMatrix& cov) {
  Eigen::Matrix<long double, kStateDim, kPoints> f;
  const long double c = sigma.scale();
  for (int i = 0; i < kPoints; ++i) {
    LongState p = x.cast<long double>();
    if (i >= 1 && i <= kStateDim) p += c * L.col(i - 1).cast<long double>();
    if (i > kStateDim) p -= c * L.col(i - 1 - kStateDim).cast<long double>();
    const long double ae = u(0) * std::cos(p(kYaw)) - u(1) * std::sin(p(kYaw));
    const long double an = u(0) * std::sin(p(kYaw)) + u(1) * std::cos(p(kYaw));
    f(kPe, i) = p(kPe) + p(kVe) * dt + 0.5L * ae * dt * dt;
    f(kPn, i) = p(kPn) + p(kVn) * dt + 0.5L * an * dt * dt;
    f(kVe, i) = p(kVe) + ae * dt;
    f(kVn, i) = p(kVn) + an * dt;
    f(kYaw, i) = p(kYaw) + u(2) * dt;  // not wrapped: the spread is far from ±π
  }
  mean = f * sigma.mean_weights().cast<long double>();
  cov.setZero();
  for (int i = 0; i < kPoints; ++i) {
    const LongState d = f.col(i) - mean;
    cov += static_cast<long double>(sigma.covariance_weights()(i)) * d * d.transpose();
  }
}

TEST(UnscentedTransform, EqualsTheSigmaPointRecursionToRoundOff) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  MotionModel model;
  for (const filter::MerweParameters parameters :
       {filter::MerweParameters{}, filter::MerweParameters{0.5, 2.0, 1.0}}) {
    const filter::MerweSigmaPoints<kStateDim> sigma(parameters);
    for (int trial = 0; trial < 300; ++trial) {
      const State x(500.0 * v(rng), 500.0 * v(rng), 15.0 * v(rng), 15.0 * v(rng), 1.5 * v(rng));
      const StateMatrix P = random_covariance(rng, 0.02 + 0.03 * (trial % 3));
      StateMatrix L;
      ASSERT_TRUE(filter::detail::cholesky_lower(P, L));
      const MotionInput u(2.0 * v(rng), 1.0 * v(rng), 0.3 * v(rng));
      const double dt = trial % 2 == 0 ? 0.01 : 0.1;
      State mean;
      StateMatrix cov;
      ASSERT_TRUE(model.unscented_transform(x, P, L, sigma.scale(), sigma.mean_weights()(0),
                                            sigma.covariance_weights()(0),
                                            sigma.covariance_weights()(1), u, dt, mean, cov));
      LongState mean_ref;
      LongMatrix cov_ref;
      reference_transform(model, x, L, sigma, u, dt, mean_ref, cov_ref);
      // Positions of O(500) m and covariances of O(10): a few ulps of each (the closed form
      // avoids the deviations' cancellation; the recursion in double has ~1e-13 m of it).
      EXPECT_LT((mean.cast<long double>() - mean_ref).cwiseAbs().maxCoeff(), 1e-12L) << trial;
      EXPECT_LT((cov.cast<long double>() - cov_ref).cwiseAbs().maxCoeff(),
                1e-14L * (1.0L + cov_ref.cwiseAbs().maxCoeff()))
          << trial;
    }
  }
}

TEST(UnscentedTransform, DeclinesAWideHeadingSpread) {
  std::mt19937 rng(4);
  MotionModel model;
  const filter::MerweSigmaPoints<kStateDim> sigma;
  const StateMatrix P = random_covariance(rng, 0.5);  // c σψ ≈ 1.1 rad > 0.5 rad
  StateMatrix L;
  ASSERT_TRUE(filter::detail::cholesky_lower(P, L));
  State mean;
  StateMatrix cov;
  EXPECT_FALSE(model.unscented_transform(
      State::Zero(), P, L, sigma.scale(), sigma.mean_weights()(0), sigma.covariance_weights()(0),
      sigma.covariance_weights()(1), MotionInput(1, 0, 0.1), 0.01, mean, cov));
  // The UKF then propagates the points: the same numbers as the UKF without the closed form.
  filter::Ukf<MotionModel> closed(model, State::Zero(), P);
  filter::Ukf<PointsOnly> points(PointsOnly{model}, State::Zero(), P);
  ASSERT_TRUE(closed.predict(MotionInput(1, 0, 0.1), 0.01).ok());
  ASSERT_TRUE(points.predict(MotionInput(1, 0, 0.1), 0.01).ok());
  EXPECT_TRUE(closed.state() == points.state());
  EXPECT_TRUE(closed.covariance() == points.covariance());
}

// The UKF on the closed form vs on the points over a drive of predicts and wheel + compass
// updates (ranges once a second): round-off only.
TEST(UnscentedTransform, UkfOnTheClosedFormEqualsTheUkfOnThePoints) {
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  const State x0(10.0, -5.0, 8.0, 1.0, 0.3);
  const StateMatrix P0 =
      filter::Vector<kStateDim>(4.0, 4.0, 0.5, 0.5, 0.01).asDiagonal().toDenseMatrix();
  filter::Ukf<MotionModel> closed(MotionModel{}, x0, P0);
  filter::Ukf<PointsOnly> points(PointsOnly{}, x0, P0);
  double max_x = 0.0;
  double max_p = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const MotionInput u(0.3 * n(rng), 0.2 * n(rng), 0.05 * n(rng));
    ASSERT_TRUE(closed.predict(u, 0.01).ok());
    ASSERT_TRUE(points.predict(u, 0.01).ok());
    FusionMeasurement m;
    m.has_wheel = true;
    m.wheel_speed_mps = 8.0 + 0.1 * n(rng);
    m.has_compass = k % 10 == 0;
    m.compass_yaw_rad = 0.3 + 0.03 * n(rng);
    if (k % 100 == 0) {
      RangeObservation r;
      r.p_tag_enu = Eigen::Vector3d(closed.state()(kPe) + 5.0, closed.state()(kPn) + 3.0, 4.0);
      r.range_m = 6.5 + 0.3 * n(rng);
      m.ranges.push_back(r);
    }
    ASSERT_TRUE(update_with_measured(closed, m).applied());
    ASSERT_TRUE(update_with_measured(points, m).applied());
    max_x = std::max(max_x, (closed.state() - points.state()).cwiseAbs().maxCoeff());
    max_p = std::max(max_p, (closed.covariance() - points.covariance()).cwiseAbs().maxCoeff());
  }
  // 2 000 steps of round-off on positions of O(200) m (ulp 3e-14) and covariance entries up
  // to ~2e2 (ulp 2.8e-14). Re-pinned in session 10 (filter::cos_sin, within 1 ulp of the
  // library's cos / sin, moved this seed's max_p from 3.1e-12 to 1.03e-11): the same drive on
  // seeds 1–12 gives max_p 4.4e-12 – 3.2e-11 with the library functions (session 9's code)
  // and 6.1e-12 – 2.2e-11 with cos_sin, max_x 8.5e-12 – 1.05e-11 with both, so the old
  // 1e-11 held on seed 8 by luck. Each step's closed form is checked against the long-double
  // sigma-point recursion above (EqualsTheSigmaPointRecursionToRoundOff); this
  // bound is their accumulation: 5e-11 ≈ 2e-13 of the largest entry, ~1 800 ulps of it.
  constexpr double kStateTol = 1e-10;
  constexpr double kCovarianceTol = 5e-11;
  EXPECT_LT(max_x, kStateTol);
  EXPECT_LT(max_p, kCovarianceTol);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.2g / %.2g", max_x, max_p);
  RecordProperty("max_state_covariance_difference", buffer);
}

}  // namespace
}  // namespace tagnav::estimators::song
