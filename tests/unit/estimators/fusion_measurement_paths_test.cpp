// The fast paths of the Song stacked measurement (issue 17) against its plain ones: the fused
// h(x) + H call the EKF uses equals predict_into() and jacobian_into() bit for bit, the shared
// sincos per state equals the per-row predict_range() bit for bit, and the batched sigma-point
// prediction the UKF uses equals predict_into() per point (bit for bit for χ0 and the plus
// points, to round-off for the minus points, whose cos ψ, sin ψ come by angle addition). The
// filters on the fast paths equal the same filters on a wrapper that hides them.
#include <gtest/gtest.h>

#include <random>

#include "tagnav/estimators/song_measurements.hpp"
#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/sigma_points.hpp"
#include "tagnav/filter/ukf.hpp"

namespace tagnav::estimators::song {
namespace {

// cos, sin of ψ0 ± δ by angle addition vs directly: a few ulps of O(1) values, amplified by
// ranges and speeds of O(100): 1e-12 absolute leaves a margin of ~10x over what was measured.
constexpr double kAngleAdditionTol = 1e-12;

// A stacked measurement of `tags` ranges (lever arms, heights) plus the chosen vehicle rows.
FusionMeasurement make_measurement(int tags, bool wheel, bool lateral, bool compass,
                                   std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  FusionMeasurement m;
  m.geometry.vehicle_height_m = 1.2;
  for (int i = 0; i < tags; ++i) {
    RangeObservation r;
    r.tag_id = static_cast<io::TagId>(i + 1);
    r.p_tag_enu = Eigen::Vector3d(30.0 * u(rng), 30.0 * u(rng), 4.0 + u(rng));
    r.p_antenna_body = Eigen::Vector3d(1.5 * u(rng), 0.8 * u(rng), 0.5);
    r.range_m = 20.0 + 5.0 * u(rng);
    r.sigma_m = 1.0 + 0.5 * u(rng);
    m.ranges.push_back(r);
  }
  m.has_wheel = wheel;
  m.wheel_speed_mps = 12.0;
  m.has_nonholonomic = lateral;
  m.has_compass = compass;
  m.compass_yaw_rad = 0.4;
  return m;
}

State random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return (State() << 40.0 * u(rng), 40.0 * u(rng), 15.0 * u(rng), 15.0 * u(rng), 3.1 * u(rng))
      .finished();
}

// Every combination of 0-4 ranges and the three vehicle rows (at least one row).
template <typename Check>
void for_each_layout(Check&& check) {
  std::mt19937 rng(17);
  for (int tags = 0; tags <= 4; ++tags) {
    for (int rows = 0; rows < 8; ++rows) {
      if (tags == 0 && rows == 0) continue;
      const FusionMeasurement m =
          make_measurement(tags, (rows & 1) != 0, (rows & 2) != 0, (rows & 4) != 0, rng);
      for (int k = 0; k < 5; ++k) check(m, random_state(rng));
    }
  }
}

TEST(FusionMeasurementPaths, FusedPredictAndJacobianEqualTheSeparateCallsExactly) {
  for_each_layout([](const FusionMeasurement& m, const State& x) {
    const Eigen::VectorXd z = m.predict(x);
    const filter::MeasurementJacobian<kStateDim> H = m.jacobian(x);
    Eigen::VectorXd z_fused(m.size());
    filter::MeasurementJacobian<kStateDim> H_fused =
        filter::MeasurementJacobian<kStateDim>::Zero(m.size(), kStateDim);
    m.predict_jacobian_into(x, z_fused, H_fused);
    EXPECT_EQ(z_fused, z);
    EXPECT_EQ(H_fused, H);
  });
}

TEST(FusionMeasurementPaths, SharedSincosEqualsThePerRowRangeModelExactly) {
  for_each_layout([](const FusionMeasurement& m, const State& x) {
    const Eigen::VectorXd z = m.predict(x);
    const filter::MeasurementJacobian<kStateDim> H = m.jacobian(x);
    for (std::size_t i = 0; i < m.ranges.size(); ++i) {
      const RangePrediction p = predict_range(m.ranges[i], x(kPe), x(kPn), x(kYaw), m.geometry);
      const auto row = static_cast<Eigen::Index>(i);
      EXPECT_EQ(z(row), p.range_m);
      EXPECT_EQ(H(row, kPe), p.gradient(0));
      EXPECT_EQ(H(row, kPn), p.gradient(1));
      EXPECT_EQ(H(row, kYaw), p.gradient(2));
    }
    if (m.has_wheel) {  // S eq. (17), evaluated as before the shared sincos
      // With the models' cos ψ, sin ψ (filter::cos_sin since session 10, within 1 ulp of
      // std::cos / std::sin, tests/unit/filter/cos_sin_test.cpp): the row must be that exact sum.
      const auto row = static_cast<Eigen::Index>(m.ranges.size());
      const filter::CosSin cs = filter::cos_sin(x(kYaw));
      EXPECT_EQ(z(row), x(kVe) * cs.c + x(kVn) * cs.s);
    }
  });
}

TEST(FusionMeasurementPaths, BatchedSigmaPointPredictionEqualsPerPointPrediction) {
  const filter::MerweSigmaPoints<kStateDim> sigma;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for_each_layout([&](const FusionMeasurement& m, const State& x) {
    Eigen::Matrix<double, kStateDim, kStateDim> A;
    for (int i = 0; i < A.size(); ++i) A(i) = u(rng);
    const StateMatrix P = A * A.transpose() + 0.1 * StateMatrix::Identity();
    filter::MerweSigmaPoints<kStateDim>::Points points;
    ASSERT_TRUE(sigma.generate(x, P, points));
    Eigen::MatrixXd Z(m.size(), points.cols());
    m.predict_points_into(points, Z);
    for (int i = 0; i < points.cols(); ++i) {
      const Eigen::VectorXd zi = m.predict(State(points.col(i)));
      if (i == 0) {
        EXPECT_EQ(Z.col(i), zi) << i;  // χ0: the same sincos
      } else {  // both points of a pair by angle addition (pair_cos_sin_small_delta)
        EXPECT_LT((Z.col(i) - zi).cwiseAbs().maxCoeff(), kAngleAdditionTol) << i;
      }
    }
  });
}

TEST(FusionMeasurementPaths, AsymmetricPairTakesItsOwnSincos) {
  const FusionMeasurement m = [] {
    std::mt19937 rng(5);
    return make_measurement(2, true, true, false, rng);
  }();
  filter::MerweSigmaPoints<kStateDim>::Points points;
  points.setZero();
  for (int i = 0; i < points.cols(); ++i) {
    points.col(i) << 1.0 + i, -2.0 + 0.5 * i, 8.0, 3.0 - 0.2 * i, 0.1 * i - 0.5;  // no pairs
  }
  Eigen::MatrixXd Z(m.size(), points.cols());
  m.predict_points_into(points, Z);
  for (int i = 0; i < points.cols(); ++i) EXPECT_EQ(Z.col(i), m.predict(State(points.col(i))));
}

// The measurement without its fast paths (the filters then take the plain in-place calls).
struct PlainMeasurement {
  const FusionMeasurement* m;
  [[nodiscard]] Eigen::Index size() const { return m->size(); }
  [[nodiscard]] bool is_angle(Eigen::Index row) const { return m->is_angle(row); }
  void predict_into(const State& x, Eigen::Ref<Eigen::VectorXd> z) const { m->predict_into(x, z); }
  void jacobian_into(const State& x, Eigen::Ref<filter::MeasurementJacobian<kStateDim>> H) const {
    m->jacobian_into(x, H);
  }
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const { m->noise_into(R); }
  [[nodiscard]] Eigen::VectorXd predict(const State& x) const { return m->predict(x); }
  [[nodiscard]] filter::MeasurementJacobian<kStateDim> jacobian(const State& x) const {
    return m->jacobian(x);
  }
  [[nodiscard]] Eigen::MatrixXd noise() const { return m->noise(); }
};
static_assert(filter::FusedMeasurementModel<FusionMeasurement, kStateDim>);
static_assert(!filter::FusedMeasurementModel<PlainMeasurement, kStateDim>);

TEST(FusionMeasurementPaths, FiltersOnTheFastPathsEqualThePlainPaths) {
  std::mt19937 rng(11);
  std::vector<FusionMeasurement> stack;
  for (int k = 0; k < 30; ++k) {
    stack.push_back(make_measurement(k % 10 == 0 ? 3 : 0, true, k % 3 == 0, k % 5 == 0, rng));
  }
  const State x0 = (State() << 1.0, 2.0, 10.0, 1.0, 0.3).finished();
  const StateMatrix P0 = StateMatrix::Identity();
  const MotionInput u(0.3, 0.1, 0.05);
  filter::Ekf<MotionModel> ekf_fast(MotionModel{}, x0, P0);
  filter::Ekf<MotionModel> ekf_plain(MotionModel{}, x0, P0);
  filter::Ukf<MotionModel> ukf_fast(MotionModel{}, x0, P0);
  filter::Ukf<MotionModel> ukf_plain(MotionModel{}, x0, P0);
  for (const FusionMeasurement& m : stack) {
    const Eigen::VectorXd z = m.measured();
    ekf_fast.predict(u, 0.01);
    ekf_plain.predict(u, 0.01);
    ukf_fast.predict(u, 0.01);
    ukf_plain.predict(u, 0.01);
    ASSERT_TRUE(ekf_fast.update(m, z).applied());
    ASSERT_TRUE(ekf_plain.update(PlainMeasurement{&m}, z).applied());
    ASSERT_TRUE(ukf_fast.update(m, z).applied());
    ASSERT_TRUE(ukf_plain.update(PlainMeasurement{&m}, z).applied());
    EXPECT_EQ(ekf_fast.state(), ekf_plain.state());  // the same arithmetic
    EXPECT_EQ(ekf_fast.covariance(), ekf_plain.covariance());
    EXPECT_LT((ukf_fast.state() - ukf_plain.state()).cwiseAbs().maxCoeff(), kAngleAdditionTol);
    EXPECT_LT((ukf_fast.covariance() - ukf_plain.covariance()).cwiseAbs().maxCoeff(),
              kAngleAdditionTol);
  }
}

}  // namespace
}  // namespace tagnav::estimators::song
