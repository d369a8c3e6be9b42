// Song models: analytic Jacobians against central differences (the shared helper
// filter::numerical_jacobian) and a hand-worked case; the motion model's dt = 0 identity;
// multilateration on exact ranges.
#include <gtest/gtest.h>

#include <numbers>

#include "tagnav/estimators/song_common.hpp"
#include "tagnav/filter/numerical_jacobian.hpp"
#include "tagnav/filter/sigma_points.hpp"

namespace tagnav::estimators::song {
namespace {

constexpr double kPi = std::numbers::pi;
// Central differences, h = 1e-6 relative, on O(1..100) smooth functions: ~1e-8 absolute.
constexpr double kJacobianTol = 1e-6;

TEST(MotionModel, JacobiansMatchCentralDifferences) {
  MotionModel model;
  const MotionInput u(0.7, -0.4, 0.15);
  for (double yaw : {0.3, kPi - 1e-3, -kPi + 1e-3, -1.2}) {
    const State x = (State() << 10.0, -5.0, 8.0, 3.0, yaw).finished();
    for (double dt : {0.01, 0.1, 1.0}) {
      const auto f = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
        return model.predict(State(v), u, dt);
      };
      const Eigen::MatrixXd F =
          filter::numerical_jacobian(f, x, [](Eigen::Index i) { return i == kYaw; });
      EXPECT_LT((F - model.jacobian(x, u, dt)).cwiseAbs().maxCoeff(), kJacobianTol)
          << yaw << " " << dt;
      const auto g = [&](const Eigen::VectorXd& input) -> Eigen::VectorXd {
        return model.predict(x, MotionInput(input), dt);
      };
      const Eigen::MatrixXd G =
          filter::numerical_jacobian(g, u, [](Eigen::Index i) { return i == kYaw; });
      EXPECT_LT((G - model.input_jacobian(x, dt)).cwiseAbs().maxCoeff(), kJacobianTol);
    }
  }
}

TEST(MotionModel, HandWorkedStepAndZeroDt) {
  // Heading north (ψ = π/2), forward acceleration 2 m/s², yaw rate 0.1 rad/s, T = 0.5 s:
  // a_e = 0, a_n = 2; pn' = 0 + 4·0.5 + 0.5·2·0.25 = 2.25; vn' = 4 + 1 = 5; ψ' = π/2 + 0.05.
  MotionModel model;
  const State x = (State() << 0.0, 0.0, 0.0, 4.0, kPi / 2).finished();
  const State next = model.predict(x, MotionInput(2.0, 0.0, 0.1), 0.5);
  EXPECT_NEAR(next(kPe), 0.0, 1e-15);
  EXPECT_NEAR(next(kPn), 2.25, 1e-15);
  EXPECT_NEAR(next(kVn), 5.0, 1e-15);
  EXPECT_NEAR(next(kYaw), kPi / 2 + 0.05, 1e-15);  // ψ + ωz T (S eq. 16 erratum)
  EXPECT_EQ(model.predict(x, MotionInput(2.0, 1.0, 0.1), 0.0), x);
  EXPECT_EQ(model.noise(x, MotionInput::Zero(), 0.0), StateMatrix::Zero());
  EXPECT_TRUE(model.noise(x, MotionInput::Zero(), 0.1)
                  .isApprox(model.noise(x, MotionInput::Zero(), 0.1).transpose()));
}

TEST(MotionModel, BatchOfSigmaPointsEqualsPointByPointPrediction) {
  // Angle addition instead of sincos for the minus points: a few ulps of O(1..100) values.
  constexpr double kAngleAdditionRoundOff = 1e-12;
  MotionModel model;
  const MotionInput u(0.7, -0.4, 0.15);
  const filter::MerweSigmaPoints<kStateDim> sigma;
  StateMatrix P = StateMatrix::Identity();
  P(kYaw, kYaw) = 0.3;
  P(kYaw, kVe) = P(kVe, kYaw) = 0.2;  // correlated, so every column moves ψ
  for (double yaw : {0.3, kPi - 1e-3, -kPi + 1e-3, -1.2}) {
    const State x = (State() << 10.0, -5.0, 8.0, 3.0, yaw).finished();
    filter::MerweSigmaPoints<kStateDim>::Points points;
    ASSERT_TRUE(sigma.generate(x, P, points));
    auto batch = points;
    model.predict_points(batch, u, 0.1);
    for (int i = 0; i < points.cols(); ++i) {
      const State one = model.predict(points.col(i), u, 0.1);
      EXPECT_LT((batch.col(i) - one).cwiseAbs().maxCoeff(), kAngleAdditionRoundOff)
          << "yaw " << yaw << " point " << i;
    }
    // A set that is not ± symmetric in ψ takes the direct path: exactly predict().
    points(kYaw, 1) += 0.5;
    batch = points;
    model.predict_points(batch, u, 0.1);
    EXPECT_EQ(State(batch.col(1)), model.predict(points.col(1), u, 0.1));
    EXPECT_EQ(State(batch.col(1 + kStateDim)), model.predict(points.col(1 + kStateDim), u, 0.1));
  }
}

TEST(FusionMeasurement, JacobianMatchesCentralDifferences) {
  FusionMeasurement m;
  m.geometry.vehicle_height_m = 0.5;
  RangeObservation a;
  a.p_tag_enu = Eigen::Vector3d(3.0, 4.0, 2.0);
  a.p_antenna_body = Eigen::Vector3d(1.0, -0.5, 1.2);  // off-centre antenna: ∂h/∂ψ ≠ 0
  RangeObservation b;
  b.p_tag_enu = Eigen::Vector3d(-6.0, 1.0, 0.0);
  m.ranges = {a, b};
  m.has_wheel = true;
  m.has_compass = true;
  for (double yaw : {0.4, kPi - 1e-4, -kPi + 1e-4}) {
    const State x = (State() << 0.5, -0.2, 7.0, -2.0, yaw).finished();
    const auto h = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return m.predict(State(v)); };
    const Eigen::MatrixXd H =
        filter::numerical_jacobian(h, x, [&](Eigen::Index row) { return m.is_angle(row); });
    EXPECT_LT((H - m.jacobian(x)).cwiseAbs().maxCoeff(), kJacobianTol) << yaw;
  }
  EXPECT_EQ(m.size(), 4);
  EXPECT_TRUE(m.is_angle(3));
  EXPECT_FALSE(m.is_angle(2));
}

TEST(FusionMeasurement, NonholonomicRowMatchesCentralDifferencesAndIsTheLateralVelocity) {
  // GIVEN wheel + non-holonomic + compass rows (the pseudo-measurement is not in S); THEN the
  // analytic Jacobian matches central differences, the new row predicts the body-frame
  // lateral velocity (hand-worked: ψ = 90°, v = [ve, vn] = [1, 5] -> lateral −ve = −1),
  // measures 0, carries its σ², is not an angle row, and is not an input event.
  FusionMeasurement m;
  m.has_wheel = true;
  m.has_nonholonomic = true;
  m.nonholonomic_sigma_mps = 0.25;
  m.has_compass = true;
  for (double yaw : {0.4, kPi - 1e-4, -kPi + 1e-4, -1.2}) {
    const State x = (State() << 0.5, -0.2, 7.0, -2.0, yaw).finished();
    const auto h = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return m.predict(State(v)); };
    const Eigen::MatrixXd H =
        filter::numerical_jacobian(h, x, [&](Eigen::Index row) { return m.is_angle(row); });
    EXPECT_LT((H - m.jacobian(x)).cwiseAbs().maxCoeff(), kJacobianTol) << yaw;
  }
  const State x = (State() << 0.0, 0.0, 1.0, 5.0, kPi / 2).finished();
  const Eigen::VectorXd z = m.predict(x);
  ASSERT_EQ(m.size(), 3);
  EXPECT_NEAR(z(0), 5.0, 1e-12);   // along ψ (wheel)
  EXPECT_NEAR(z(1), -1.0, 1e-12);  // perpendicular to ψ, positive to the left
  EXPECT_EQ(m.measured()(1), 0.0);
  EXPECT_DOUBLE_EQ(m.noise()(1, 1), 0.25 * 0.25);
  EXPECT_FALSE(m.is_angle(1));
  EXPECT_TRUE(m.is_angle(2));
  EXPECT_EQ(m.events(), 2u);
}

TEST(PositionRangeMeasurement, HandWorkedJacobianUsesPnInTheSecondColumn) {
  // Tag at (3, 4), vehicle at the origin: D = 5, H = [(0 − 3)/5, (0 − 4)/5] = [−0.6, −0.8].
  // S §4.2 prints (pe − y_i)/D_i in the second column, which would give 0 − 4 with pe: the
  // same here by accident of pe = 0, so also check a point with pe ≠ pn.
  PositionRangeMeasurement m;
  RangeObservation tag;
  tag.p_tag_enu = Eigen::Vector3d(3.0, 4.0, 0.0);
  m.ranges = {tag};
  const auto H = m.jacobian(filter::Vector<2>(0.0, 0.0));
  EXPECT_NEAR(H(0, 0), -0.6, 1e-15);
  EXPECT_NEAR(H(0, 1), -0.8, 1e-15);
  const filter::Vector<2> x(6.0, 0.0);  // D = 5 again: H = [0.6, −0.8]
  EXPECT_NEAR(m.jacobian(x)(0, 1), -0.8, 1e-15);
  const auto h = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return m.predict(filter::Vector<2>(v));
  };
  EXPECT_LT((filter::numerical_jacobian(h, x) - m.jacobian(x)).cwiseAbs().maxCoeff(), kJacobianTol);
}

TEST(PredictRange, StaysFiniteWithTheTagAtTheAntenna) {
  RangeObservation tag;
  tag.p_tag_enu = Eigen::Vector3d(1.0, 2.0, 0.0);
  const RangePrediction p = predict_range(tag, 1.0, 2.0, 0.0, RangeGeometry{});
  EXPECT_EQ(p.range_m, 0.0);
  EXPECT_TRUE(p.gradient.allFinite());
}

TEST(Multilaterate, PlainEq38KeepsAWildFixThatTheDefaultRejects) {
  // GIVEN three nearly collinear tags (0.5 m off one line over 20 m) and ranges no point
  // can explain (1 m to tags 10 m apart); WHEN solved linearly (S's plain eq. 38,
  // max_iterations 0); THEN the solution lies far from every tag: the default rejects it
  // (no fix), reject_wild_fixes: false keeps it as S would.
  RangeGeometry geometry;
  geometry.horizontal = true;
  std::vector<RangeObservation> ranges;
  for (const Eigen::Vector3d& tag :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(20, 0.5, 0)}) {
    RangeObservation r;
    r.p_tag_enu = tag;
    r.range_m = 1.0;
    r.sigma_m = 1.0;
    ranges.push_back(r);
  }
  MultilaterationOptions plain;
  plain.max_iterations = 0;
  EXPECT_FALSE(multilaterate(ranges, geometry, 0.0, plain).ok);
  plain.reject_wild_fixes = false;
  const MultilaterationResult wild = multilaterate(ranges, geometry, 0.0, plain);
  ASSERT_TRUE(wild.ok);
  // Farther from every tag than the longest range + 3 sigma = 4 m: what the check catches.
  for (const auto& r : ranges) EXPECT_GT((wild.position - r.p_tag_enu.head<2>()).norm(), 4.0);
}

TEST(Multilaterate, RecoversThePositionFromExactRanges) {
  const Eigen::Vector2d truth(4.2, 0.7);
  RangeGeometry geometry;
  geometry.vehicle_height_m = 1.0;  // tags at 2.5 m: 3-D ranges
  std::vector<RangeObservation> ranges;
  for (const Eigen::Vector3d& tag : {Eigen::Vector3d(0, 3, 2.5), Eigen::Vector3d(6, 3, 2.5),
                                     Eigen::Vector3d(0, -3, 2.5), Eigen::Vector3d(6, -3, 2.5)}) {
    RangeObservation r;
    r.p_tag_enu = tag;
    r.range_m = (tag - Eigen::Vector3d(truth.x(), truth.y(), 1.0)).norm();
    r.sigma_m = 0.5;
    ranges.push_back(r);
  }
  const MultilaterationResult fix = multilaterate(ranges, geometry, 0.0, {});
  ASSERT_TRUE(fix.ok);
  EXPECT_LT((fix.position - truth).norm(), 1e-9);
  EXPECT_LT(fix.rms_residual_m, 1e-9);
  // Fewer than 3 ranges: no fix (S §6.3.1: i >= 3).
  EXPECT_FALSE(multilaterate({ranges[0], ranges[1]}, geometry, 0.0, {}).ok);
  // Collinear tags (one wall only): mirror ambiguity, no fix.
  std::vector<RangeObservation> one_wall = {ranges[0], ranges[1], ranges[0]};
  one_wall[2].p_tag_enu = Eigen::Vector3d(3, 3, 2.5);
  EXPECT_FALSE(multilaterate(one_wall, geometry, 0.0, {}).ok);
}

}  // namespace
}  // namespace tagnav::estimators::song
