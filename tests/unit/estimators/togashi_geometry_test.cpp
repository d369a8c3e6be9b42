// Tests of the geometric pieces of Togashi's method: T eq. (3), (4), (5), (7).
#include "tagnav/estimators/togashi_geometry.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::togashi {
namespace {

// Hand-worked cases involve a handful of operations on numbers of order 10: round-off ~1e-15.
constexpr double kExactTol = 1e-12;

TEST(TogashiPairwisePoint, InternalDividingPointHandWorked) {
  // Antenna at (1, 2, 0); tags at (0,0,0) and (4,0,0): d_a^2 = 5, d_b^2 = 13, L = 4,
  // x = (5 - 13 + 16) / 8 = 1, so Z = (1, 0, 0), between the tags.
  const PairPoint pair = pairwise_point({0, 0, 0}, std::sqrt(5.0), {4, 0, 0}, std::sqrt(13.0));
  ASSERT_EQ(pair.status, PairStatus::kOk);
  EXPECT_NEAR(pair.x_m, 1.0, kExactTol);
  EXPECT_NEAR(pair.point.x(), 1.0, kExactTol);
  EXPECT_NEAR(pair.point.y(), 0.0, kExactTol);
  EXPECT_NEAR(pair.point.z(), 0.0, kExactTol);
  EXPECT_NEAR(pair.length_m, 4.0, kExactTol);
  EXPECT_TRUE(pair.internal);
  EXPECT_TRUE(pair.circles_intersect);
}

TEST(TogashiPairwisePoint, ExternalDividingPointOnEitherSide) {
  // Antenna at (-2, 1, 0): d_a^2 = 5, d_b^2 = 37 -> x = (5 - 37 + 16) / 8 = -2 (beyond P_a).
  const PairPoint before = pairwise_point({0, 0, 0}, std::sqrt(5.0), {4, 0, 0}, std::sqrt(37.0));
  ASSERT_EQ(before.status, PairStatus::kOk);
  EXPECT_NEAR(before.x_m, -2.0, kExactTol);
  EXPECT_NEAR(before.point.x(), -2.0, kExactTol);
  EXPECT_FALSE(before.internal);
  // Antenna at (6, 1, 0): d_a^2 = 37, d_b^2 = 5 -> x = (37 - 5 + 16) / 8 = 6 (beyond P_b). The
  // paper's "otherwise" branch of eq. (3) has the sign of this case wrong; the unified form not.
  const PairPoint after = pairwise_point({0, 0, 0}, std::sqrt(37.0), {4, 0, 0}, std::sqrt(5.0));
  ASSERT_EQ(after.status, PairStatus::kOk);
  EXPECT_NEAR(after.point.x(), 6.0, kExactTol);
  EXPECT_NEAR(after.point.y(), 0.0, kExactTol);
  EXPECT_FALSE(after.internal);
}

TEST(TogashiPairwisePoint, EqualRadiiGiveTheMidpointWhateverTheRadius) {
  for (const double radius : {0.5, 1.0, 2.0, 5.0, 40.0}) {
    const PairPoint pair = pairwise_point({1, 2, 3}, radius, {5, 2, 3}, radius);
    ASSERT_EQ(pair.status, PairStatus::kOk);
    EXPECT_NEAR(pair.point.x(), 3.0, kExactTol) << "radius " << radius;
    EXPECT_NEAR(pair.point.y(), 2.0, kExactTol);
    EXPECT_NEAR(pair.point.z(), 3.0, kExactTol);
    EXPECT_TRUE(pair.internal);
    EXPECT_EQ(pair.circles_intersect, radius >= 2.0) << "radius " << radius;
  }
}

TEST(TogashiPairwisePoint, NonIntersectingCirclesStillGiveTheRadicalLinePoint) {
  // Disjoint circles (1 + 1.5 < 4): x = (1 - 2.25 + 16) / 8 = 1.84375.
  const PairPoint apart = pairwise_point({0, 0, 0}, 1.0, {4, 0, 0}, 1.5);
  ASSERT_EQ(apart.status, PairStatus::kOk);
  EXPECT_FALSE(apart.circles_intersect);
  EXPECT_NEAR(apart.x_m, 1.84375, kExactTol);
  EXPECT_TRUE(apart.internal);
  // One circle inside the other (|10 - 1| > 4): x = (100 - 1 + 16) / 8 = 14.375, external.
  const PairPoint nested = pairwise_point({0, 0, 0}, 10.0, {4, 0, 0}, 1.0);
  ASSERT_EQ(nested.status, PairStatus::kOk);
  EXPECT_FALSE(nested.circles_intersect);
  EXPECT_NEAR(nested.x_m, 14.375, kExactTol);
  EXPECT_FALSE(nested.internal);
}

TEST(TogashiPairwisePoint, CoincidentTagsAndBadDistancesAreRejected) {
  EXPECT_EQ(pairwise_point({1, 1, 1}, 2.0, {1, 1, 1}, 3.0).status, PairStatus::kCoincidentTags);
  EXPECT_EQ(pairwise_point({1, 1, 1}, 2.0, {1, 1, 1.0 + 1e-4}, 3.0).status,
            PairStatus::kCoincidentTags);
  EXPECT_EQ(pairwise_point({0, 0, 0}, std::nan(""), {1, 0, 0}, 3.0).status,
            PairStatus::kInvalidDistance);
  EXPECT_EQ(pairwise_point({0, 0, 0}, -1.0, {1, 0, 0}, 3.0).status, PairStatus::kInvalidDistance);
  EXPECT_EQ(pairwise_point({0, 0, 0}, 1.0, {1, 0, 0}, INFINITY).status,
            PairStatus::kInvalidDistance);
}

TEST(TogashiPairwisePoint, ExactDistancesGiveTheFootOfThePerpendicularIn3D) {
  // With exact ranges the antenna lies on the radical plane, so Z is its orthogonal
  // projection onto the tag line: the invariant that makes eq. (3) a 3-D method.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(-20.0, 20.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d p_a(coordinate(rng), coordinate(rng), coordinate(rng) / 10);
    const Eigen::Vector3d p_b(coordinate(rng), coordinate(rng), coordinate(rng) / 10);
    const Eigen::Vector3d antenna(coordinate(rng), coordinate(rng), 1.0);
    const PairPoint pair = pairwise_point(p_a, (antenna - p_a).norm(), p_b, (antenna - p_b).norm());
    ASSERT_EQ(pair.status, PairStatus::kOk);
    const Eigen::Vector3d unit = (p_b - p_a).normalized();
    const Eigen::Vector3d foot = p_a + unit.dot(antenna - p_a) * unit;
    // Coordinates up to 40 m, squared distances up to ~5e3: round-off ~1e-12 relative to L.
    EXPECT_LT((pair.point - foot).norm(), 1e-9) << "trial " << trial;
  }
}

// --- T eq. (4) --------------------------------------------------------------------------------

std::vector<double> log_products(const std::vector<std::pair<double, double>>& distances) {
  std::vector<double> logs;
  for (const auto& [d_a, d_b] : distances) logs.push_back(std::log(d_a * d_b));
  return logs;
}

TEST(TogashiDynamicWeights, SumToOneAndMatchTheDirectFormulaForSmallExponents) {
  const std::vector<std::pair<double, double>> distances = {
      {1.0, 2.0}, {3.0, 0.5}, {4.0, 4.0}, {0.8, 7.0}};
  const std::vector<double> logs = log_products(distances);
  for (const int m : {0, 1, 2, 3}) {
    const std::vector<double> weights = dynamic_weights(logs, m);
    double direct_sum = 0.0;
    for (const auto& [d_a, d_b] : distances) direct_sum += std::pow(d_a * d_b, -m);
    ASSERT_EQ(weights.size(), distances.size());
    EXPECT_NEAR(std::accumulate(weights.begin(), weights.end(), 0.0), 1.0, kExactTol);
    for (std::size_t i = 0; i < distances.size(); ++i) {
      const double direct = std::pow(distances[i].first * distances[i].second, -m) / direct_sum;
      EXPECT_NEAR(weights[i], direct, kExactTol) << "m " << m << " pair " << i;
    }
  }
}

TEST(TogashiDynamicWeights, NoOverflowUpTo40MetresAndExponent500) {
  // Naively 40^(-2*500) = 1e-1602 underflows and (0.1*0.1)^500 = 1e-1000... the log domain not.
  const std::vector<std::pair<double, double>> distances = {
      {40.0, 40.0}, {0.1, 0.1}, {0.1, 0.11}, {39.0, 1.0}};
  const std::vector<double> logs = log_products(distances);
  for (const int m : {0, 10, 100, 250, 500}) {
    const std::vector<double> weights = dynamic_weights(logs, m);
    double sum = 0.0;
    for (const double weight : weights) {
      ASSERT_TRUE(std::isfinite(weight)) << "m " << m;
      EXPECT_GE(weight, 0.0);
      sum += weight;
    }
    EXPECT_NEAR(sum, 1.0, kExactTol) << "m " << m;
  }
  // (0.01 / 0.011)^500 = 2e-21: the smallest product holds all the weight at m = 500.
  EXPECT_NEAR(dynamic_weights(logs, 500)[1], 1.0, 1e-15);
}

TEST(TogashiDynamicWeighting, ConvergesToTheSmallestProductPairAsTheExponentGrows) {
  // Near-tie: 0.9 x 6.5 = 5.85 is the smallest product, 2 x 3 = 6 the next, so the other
  // pairs fade as (5.85/6)^m; distances up to 40 m.
  const std::vector<std::pair<double, double>> distances = {
      {40.0, 38.0}, {2.0, 3.0}, {2.1, 3.0}, {25.0, 1.0}, {0.9, 6.5}};
  const std::vector<Eigen::Vector3d> points = {
      {10, 0, 0}, {1, 1, 0}, {-3, 2, 1}, {7, -4, 0}, {0, 5, 2}};
  const std::vector<double> logs = log_products(distances);
  WeightingOptions options;
  options.epsilon_m = 1e-15;  // never met: every run stops at its cap
  double previous_error = INFINITY;
  for (const int cap : {1, 10, 50, 100, 200, 500}) {
    options.max_exponent = cap;
    const WeightingResult result = dynamic_weighting(points, logs, options);
    ASSERT_TRUE(result.valid);
    EXPECT_EQ(result.exponent, cap);
    const double error = (result.point - points[4]).norm();
    EXPECT_LT(error, previous_error) << "cap " << cap;
    previous_error = error;
    // |X'(m) - Z_min| <= sum_{i != min} (p_min / p_i)^m |Z_i - Z_min| (weights relative to
    // the minimum, whose relative weight is 1, and the normaliser is >= 1).
    double bound = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
      bound += std::pow(5.85 / (distances[i].first * distances[i].second), cap) *
               (points[i] - points[4]).norm();
    }
    EXPECT_LE(error, bound * (1.0 + 1e-9)) << "cap " << cap;
  }
  EXPECT_LT(previous_error, 1e-4);

  // Well separated products converge (step < epsilon) onto the minimum pair's point.
  const std::vector<std::pair<double, double>> separated = {
      {40.0, 40.0}, {2.0, 3.0}, {0.5, 1.0}, {10.0, 1.0}};
  const std::vector<Eigen::Vector3d> separated_points = {
      {10, 0, 0}, {1, 1, 0}, {-3, 2, 1}, {7, -4, 0}};
  options.epsilon_m = 1e-10;
  options.max_exponent = 500;
  const WeightingResult converged =
      dynamic_weighting(separated_points, log_products(separated), options);
  ASSERT_TRUE(converged.converged);
  EXPECT_LT((converged.point - separated_points[2]).norm(), 1e-9);
}

TEST(TogashiDynamicWeighting, FirstStepsAreThePlainAndInverseProductMeans) {
  const std::vector<std::pair<double, double>> distances = {{1.0, 1.0}, {2.0, 2.0}};
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {5, 0, 0}};
  WeightingOptions options;
  options.epsilon_m = 1e9;  // stop at the first step: X'(1)
  options.max_exponent = 10;
  const WeightingResult first = dynamic_weighting(points, log_products(distances), options);
  ASSERT_TRUE(first.converged);
  EXPECT_EQ(first.exponent, 1);
  // w = (1, 1/4) / 1.25 -> X'(1) = 5 * 0.2 = 1.
  EXPECT_NEAR(first.point.x(), 1.0, kExactTol);
  // X'(0) = 2.5, X'(1) = 1: the step reported is 1.5.
  EXPECT_NEAR(first.last_step_m, 1.5, kExactTol);
}

TEST(TogashiDynamicWeighting, TiesConvergeToTheirMeanAndCapIsReported) {
  const std::vector<std::pair<double, double>> distances = {{1.0, 2.0}, {2.0, 1.0}, {3.0, 3.0}};
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {2, 0, 0}, {30, 0, 0}};
  WeightingOptions options;
  options.epsilon_m = 1e-10;
  options.max_exponent = 200;
  const WeightingResult result = dynamic_weighting(points, log_products(distances), options);
  ASSERT_TRUE(result.converged);
  EXPECT_NEAR(result.point.x(), 1.0, 1e-9);

  options.max_exponent = 2;  // (2/9)^2 = 0.05: still moving by metres at the cap
  const WeightingResult capped = dynamic_weighting(points, log_products(distances), options);
  EXPECT_TRUE(capped.valid);
  EXPECT_FALSE(capped.converged);
  EXPECT_EQ(capped.exponent, 2);
}

TEST(TogashiDynamicWeighting, EmptyInputIsInvalidAndOptionsValidate) {
  const WeightingResult empty = dynamic_weighting({}, {}, WeightingOptions{});
  EXPECT_FALSE(empty.valid);
  WeightingOptions bad;
  bad.epsilon_m = 0.0;
  EXPECT_THROW(bad.validate(), Error);
  bad = WeightingOptions{};
  bad.max_exponent = 0;
  EXPECT_THROW(bad.validate(), Error);
  EXPECT_NO_THROW(WeightingOptions{}.validate());
}

// --- T eq. (5) --------------------------------------------------------------------------------

std::vector<Eigen::Vector3d> eight_antennas() {
  // T Tab. IV: corners and mid-sides of a 3.5 m x 1.5 m car, antennas 1.2 m up.
  std::vector<Eigen::Vector3d> arms;
  for (const double x : {-1.75, 0.0, 1.75}) {
    for (const double y : {-0.75, 0.75}) arms.emplace_back(x, y, 1.2);
  }
  arms.emplace_back(-1.75, 0.0, 1.2);
  arms.emplace_back(1.75, 0.0, 1.2);
  return arms;
}

std::vector<Eigen::Vector3d> place(const std::vector<Eigen::Vector3d>& arms,
                                   const Eigen::Vector3d& centre, double yaw) {
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::Vector3d> placed;
  for (const auto& arm : arms) placed.push_back(centre + rotation * arm);
  return placed;
}

TEST(TogashiVehicleCentre, ExactAntennasGiveTheCentreUnderAnyYaw) {
  const Eigen::Vector3d centre(123.4, -56.7, 2.5);
  const std::vector<Eigen::Vector3d> arms = eight_antennas();
  const double pi = std::numbers::pi;
  for (const double yaw :
       {0.0, 0.3, 1.5, pi / 2, 3.0, pi - 1e-9, pi, -pi + 1e-9, -3.0, -1.0, 7.0}) {
    const std::vector<Eigen::Vector3d> antennas = place(arms, centre, yaw);
    for (const bool rigid : {false, true}) {
      const CentreResult result =
          rigid ? centre_from_rigid_fit(antennas, arms) : centre_from_antenna_pairs(antennas, arms);
      ASSERT_TRUE(result.valid) << "yaw " << yaw;
      // Coordinates of order 100 m: round-off ~1e-13 m.
      EXPECT_LT((result.centre - centre).norm(), 1e-9) << "yaw " << yaw << " rigid " << rigid;
      EXPECT_NEAR(math::angle_difference(result.yaw, yaw), 0.0, 1e-12) << "yaw " << yaw;
      EXPECT_GT(result.yaw, -pi);
      EXPECT_LE(result.yaw, pi);
    }
  }
}

TEST(TogashiVehicleCentre, PairCandidatesCountAndDegeneratePairsAreSkipped) {
  const std::vector<Eigen::Vector3d> arms = eight_antennas();
  const std::vector<Eigen::Vector3d> antennas = place(arms, {1, 2, 0}, 0.7);
  const CentreResult result = centre_from_antenna_pairs(antennas, arms);
  EXPECT_EQ(result.pairs_used, 28u);  // 0.5 |X'| (|X'| - 1), T eq. (5)
  EXPECT_EQ(result.pairs_skipped, 0u);

  // Two antennas estimated at the same place: that pair has no direction and is skipped.
  std::vector<Eigen::Vector3d> collapsed = antennas;
  collapsed[1] = collapsed[0];
  const CentreResult partial = centre_from_antenna_pairs(collapsed, arms);
  EXPECT_EQ(partial.pairs_skipped, 1u);
  EXPECT_EQ(partial.pairs_used, 27u);

  // One antenna cannot give a pose.
  const std::vector<Eigen::Vector3d> single_arm = {arms[0]};
  const std::vector<Eigen::Vector3d> single_antenna = {antennas[0]};
  EXPECT_FALSE(centre_from_antenna_pairs(single_antenna, single_arm).valid);
  EXPECT_FALSE(centre_from_rigid_fit(single_antenna, single_arm).valid);
}

TEST(TogashiVehicleCentre, SymmetricErrorsCancelInTheMean) {
  // Every antenna pushed outwards by the same distance (what the pair-wise points do near
  // the road edges): the car's symmetry keeps the centre and yaw exact.
  const std::vector<Eigen::Vector3d> arms = eight_antennas();
  std::vector<Eigen::Vector3d> antennas = place(arms, {0, 0, 0}, 0.0);
  for (auto& antenna : antennas)
    antenna.y() += antenna.y() > 0 ? 0.5 : (antenna.y() < 0 ? -0.5 : 0.0);
  const CentreResult result = centre_from_rigid_fit(antennas, arms);
  ASSERT_TRUE(result.valid);
  EXPECT_LT(result.centre.head<2>().norm(), 1e-12);
  EXPECT_NEAR(result.yaw, 0.0, 1e-12);
}

TEST(TogashiRigidFit3d, RecoversAnArbitraryRotationAndTranslation) {
  const std::vector<Eigen::Vector3d> arms = {
      {1.75, 0.75, 1.2}, {1.75, -0.75, 1.0}, {-1.75, 0.75, 1.3}, {-1.75, -0.75, 0.9}, {0, 0, 1.5}};
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(2.9, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(-0.02, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  const Eigen::Vector3d translation(10, -20, 3);
  std::vector<Eigen::Vector3d> points;
  for (const auto& arm : arms) points.push_back(rotation * arm + translation);
  const RigidTransform3 fit = rigid_fit_3d(points, arms);
  ASSERT_TRUE(fit.valid);
  EXPECT_LT((fit.R_body_to_enu - rotation).norm(), 1e-12);
  EXPECT_LT((fit.translation - translation).norm(), 1e-12);
  // Collinear points cannot fix the rotation about their line.
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_FALSE(rigid_fit_3d(line, line).valid);
}

// --- T eq. (6)-(7) ---------------------------------------------------------------------------

TEST(TogashiBlend, AveragesTheFixWithTheDeadReckonedPrevious) {
  // C'' = (C' + C''_prev + v) / 2 = ((10,0,0) + (0,0,0) + (9,1,0)) / 2 = (9.5, 0.5, 0).
  const Eigen::Vector3d blended = blend_with_dead_reckoning({10, 0, 0}, {0, 0, 0}, {9, 1, 0});
  EXPECT_NEAR(blended.x(), 9.5, kExactTol);
  EXPECT_NEAR(blended.y(), 0.5, kExactTol);
  EXPECT_NEAR(blended.z(), 0.0, kExactTol);
}

}  // namespace
}  // namespace tagnav::estimators::togashi
