// Tests of the `tight` method (docs/methods/tight.md): model Jacobians against central
// differences, filter invariants, the start search, the smoother, standstill and a
// fixed-seed regression figure, on a synthetic drive whose truth and noise are explicit.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <variant>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/tight.hpp"
#include "tagnav/estimators/tight_filter.hpp"
#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/estimators/tight_lanes.hpp"
#include "tagnav/estimators/tight_model.hpp"
#include "tagnav/estimators/tight_smoother.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators {
namespace {

using tight::State;
using tight::StateMatrix;

// Central differences with step 1e-6 on O(1..100) quantities: truncation ~1e-12 relative,
// round-off ~1e-10 / 1e-6 = 1e-4 absolute on values of ~100 (RSSI in dBm) -> 1e-5 relative.
constexpr double kJacobianStep = 1e-6;
constexpr double kJacobianTol = 1e-5;

template <class Function>
Eigen::MatrixXd numerical_jacobian(Function f, const State& x) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), tight::kStateDim);
  for (int i = 0; i < tight::kStateDim; ++i) {
    State plus = x;
    State minus = x;
    plus(i) += kJacobianStep;
    minus(i) -= kJacobianStep;
    Eigen::VectorXd diff = f(plus) - f(minus);
    J.col(i) = diff / (2.0 * kJacobianStep);
  }
  return J;
}

State sample_state(double yaw) {
  State x;
  x << 3.0, -2.0, 7.5, yaw, 0.002, 0.03, 0.02, -0.05;
  return x;
}

TEST(TightModel, PropagationJacobianMatchesCentralDifferences) {
  tight::ImuInput u{0.08, 0.4, 0.01};
  for (double yaw : {0.3, std::numbers::pi - 1e-3, -2.0}) {
    const State x = sample_state(yaw);
    StateMatrix F;
    static_cast<void>(tight::propagate(x, u, 0.05, &F));
    const Eigen::MatrixXd numeric = numerical_jacobian(
        [&](const State& s) -> Eigen::VectorXd {
          State next = tight::propagate(s, u, 0.05);
          // Unwrap ψ against the unperturbed result so the difference sees no 2π jump.
          next(tight::kYaw) =
              tight::propagate(x, u, 0.05)(tight::kYaw) +
              std::remainder(next(tight::kYaw) - tight::propagate(x, u, 0.05)(tight::kYaw),
                             2.0 * std::numbers::pi);
          return next;
        },
        x);
    EXPECT_LT((F - numeric).cwiseAbs().maxCoeff(), kJacobianTol) << "yaw " << yaw;
  }
}

TEST(TightModel, RssiJacobianMatchesCentralDifferencesForBothLaws) {
  tight::RssiReading reading;
  reading.p_tag_enu = Eigen::Vector3d(6.0, 1.0, 0.0);
  reading.p_antenna_body = Eigen::Vector3d(1.75, -0.75, 0.5);
  reading.r1 = -68.0;
  tight::RssiLaw log_law;
  log_law.exponent = 2.3;
  tight::RssiLaw table_law;  // a concave tabulated law, like a fitted tunnel curve
  table_law.table_log10_d0 = -1.0;
  table_law.table_step = 0.02;
  for (int i = 0; i < 150; ++i) {
    const double u = -1.0 + 0.02 * i;
    table_law.table.push_back(-70.0 - 15.0 * u - 3.0 * u * u);
  }
  table_law.r1 = -70.0;
  for (const tight::RssiLaw* law : {&log_law, &table_law}) {
    for (double yaw : {0.4, std::numbers::pi - 1e-4, -1.2}) {
      const State x = sample_state(yaw);
      const tight::ScalarPrediction prediction = tight::predict_rssi(x, reading, *law);
      const Eigen::MatrixXd numeric = numerical_jacobian(
          [&](const State& s) {
            Eigen::VectorXd v(1);
            v(0) = tight::predict_rssi(s, reading, *law).value;
            return v;
          },
          x);
      // A table is piecewise linear in log d: its slope jumps at grid points, so the
      // central difference agrees to the change of slope over one step (~1e-4 relative).
      const double tol = law->table.empty() ? kJacobianTol : 1e-3;
      EXPECT_LT((prediction.H - numeric.row(0)).cwiseAbs().maxCoeff(), tol) << "yaw " << yaw;
    }
  }
}

TEST(TightModel, RssiLawHandCaseAndInverse) {
  tight::RssiLaw law;  // -70 dBm at 1 m, n = 2 (T Table V)
  double h = 0.0;
  double slope = 0.0;
  law.evaluate(10.0, -70.0, h, slope);
  EXPECT_NEAR(h, -90.0, 1e-12);                                    // −70 − 20 log10(10)
  EXPECT_NEAR(slope, -20.0 / (10.0 * std::numbers::ln10), 1e-12);  // −20 / (d ln 10)
  EXPECT_NEAR(law.implied_distance(-90.0, -70.0), 10.0, 1e-9);
  // A tag right under an antenna: the distance floor keeps h and H finite.
  tight::RssiReading reading;
  reading.p_tag_enu = Eigen::Vector3d(3.0, -2.0, 0.0);
  const tight::ScalarPrediction under = tight::predict_rssi(sample_state(0.0), reading, law);
  EXPECT_TRUE(std::isfinite(under.value));
  EXPECT_TRUE(under.H.allFinite());
}

TEST(TightModel, WheelAndCompassJacobians) {
  const State x = sample_state(0.7);
  const auto wheel = tight::predict_wheel(x);
  EXPECT_NEAR(wheel.value, 1.02 * 7.5, 1e-12);
  EXPECT_NEAR(wheel.H(tight::kSpeed), 1.02, 1e-12);
  EXPECT_NEAR(wheel.H(tight::kWheelScale), 7.5, 1e-12);
  const auto compass = tight::predict_compass(x);
  EXPECT_NEAR(compass.value, 0.65, 1e-12);
  EXPECT_EQ(compass.H(tight::kYaw), 1.0);
  EXPECT_EQ(compass.H(tight::kCompassBias), 1.0);
}

TEST(TightFilter, ZeroStepPredictIsIdentityAndHugeNoiseLeavesStateUnchanged) {
  const State x = sample_state(0.2);
  const StateMatrix P = StateMatrix::Identity() * 0.5;
  tight::TightFilter filter(x, P, {});
  filter.predict({0.1, 0.2, 0.0}, 0.0);
  EXPECT_EQ(filter.state(), x);
  EXPECT_EQ(filter.covariance(), P);
  tight::RowNoise noise;
  noise.sigma = 1e12;  // a useless measurement
  const auto outcome = filter.update(tight::predict_wheel(x), 100.0, noise);
  EXPECT_TRUE(outcome.applied);
  EXPECT_LT((filter.state() - x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TightFilter, PredictEqualsTheDenseCovarianceProduct) {
  // predict() forms F P Fᵀ from F's non-zero terms only (tight_filter.cpp transition_times);
  // against the dense F P Fᵀ + Q of the same propagate() on random states (every term
  // non-zero), to round-off.
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    State x;
    for (int k = 0; k < tight::kStateDim; ++k) x(k) = normal(rng);
    x(tight::kSpeed) = 10.0 + 3.0 * normal(rng);
    StateMatrix A;
    for (int r = 0; r < tight::kStateDim; ++r)
      for (int c = 0; c < tight::kStateDim; ++c) A(r, c) = normal(rng);
    const StateMatrix P = A * A.transpose() + StateMatrix::Identity();
    const tight::ImuInput u{0.1 * normal(rng), normal(rng), 0.02 * normal(rng)};
    const double dt = 0.01;
    StateMatrix F;
    (void)tight::propagate(x, u, dt, &F);
    const StateMatrix expected = F * P * F.transpose() + tight::process_noise(x, {}, dt);
    tight::TightFilter filter(x, P, {});
    filter.predict(u, dt);
    const double scale = expected.cwiseAbs().maxCoeff();
    EXPECT_LT((filter.covariance() - expected).cwiseAbs().maxCoeff(), 1e-13 * scale)
        << "trial " << trial;
  }
}

TEST(TightFilter, AShiftCarriesTheOtherStatesByTheirRegressionOnThePosition) {
  // GIVEN a covariance whose position is correlated with the speed and the wheel scale (as
  // after a drive at a wrong scale) WHEN the position is shifted by δ THEN alone it moves only
  // the position; with regress every other state moves by P_x,p P_p⁻¹ δ, by hand here for a
  // diagonal position block; P is kept either way.
  const State x = sample_state(0.3);
  StateMatrix P = StateMatrix::Identity() * 0.01;
  P(tight::kPe, tight::kPe) = 0.25;
  P(tight::kPn, tight::kPn) = 0.04;
  P(tight::kSpeed, tight::kPe) = P(tight::kPe, tight::kSpeed) = 0.02;
  P(tight::kWheelScale, tight::kPe) = P(tight::kPe, tight::kWheelScale) = -0.004;
  P(tight::kYaw, tight::kPn) = P(tight::kPn, tight::kYaw) = 0.001;
  const Eigen::Vector2d delta(-2.0, 0.5);
  tight::TightFilter plain(x, P, {});
  plain.shift_position(delta);
  State expected = x;
  expected.head<2>() += delta;
  EXPECT_EQ(plain.state(), expected);
  tight::TightFilter carried(x, P, {});
  carried.shift_position(delta, true);
  expected(tight::kSpeed) += 0.02 / 0.25 * -2.0;         // −0.16 m/s
  expected(tight::kWheelScale) += -0.004 / 0.25 * -2.0;  // +0.032
  expected(tight::kYaw) += 0.001 / 0.04 * 0.5;
  EXPECT_LT((carried.state() - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(carried.covariance(), P);
}

TEST(TightFilter, GateRefusesAnOutlierAndCountsItInTheLikelihood) {
  tight::TightFilter filter(sample_state(0.0), StateMatrix::Identity() * 0.01, {});
  tight::RowNoise noise;
  noise.sigma = 0.1;
  noise.gate_nis = 10.83;  // χ²(1) at 0.999
  const auto outcome = filter.update(tight::predict_speed(filter.state()), 20.0, noise);
  EXPECT_TRUE(outcome.gated);
  EXPECT_FALSE(outcome.applied);
  EXPECT_EQ(filter.state()(tight::kSpeed), 7.5);
  // The gated row costs the gate: log N at the gate, S = P_vv + σ² = 0.02.
  EXPECT_NEAR(filter.log_likelihood(), -0.5 * std::log(2.0 * std::numbers::pi * 0.02) - 0.5 * 10.83,
              1e-12);
}

TEST(TightFilter, PseudoRowScoresOnlyItsResidual) {
  // GIVEN two equal filters WHEN each takes the same speed row, once as a reading and once as
  // a pseudo-measurement (RowNoise::pseudo: the road surface) THEN both states move alike, the
  // reading adds log N(y; 0, S), the pseudo row only −½ y²/S (S = P_vv + σ² = 0.02, y = 0.1).
  const StateMatrix P = StateMatrix::Identity() * 0.01;
  tight::TightFilter reading(sample_state(0.0), P, {});
  tight::TightFilter pseudo(sample_state(0.0), P, {});
  tight::RowNoise noise;
  noise.sigma = 0.1;
  static_cast<void>(reading.update(tight::predict_speed(reading.state()), 7.6, noise));
  noise.pseudo = true;
  static_cast<void>(pseudo.update(tight::predict_speed(pseudo.state()), 7.6, noise));
  EXPECT_EQ(pseudo.state(), reading.state());
  const double residual = -0.5 * 0.1 * 0.1 / 0.02;
  EXPECT_NEAR(reading.log_likelihood(), -0.5 * std::log(2.0 * std::numbers::pi * 0.02) + residual,
              1e-12);
  EXPECT_NEAR(pseudo.log_likelihood(), residual, 1e-12);
}

// A row on the east position alone: z = pe (+ shared error) + noise.
tight::ScalarPrediction east_row(const State& x) {
  tight::ScalarPrediction prediction;
  prediction.value = x(tight::kPe);
  prediction.H(tight::kPe) = 1.0;
  return prediction;
}

tight::SharedError shared_error(std::size_t id, double variance) {
  tight::SharedError error;
  error.id = id;
  error.variance = variance;
  error.forget_m = 1e9;
  return error;
}

TEST(TightFilter, SharedErrorCovarianceIsTheTrueErrorOfItsEstimate) {
  // GIVEN a static position with prior variance P0 and N rows z_i = pe + o + v_i that share
  // one offset o (var p, a tag's r1 error) besides their own noise (var r) WHEN they are
  // applied with the offset as a shared error (Schmidt-Kalman consider state) THEN the
  // filter's variance is the Monte Carlo variance of its error, it is no better than the
  // optimal batch 1/(1/P0 + N/(r + N p)), and the same rows as independent claim a variance
  // far below their true error (the over-counting of docs/methods/tight.md "Session 9").
  constexpr double kP0 = 4.0;
  constexpr double kShared = 1.0;
  constexpr double kOwn = 9.0;
  constexpr int kRows = 20;
  constexpr int kTrials = 4000;
  // The variance of a variance estimated from 4000 draws is 2 σ⁴ / 4000: 2.2 % relative at
  // 1σ; 8 % is ~3.5σ.
  constexpr double kMonteCarloTol = 0.08;
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss;
  StateMatrix P = StateMatrix::Identity() * 1e-4;
  P(tight::kPe, tight::kPe) = kP0;
  const State x0 = sample_state(0.0);
  double sum_shared = 0.0;
  double sum_plain = 0.0;
  double p_shared = 0.0;
  double p_plain = 0.0;
  tight::RowNoise noise;
  noise.sigma = std::sqrt(kOwn);
  const tight::SharedError error = shared_error(3, kShared);
  for (int trial = 0; trial < kTrials; ++trial) {
    const double truth = x0(tight::kPe) + std::sqrt(kP0) * gauss(rng);
    const double offset = std::sqrt(kShared) * gauss(rng);
    tight::TightFilter with(x0, P, {});
    tight::TightFilter without(x0, P, {});
    for (int i = 0; i < kRows; ++i) {
      const double z = truth + offset + std::sqrt(kOwn) * gauss(rng);
      ASSERT_TRUE(with.update(east_row(with.state()), z, noise, &error).applied);
      ASSERT_TRUE(without.update(east_row(without.state()), z, noise).applied);
    }
    sum_shared += std::pow(with.state()(tight::kPe) - truth, 2);
    sum_plain += std::pow(without.state()(tight::kPe) - truth, 2);
    p_shared = with.covariance()(tight::kPe, tight::kPe);
    p_plain = without.covariance()(tight::kPe, tight::kPe);
    EXPECT_EQ(with.shared_errors(), 1u);
  }
  const double mse_shared = sum_shared / kTrials;
  const double mse_plain = sum_plain / kTrials;
  EXPECT_NEAR(p_shared / mse_shared, 1.0, kMonteCarloTol);
  EXPECT_GE(p_shared, 1.0 / (1.0 / kP0 + kRows / (kOwn + kRows * kShared)) - 1e-12);
  EXPECT_LT(p_plain / mse_plain, 0.5);
}

TEST(TightFilter, DistinctSharedErrorsAreIndependentRows) {
  // Each error seen once: a row with its own offset is a row of variance r + p, and the
  // errors already carried (correlated with the state by their rows) do not enter it.
  const State x0 = sample_state(0.3);
  StateMatrix P = StateMatrix::Identity() * 0.2;
  P(tight::kPe, tight::kPn) = P(tight::kPn, tight::kPe) = 0.05;
  tight::TightFilter shared(x0, P, {});
  tight::TightFilter plain(x0, P, {});
  tight::RowNoise own;
  own.sigma = 2.0;
  tight::RowNoise total;
  total.sigma = std::sqrt(4.0 + 1.5);
  for (std::size_t id = 0; id < 6; ++id) {
    const tight::SharedError error = shared_error(id, 1.5);
    const double z = x0(tight::kPe) + 0.3 * static_cast<double>(id);
    ASSERT_TRUE(shared.update(east_row(shared.state()), z, own, &error).applied);
    ASSERT_TRUE(plain.update(east_row(plain.state()), z, total).applied);
    shared.predict({0.1, 0.0, 0.01}, 0.05);
    plain.predict({0.1, 0.0, 0.01}, 0.05);
  }
  EXPECT_EQ(shared.shared_errors(), 6u);
  EXPECT_LT((shared.state() - plain.state()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((shared.covariance() - plain.covariance()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TightFilter, SharedErrorsAreForgottenAndDecorrelateWithDistance) {
  // GIVEN errors forgotten after 15 m WHEN the filter drives 20 m (8 m/s, 2.5 s) THEN the
  // first error is dropped at the next row of another; and an error with a 1 m Gauss–Markov
  // length, seen again 20 m later, is a fresh draw: the row equals one of a new error.
  const State x0 = sample_state(0.0);  // 7.5 m/s
  const StateMatrix P = StateMatrix::Identity() * 0.1;
  tight::RowNoise noise;
  noise.sigma = 1.0;
  tight::SharedError first = shared_error(1, 2.0);
  first.forget_m = 15.0;
  tight::SharedError second = shared_error(2, 2.0);
  second.forget_m = 15.0;
  tight::TightFilter filter(x0, P, {});
  ASSERT_TRUE(filter.update(east_row(filter.state()), x0(tight::kPe) + 0.5, noise, &first).applied);
  for (int k = 0; k < 25; ++k) filter.predict({0.0, 0.0, 0.0}, 0.1);
  ASSERT_TRUE(
      filter.update(east_row(filter.state()), filter.state()(tight::kPe), noise, &second).applied);
  EXPECT_EQ(filter.shared_errors(), 1u);

  tight::SharedError decaying = shared_error(1, 2.0);
  decaying.decorrelation_m = 1.0;
  tight::TightFilter again(x0, P, {});
  tight::TightFilter fresh(x0, P, {});
  for (tight::TightFilter* f : {&again, &fresh}) {
    ASSERT_TRUE(f->update(east_row(f->state()), x0(tight::kPe) + 0.5, noise, &decaying).applied);
    for (int k = 0; k < 25; ++k) f->predict({0.0, 0.0, 0.0}, 0.1);
  }
  const double z = again.state()(tight::kPe) - 0.4;
  ASSERT_TRUE(again.update(east_row(again.state()), z, noise, &decaying).applied);
  tight::SharedError other = decaying;
  other.id = 9;
  ASSERT_TRUE(fresh.update(east_row(fresh.state()), z, noise, &other).applied);
  // ρ = exp(−18.75) ≈ 7e-9 of a cross-covariance of O(0.1).
  EXPECT_LT((again.state() - fresh.state()).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((again.covariance() - fresh.covariance()).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(TightFilter, LagBookkeepingOffLeavesTheFilteredStateUnchanged) {
  // A filter whose epochs are not smoothed skips the lagged state (set_track_lag(false)):
  // its own state and covariance are those of the filter that carries it, bit for bit.
  const State x0 = sample_state(0.1);
  const StateMatrix P = StateMatrix::Identity() * 0.3;
  tight::TightFilter with(x0, P, {});
  tight::TightFilter without(x0, P, {});
  without.set_track_lag(false);
  tight::RowNoise noise;
  noise.sigma = 0.5;
  noise.huber_k = 1.5;
  const tight::SharedError error = shared_error(4, 0.5);
  for (int k = 0; k < 40; ++k) {
    for (tight::TightFilter* f : {&with, &without}) {
      f->predict({0.2, 0.01 * k, 0.02}, 0.01);
      const double z = x0(tight::kPe) + 0.05 * k + (k % 7 == 0 ? 3.0 : 0.0);
      (void)f->update(east_row(f->state()), z, noise, k % 3 == 0 ? &error : nullptr);
      if (k % 10 == 9) (void)f->close_epoch(0.01 * (k + 1));
    }
  }
  EXPECT_EQ(with.state(), without.state());
  EXPECT_EQ(with.covariance(), without.covariance());
}

TEST(TightLanes, HmmFollowsEvidenceAndStaysNormalised) {
  geo::RoadSpec spec;
  spec.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 0, 0)};
  spec.lane_widths_m = {3.5, 3.5};
  const geo::Road road(spec);
  tight::LaneHmm hmm(2, 0.05);
  std::vector<double> belief;
  for (int k = 0; k < 20; ++k) belief = hmm.step(0.1, tight::lane_emission(road, -1.7, 0.4, 0.3));
  EXPECT_GT(belief[0], 0.99);
  EXPECT_NEAR(belief[0] + belief[1], 1.0, 1e-12);
  for (int k = 0; k < 40; ++k) belief = hmm.step(0.1, tight::lane_emission(road, 1.7, 0.4, 0.3));
  EXPECT_GT(belief[1], 0.99);  // a lane change is followed within a few seconds
}

// --- a synthetic drive on a straight two-lane road ---------------------------------------------

struct Drive {
  geo::Road road;
  site::TagDatabase tags;
  io::DatasetMeta meta;
  std::vector<io::Event> events;
  double x0 = 0.0;
  double speed = 0.0;
  double y = -1.75;  // lane 0 centre
  [[nodiscard]] EstimatorContext context() const {
    EstimatorContext c;
    c.meta = &meta;
    c.tags = &tags;
    c.road = &road;
    return c;
  }
  [[nodiscard]] Eigen::Vector2d truth(double t) const { return {x0 + speed * t, y}; }
};

geo::RoadSpec straight_road() {
  geo::RoadSpec spec;
  spec.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(300, 0, 0)};
  spec.lane_widths_m = {3.5, 3.5};
  return spec;
}

// The mean RSSI of a link: antenna ENU position, tag, 3-D distance.
using MeanRssi = std::function<double(const Eigen::Vector3d&, const site::Tag&, double)>;

double free_space(const Eigen::Vector3d& /*antenna*/, const site::Tag& /*tag*/, double d) {
  return -70.0 - 20.0 * std::log10(d);
}

// Tags every 2 m on the three lane boundaries (T Fig. 1), transmitting once a second at their
// own phase; four corner antennas; RSSI = mean(d) + N(0, 2 dB) within 20 m (mean: −70 −
// 20 log10 d unless given); IMU and wheel at 100 Hz, compass at 10 Hz with biases the filter
// has to learn.
Drive make_drive(double x0, double speed, double duration_s, unsigned seed,
                 const MeanRssi& mean = free_space) {
  Drive drive{geo::Road(straight_road()), {}, {}, {}, x0, speed};
  drive.meta.antennas = {Eigen::Vector3d(1.5, 0.75, 0.5), Eigen::Vector3d(1.5, -0.75, 0.5),
                         Eigen::Vector3d(-1.5, -0.75, 0.5), Eigen::Vector3d(-1.5, 0.75, 0.5)};
  std::vector<site::Tag> tags;
  io::TagId id = 1;
  for (double x = 0.0; x <= 300.0; x += 2.0) {
    for (double y : {-3.5, 0.0, 3.5}) {
      site::Tag tag;
      tag.id = id++;
      tag.position_enu = Eigen::Vector3d(x, y, 0.0);
      tags.push_back(tag);
    }
  }
  drive.tags = site::TagDatabase(tags);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int steps = static_cast<int>(std::round(duration_s * 100.0));
  for (int k = 0; k <= steps; ++k) {
    const double t = k / 100.0;
    io::ImuRecord imu;
    imu.t = t;
    imu.accel = Eigen::Vector3d(0.02 + 0.05 * gauss(rng), 0.05 * gauss(rng), 9.81);
    imu.gyro = Eigen::Vector3d(0.0, 0.0, 0.001 + 0.003 * gauss(rng));
    drive.events.emplace_back(imu);
    for (const site::Tag& tag : tags) {
      const int phase = static_cast<int>(tag.id * 37 % 100);
      if (k % 100 != phase) continue;
      const Eigen::Vector2d p = drive.truth(t);
      for (int a = 0; a < 4; ++a) {
        const Eigen::Vector3d& l = drive.meta.antennas[static_cast<std::size_t>(a)];
        const Eigen::Vector3d antenna(p.x() + l.x(), p.y() + l.y(), l.z());
        const double d = (antenna - tag.position_enu).norm();
        if (d > 20.0) continue;
        drive.events.emplace_back(
            io::RfidRecord{t, a, tag.id, mean(antenna, tag, d) + 2.0 * gauss(rng)});
      }
    }
    drive.events.emplace_back(io::WheelRecord{t, 1.02 * speed + 0.05 * speed * gauss(rng)});
    if (k % 10 == 0) drive.events.emplace_back(io::CompassRecord{t, 0.03 + 0.02 * gauss(rng)});
  }
  return drive;
}

struct RunOut {
  std::vector<Estimate> estimates;
  RunSummary summary;
  std::optional<double> commit_time;
  std::optional<double> final_scale;  // the output filter's wheel scale after the last event
  std::pair<int, int> re_searches;    // after a lost lock, and of them those that kept the held
  long linearised_rows = 0;           // RSSI rows predicted by sigma points
};

RunOut run(const Drive& drive, const std::string& yaml) {
  TightEstimator estimator(drive.context(), TightOptions::from_yaml(YAML::Load(yaml)));
  RunOut out;
  for (const io::Event& event : drive.events) estimator.process(event, out.estimates);
  if (estimator.filter() != nullptr) {
    out.final_scale = estimator.filter()->state()(tight::kWheelScale);
  }
  estimator.finish(out.estimates);
  out.summary = estimator.summary();
  out.commit_time = estimator.commit_time();
  out.re_searches = estimator.re_searches();
  out.linearised_rows = estimator.linearised_rows();
  return out;
}

double rms_error(const Drive& drive, const std::vector<Estimate>& estimates) {
  double sum = 0.0;
  for (const Estimate& e : estimates)
    sum += (e.position.head<2>() - drive.truth(e.t)).squaredNorm();
  return estimates.empty() ? 1e9 : std::sqrt(sum / static_cast<double>(estimates.size()));
}

constexpr double kDriveX0 = 20.0;
constexpr double kDriveSpeed = 8.0;
constexpr double kDriveSeconds = 10.0;
const char* const kKnownStart =
    "initial: {position: [20.0, -1.75], yaw: 0.0, speed_mps: 8.0, sigma_position_m: 1.0}";

TEST(TightEstimator, SigmaPointsOnlyWhileThePositionIsUnsure) {
  // GIVEN the four-antenna drive started with σ 1 m (its position σ then falls from 1 m to
  // ~0.27 m in the first second and to ~0.17 m by the end: measured) WHEN above_m is 0.25 m
  // THEN only the first seconds' rows are predicted by sigma points, fewer than with the
  // default 0.15 m, and with 0 every committed row is; WHEN above_m is beyond any σ THEN no
  // row is, and the estimates are the first-order run's (sigma_points: false) to the bit.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 7);
  const std::string start = std::string(kKnownStart) + "}";
  const RunOut defaults = run(drive, "{" + start);
  const RunOut early = run(drive, "{linearisation: {above_m: 0.25}, " + start);
  const RunOut every = run(drive, "{linearisation: {above_m: 0}, " + start);
  const RunOut never = run(drive, "{linearisation: {above_m: 100}, " + start);
  const RunOut off = run(drive, "{linearisation: {sigma_points: false}, " + start);
  long rssi_events = 0;
  for (const io::Event& event : drive.events) {
    if (std::holds_alternative<io::RfidRecord>(event)) ++rssi_events;
  }
  EXPECT_GT(early.linearised_rows, 0);
  EXPECT_LT(early.linearised_rows, defaults.linearised_rows / 2);
  EXPECT_LE(defaults.linearised_rows, every.linearised_rows);
  EXPECT_GT(every.linearised_rows, rssi_events * 9 / 10);
  EXPECT_LE(every.linearised_rows, rssi_events);
  EXPECT_EQ(never.linearised_rows, 0);
  EXPECT_EQ(off.linearised_rows, 0);
  ASSERT_EQ(never.estimates.size(), off.estimates.size());
  for (std::size_t i = 0; i < off.estimates.size(); ++i) {
    ASSERT_EQ(never.estimates[i].position, off.estimates[i].position) << i;
  }
  EXPECT_LT(rms_error(drive, defaults.estimates), 0.3);
  EXPECT_LT(rms_error(drive, early.estimates), 0.3);
}

TEST(TightEstimator, CovarianceStaysSymmetricPositiveDefiniteAndEveryEventIsAccounted) {
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 7);
  const RunOut out = run(drive, kKnownStart);
  ASSERT_GT(out.estimates.size(), 90u);
  for (const Estimate& e : out.estimates) {
    ASSERT_TRUE(e.position.allFinite() && e.covariance.allFinite());
    EXPECT_LT((e.covariance - e.covariance.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(Eigen::LLT<Eigen::Matrix2d>(e.covariance).info(), Eigen::Success);
  }
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, StartSearchCommitsToTheRightStation) {
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut out = run(drive, "{}");
  ASSERT_TRUE(out.commit_time.has_value());
  EXPECT_LT(*out.commit_time, 2.0);  // within the first two seconds
  ASSERT_FALSE(out.estimates.empty());
  // The first estimate after the commit is at the right station and in the right lane.
  const Estimate& first = out.estimates.front();
  EXPECT_LT((first.position.head<2>() - drive.truth(first.t)).norm(), 1.0);
  EXPECT_EQ(first.lane, 0);
}

TEST(TightEstimator, StartSearchRefusesAFlatLikelihood) {
  // An RSSI σ of 1000 dB makes every hypothesis explain the readings equally well: no
  // hypothesis may be committed to, so there is no estimate at all.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut out = run(drive, "{rssi_sigma: 1000, huber_k: 0, start: {max_wait_s: 3}}");
  EXPECT_FALSE(out.commit_time.has_value());
  EXPECT_TRUE(out.estimates.empty());
  EXPECT_NE(out.summary.not_started_reason.find("start search"), std::string::npos);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

// The synthetic drive with a compass error fixed to the road (AR(1) in distance, the
// simulator's model: 2° over 10 m, docs/simulator.md) on top of its bias and 1° of white
// noise, and no tag heard from `gap_from_s` on: what the heading then rests on is the gyro
// and the compass.
Drive drive_with_compass_disturbance(double duration_s, double gap_from_s, unsigned seed) {
  Drive drive = make_drive(kDriveX0, kDriveSpeed, duration_s, seed);
  std::mt19937 rng(seed + 1000);
  std::normal_distribution<double> gauss(0.0, 1.0);
  constexpr double kSigma = 0.035;
  constexpr double kLengthM = 10.0;
  double disturbance = kSigma * gauss(rng);
  double last_t = 0.0;
  std::vector<io::Event> kept;
  for (io::Event& event : drive.events) {
    if (auto* c = std::get_if<io::CompassRecord>(&event)) {
      const double rho = std::exp(-kDriveSpeed * (c->t - last_t) / kLengthM);
      disturbance = rho * disturbance + std::sqrt(1.0 - rho * rho) * kSigma * gauss(rng);
      last_t = c->t;
      c->yaw = 0.03 + disturbance + 0.0175 * gauss(rng);
    }
    if (std::holds_alternative<io::RfidRecord>(event) && io::event_time(event) >= gap_from_s) {
      continue;
    }
    kept.push_back(event);
  }
  drive.events = std::move(kept);
  return drive;
}

TEST(TightEstimator, CompassDisturbanceKeepsTheHeadingHonestWithoutTags) {
  // GIVEN the drive above with its tags silent after 8 s (8 s of gyro and compass alone),
  // on eight seeds, WHEN the compass's structure-fixed error is modelled (compass_disturbance:
  // a consider error shared by consecutive readings) THEN the cross-track error of the last
  // second is smaller and its squared ratio to the reported σ is near 1 (honest), where with
  // the 10 Hz readings taken as independent the error is larger and the σ overconfident.
  const std::string start = std::string("{") + kKnownStart + ", ";
  struct Figures {
    double rms_m = 0.0;  // cross-track RMS over the last second of every seed
    double ratio = 0.0;  // mean (error / σ)² over those epochs
  };
  auto last_second = [&](const std::string& extra) {
    double sum2 = 0.0;
    double ratio = 0.0;
    int n = 0;
    for (unsigned seed = 1; seed <= 8; ++seed) {
      const Drive drive = drive_with_compass_disturbance(16.0, 8.0, seed);
      const RunOut out = run(drive, start + extra + "}");
      EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
      for (const Estimate& e : out.estimates) {
        if (e.t < 15.0) continue;
        const double cross = e.position.y() - drive.truth(e.t).y();
        sum2 += cross * cross;
        ratio += cross * cross / e.covariance(1, 1);
        ++n;
      }
    }
    EXPECT_GT(n, 8 * 9);
    return Figures{std::sqrt(sum2 / n), ratio / n};
  };
  // Measured when written: RMS 0.40 m, ratio 0.63 modelled; 0.93 m, ratio 24.8 independent.
  const Figures modelled = last_second("compass_disturbance: {sigma_rad: 0.035}");
  const Figures independent = last_second("compass_disturbance: {sigma_rad: 0}");
  EXPECT_LT(modelled.rms_m, independent.rms_m);
  EXPECT_LT(modelled.ratio, 2.0);
  EXPECT_GT(independent.ratio, 2.0 * modelled.ratio);
}

TEST(TightEstimator, ARestartedSearchDoesNotReturnToTheInitialState) {
  // GIVEN an `initial:` state 230 m ahead of the car (a wrong start a user gave), on a 20 s
  // drive: its readings do not fit, the lock is lost, the re-search around the estimate
  // finds nothing and the search restarts. WHEN it restarts THEN it searches from the
  // readings (the global search) instead of starting from the stale `initial:` state again,
  // so the last 5 s are on the car.
  constexpr double kSeconds = 20.0;
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kSeconds, 11);
  const RunOut out = run(drive,
                         "{initial: {position: [250.0, -1.75], yaw: 0.0, speed_mps: 8.0, "
                         "sigma_position_m: 0.3}, lock: {max_gated: 3}, start: {max_wait_s: 2}}");
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
  int late = 0;
  for (const Estimate& e : out.estimates) {
    if (e.t < kSeconds - 5.0) continue;
    ++late;
    EXPECT_LT((e.position.head<2>() - drive.truth(e.t)).norm(), 1.0) << "t " << e.t;
  }
  EXPECT_GT(late, 40);  // 10 Hz output: most of the last 5 s has a fix
}

TEST(TightEstimator, SearchRestartsOnlyAfterItsDistance) {
  // GIVEN the flat likelihood above (no hypothesis ever dominates, the 10 s drive at 8 m/s)
  // WHEN the search must also have travelled start.max_wait_m before it restarts THEN it
  // restarts less often than every max_wait_s (3 s), and never within 1 km; still no fix.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const std::string flat = "{rssi_sigma: 1000, huber_k: 0, start: {max_wait_s: 3";
  auto searches = [&](const std::string& extra) {
    const RunOut out = run(drive, flat + extra + "}}");
    EXPECT_FALSE(out.commit_time.has_value());
    EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
    const std::string& reason = out.summary.not_started_reason;
    const std::size_t open = reason.find('(');
    return open == std::string::npos ? -1 : std::stoi(reason.substr(open + 1));
  };
  const int plain = searches("");
  const int far = searches(", max_wait_m: 40");
  EXPECT_GE(plain, 3);
  EXPECT_GE(far, 2);
  EXPECT_LT(far, plain);
  EXPECT_EQ(searches(", max_wait_m: 1000"), 1);
}

TEST(TightEstimator, BasinCommitTakesABroadSingleHumpInsteadOfARestart) {
  // GIVEN readings the filter believes 10x noisier than they are (σ 20 dB against 2 dB): the
  // likelihood over the start grid is one broad hump, no hypothesis leads its neighbour
  // separation_m away by commit_log_ratio, and the search restarts every max_wait_s (3 s)
  // WHEN start.basin_m lets the hump's mass commit when a restart is due THEN the first
  // search commits at its restart, on the basin's moments: the first estimate is near the
  // truth and the truth inside its 3σ ellipse; the flat likelihood of
  // StartSearchRefusesAFlatLikelihood still commits nothing.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const std::string broad = "{rssi_sigma: 20, huber_k: 0, start: {max_wait_s: 3";
  const RunOut leader = run(drive, broad + "}}");
  const RunOut basin = run(drive, broad + ", basin_m: 6}}");
  EXPECT_FALSE(leader.commit_time.has_value());  // 3 searches, none committed
  ASSERT_TRUE(basin.commit_time.has_value());
  EXPECT_LT(*basin.commit_time, 3.5);  // the first restart's review: 3.04 s measured
  ASSERT_FALSE(basin.estimates.empty());
  const Estimate& first = basin.estimates.front();
  const Eigen::Vector2d error = first.position.head<2>() - drive.truth(first.t);
  EXPECT_LT(error.norm(), 1.5);                                    // 0.99 m measured
  EXPECT_LT(error.dot(first.covariance.llt().solve(error)), 9.0);  // inside 3σ (1.7)
  EXPECT_LT(rms_error(drive, basin.estimates), 1.5);               // 0.93 m measured
  EXPECT_EQ(basin.summary.events_accounted(), drive.events.size());
  const RunOut flat =
      run(drive, "{rssi_sigma: 1000, huber_k: 0, start: {max_wait_s: 3, basin_m: 6}}");
  EXPECT_FALSE(flat.commit_time.has_value());
  EXPECT_TRUE(flat.estimates.empty());
}

TEST(TightEstimator, SmootherIsNoWorseThanTheFilter) {
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 5);
  const RunOut filtered = run(drive, kKnownStart);
  const RunOut smoothed = run(drive, std::string("{smooth: true, ") + (kKnownStart) + "}");
  const RunOut lagged = run(drive, std::string("{smoother_lag_s: 1.0, ") + (kKnownStart) + "}");
  ASSERT_EQ(filtered.estimates.size(), smoothed.estimates.size());
  ASSERT_EQ(filtered.estimates.size(), lagged.estimates.size());
  const double rms_filter = rms_error(drive, filtered.estimates);
  const double rms_smooth = rms_error(drive, smoothed.estimates);
  const double rms_lag = rms_error(drive, lagged.estimates);
  EXPECT_LT(rms_smooth, rms_filter);
  EXPECT_LE(rms_lag, rms_filter);
  // The smoothed covariance is never larger than the filtered one (trace).
  for (std::size_t k = 0; k < filtered.estimates.size(); ++k) {
    EXPECT_LE(smoothed.estimates[k].covariance.trace(),
              filtered.estimates[k].covariance.trace() * (1.0 + 1e-9));
  }
}

TEST(TightEstimator, StandstillHolds) {
  // GIVEN a parked car (wheel 0, gyro bias only) WHEN located for 25 s THEN the estimate
  // moves less than 0.1 m over the last 20 s (issue 14's standstill target).
  const Drive drive = make_drive(50.0, 0.0, 25.0, 3);
  const RunOut out = run(
      drive, "initial: {position: [50.0, -1.75], yaw: 0.0, speed_mps: 0.0, sigma_position_m: 1.0}");
  ASSERT_FALSE(out.estimates.empty());
  const Estimate* at5 = nullptr;
  for (const Estimate& e : out.estimates) {
    if (e.t >= 5.0 && at5 == nullptr) at5 = &e;
  }
  ASSERT_NE(at5, nullptr);
  double drift = 0.0;
  for (const Estimate& e : out.estimates) {
    if (e.t >= 5.0) drift = std::max(drift, (e.position - at5->position).head<2>().norm());
  }
  EXPECT_LT(drift, 0.1);
  EXPECT_LT(std::abs(out.estimates.back().velocity.norm()), 0.05);
}

double largest_drift_after(const std::vector<Estimate>& estimates, double t0) {
  const Estimate* start = nullptr;
  double drift = 0.0;
  for (const Estimate& e : estimates) {
    if (e.t < t0) continue;
    if (start == nullptr) start = &e;
    drift = std::max(drift, (e.position - start->position).head<2>().norm());
  }
  return start == nullptr ? 1e9 : drift;
}

TEST(TightEstimator, StandstillHoldsWithoutAWheel) {
  // GIVEN a parked car and no wheel (use_wheel: false) WHEN located for 25 s THEN the IMU
  // detector (confident low speed, quiet IMU) holds it: < 0.1 m over the last 20 s and the
  // readings while stopped are counted as held.
  const Drive drive = make_drive(50.0, 0.0, 25.0, 3);
  const std::string start =
      "initial: {position: [50.0, -1.75], yaw: 0.0, speed_mps: 0.0, sigma_position_m: 1.0, "
      "sigma_speed_mps: 0.1}";
  const RunOut out = run(drive, "{use_wheel: false, " + start + "}");
  ASSERT_FALSE(out.estimates.empty());
  EXPECT_LT(largest_drift_after(out.estimates, 5.0), 0.1);
  EXPECT_LT(out.estimates.back().velocity.norm(), 0.05);
  EXPECT_GT(out.summary.ignored.count("rssi while stopped (position held)"), 0u);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, ImuStillnessDetectorDoesNotStopADrivingCar) {
  // A quiet IMU at 8 m/s is a cruise, not a stop: nothing is held, the track is kept.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  const RunOut out = run(drive, std::string("{use_wheel: false, ") + kKnownStart + "}");
  EXPECT_EQ(out.summary.ignored.count("rssi while stopped (position held)"), 0u);
  EXPECT_LT(rms_error(drive, out.estimates), 0.5);
}

// The demo tunnel's cross-section (7 m between the walls, 5 m high) over the test road.
tight::ImageLaw test_tunnel() {
  tight::ImageLaw law;
  law.width_m = 7.0;
  law.height_m = 5.0;
  law.wall_reflection = -0.6;
  law.floor_reflection = -0.4;
  law.ceiling_reflection = -0.6;
  law.frequency_hz = 312e6;
  law.r1 = -70.0;
  return law;
}

MeanRssi image_channel(const tight::ImageLaw& law) {
  return [law](const Eigen::Vector3d& antenna, const site::Tag& tag, double d) {
    // The test road runs along +x with its centreline at y = 0: offset = y.
    return tight::evaluate_image(
               law, law.r1, d,
               {tag.position_enu.y(), tag.position_enu.z(), antenna.y(), antenna.z()})
        .h;
  };
}

const char* const kImageConfig =
    "image: {frequency_mhz: 312, wall_reflection: -0.6, floor_reflection: -0.4, "
    "ceiling_reflection: -0.6}";

// The test drive in the 7 m x 5 m image-law tunnel (seed 21), the road with its ceiling.
Drive tunnel_drive() {
  geo::RoadSpec spec = straight_road();
  spec.height_m = 5.0;
  Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21, image_channel(test_tunnel()));
  drive.road = geo::Road(spec);
  return drive;
}

// The fringe scan as docs/methods/tight.md "Session 8" measured it (opt-in then), with the
// count: position only, the veto, every fourth reading whatever the filter's σ.
const char* const kScan =
    "lock: {max_gated: 3, scan_along_m: 1.5, scan_step_m: 0.25, scan_lateral_m: 1.0, scan_every: "
    "4, scan_time_s: 2, scan_regress: false, scan_veto: true, scan_above_m: 0}";

TEST(TightEstimator, ImageLawTracksATunnelTheDistanceLawCannot) {
  // GIVEN readings from the image law of a 7 m x 5 m tunnel (2 dB noise) WHEN located with
  // the image law (road cross-section, known coefficients) and with the free-space law THEN
  // the image law is decimetre-level and the distance law is not.
  Drive drive = tunnel_drive();
  const RunOut image = run(drive, std::string("{") + kImageConfig + ", " + kKnownStart + "}");
  const RunOut distance = run(drive, kKnownStart);
  const double rms_image = rms_error(drive, image.estimates);
  const double rms_distance = rms_error(drive, distance.estimates);
  EXPECT_LT(rms_image, 0.3);
  EXPECT_LT(rms_image, 0.5 * rms_distance) << "distance law " << rms_distance;
  EXPECT_EQ(image.summary.events_accounted(), drive.events.size());
}

double rms_after(const Drive& drive, const std::vector<Estimate>& estimates, double t0) {
  std::vector<Estimate> late;
  for (const Estimate& e : estimates) {
    if (e.t >= t0) late.push_back(e);
  }
  return rms_error(drive, late);
}

TEST(TightEstimator, LockMonitorIsSilentOnALockedDriveAndRecoversALostOne) {
  // GIVEN the image-law tunnel drive WHEN started at the truth THEN the lock monitor never
  // fires (same estimates as without it); WHEN started 1.5 m behind the car (three fringes
  // off) THEN the last half of the drive is on track with it.
  Drive drive = tunnel_drive();
  const std::string image = std::string("{") + kImageConfig + ", ";
  const RunOut off = run(drive, image + kKnownStart + "}");
  const RunOut on = run(drive, image + "lock: {max_gated: 3}, " + kKnownStart + "}");
  ASSERT_EQ(off.estimates.size(), on.estimates.size());
  for (std::size_t k = 0; k < on.estimates.size(); ++k) {
    EXPECT_EQ(on.estimates[k].position, off.estimates[k].position);
  }
  const char* const behind =
      "initial: {position: [18.5, -1.75], yaw: 0.0, speed_mps: 8.0, sigma_position_m: 1.0}}";
  const RunOut lost = run(drive, image + behind);
  const RunOut found = run(drive, image + "lock: {max_gated: 3}, " + behind);
  EXPECT_LT(rms_after(drive, found.estimates, 5.0), 0.3)
      << "without the monitor " << rms_after(drive, lost.estimates, 5.0);
  EXPECT_EQ(found.summary.events_accounted(), drive.events.size());
}

// 5 % of the readings 20 dB too strong (default_outliers_5pct_20db's channel fault).
void add_outliers(Drive& drive, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (io::Event& event : drive.events) {
    if (auto* rfid = std::get_if<io::RfidRecord>(&event); rfid && uniform(rng) < 0.05) {
      rfid->rssi += 20.0;
    }
  }
}

TEST(TightEstimator, FringeScanIgnoresOutliersThatTripTheGatedCount) {
  // GIVEN the image-law tunnel drive with 5 % of its readings +20 dB, started at the truth
  // WHEN the gated count is the lock test THEN the outliers trip it (re-searches: epochs
  // without fix); WHEN the fringe scan is THEN it never moves the filter and the track
  // stays decimetre-level.
  Drive drive = tunnel_drive();
  add_outliers(drive, 5);
  const std::string image = std::string("{") + kImageConfig + ", ";
  const RunOut counted = run(drive, image + "lock: {max_gated: 3}, " + kKnownStart + "}");
  const RunOut scanned = run(drive, image + kScan + ", " + kKnownStart + "}");
  const RunOut plain = run(drive, image + kKnownStart + "}");
  EXPECT_GT(counted.summary.epochs_without_fix, 0u);
  EXPECT_EQ(scanned.summary.epochs_without_fix, 0u);
  ASSERT_EQ(scanned.estimates.size(), plain.estimates.size());
  for (std::size_t k = 0; k < plain.estimates.size(); ++k) {
    EXPECT_EQ(scanned.estimates[k].position, plain.estimates[k].position);
  }
  EXPECT_LT(rms_error(drive, scanned.estimates), 0.3);
  EXPECT_EQ(scanned.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, ReSearchKeepsTheHeldFilterWhenTheLockWasNotLost) {
  // GIVEN the image-law tunnel drive with 5 % of its readings +20 dB, started at the truth,
  // and the gated count as the lock test (the outliers trip it) WHEN the re-search carries
  // the filter that "lost" the lock (lock.keep_held, the default) THEN some re-searches
  // commit that filter as it was and the track stays decimetre-level; without it none can.
  Drive drive = tunnel_drive();
  const std::string image = std::string("{") + kImageConfig + ", ";
  add_outliers(drive, 5);
  const RunOut kept = run(drive, image + "lock: {max_gated: 3}, " + kKnownStart + "}");
  const RunOut fresh =
      run(drive, image + "lock: {max_gated: 3, keep_held: false}, " + kKnownStart + "}");
  EXPECT_GT(kept.re_searches.second, 0);
  EXPECT_LE(kept.re_searches.second, kept.re_searches.first);
  EXPECT_EQ(fresh.re_searches.second, 0);
  EXPECT_LT(rms_error(drive, kept.estimates), 0.3);
  EXPECT_EQ(kept.summary.events_accounted(), drive.events.size());
}

// The tunnel drive started at station x0 in the right lane (the car is at 20 m), located
// without any lock test and with the fringe scan beside the gated count. With the coherent
// law, on which the scan (opt-in) was built and measured: with the fringe-averaged default the
// lock lost 2.5 m behind ends 0.58 m off with the scan (docs/methods/tight.md "Session 12").
struct LostAndFound {
  RunOut lost;
  RunOut found;
};
// The opt-in fringe scan as session 8 measured it: the coherent law, and the road's offset
// limit as the clamp row. With the truncated limit (the default since session 14) this
// start's lateral σ of 1 m is cut to the road at once and the scan's shifts no longer bring
// the 1.5 m start back (0.90 m after 5 s; 3.58 m without the scan): docs/methods/tight.md
// "Session 14". The same for the compass's disturbance (a consider error, the default since
// session 15): with it the lock lost 2.5 m behind ends 1.91 m off with the scan.
LostAndFound start_at(const Drive& drive, double x0) {
  const std::string image =
      "{image: {frequency_mhz: 312, wall_reflection: -0.6, floor_reflection: -0.4, "
      "ceiling_reflection: -0.6, fringe_averaging: false}, road_constraint: {truncated: false}, "
      "compass_disturbance: {sigma_rad: 0}, ";
  const std::string start = "initial: {position: [" + std::to_string(x0) +
                            ", -1.75], yaw: 0.0, speed_mps: 8.0, sigma_position_m: 1.0}}";
  return {run(drive, image + start), run(drive, image + kScan + ", " + start)};
}

TEST(TightEstimator, FringeScanMovesAWrongLockBack) {
  // GIVEN the image-law tunnel drive started 1.5 m behind the car (three fringes off) WHEN
  // the fringe scan runs THEN the last half of the drive is on track.
  const Drive drive = tunnel_drive();
  const auto [lost, found] = start_at(drive, 18.5);
  EXPECT_LT(rms_after(drive, found.estimates, 5.0), 0.3)
      << "without the scan " << rms_after(drive, lost.estimates, 5.0);
}

// A lock lost 2.5 m behind, recovered by the re-search: the scan must not veto it (0.44 m
// measured; 0.5 m leaves room for round-off of the re-search's commit, not for a veto: 1.18 m).
constexpr double kFarLostRmsM = 0.5;

TEST(TightEstimator, FringeScanLeavesALockLostBeyondItsReachToTheReSearch) {
  // GIVEN the image-law tunnel drive started 2.5 m behind the car (beyond the scan's ±1.5 m,
  // within the re-search's ±3 m) WHEN the scan runs beside the gated count THEN the burst
  // of gated rows still opens a re-search and the last half of the drive is on track.
  const Drive drive = tunnel_drive();
  const auto [lost, found] = start_at(drive, 17.5);
  EXPECT_GT(found.summary.epochs_without_fix, 0u);  // the re-search ran
  // Measured: 0.44 m with the scan, 0.22 m with the gated count alone, 1.18 m with neither:
  // the scan's shifts before the re-search cost some of its precision here.
  const double rms_found = rms_after(drive, found.estimates, 5.0);
  const double rms_lost = rms_after(drive, lost.estimates, 5.0);
  EXPECT_LT(rms_found, 0.5 * rms_lost) << "without the lock tests " << rms_lost;
  EXPECT_LT(rms_found, kFarLostRmsM);
}

// Readings the packet screen left out (TightOptions::Outliers).
std::size_t screened(const RunOut& out) {
  const auto it = out.summary.rejected.find("rssi outlier within its packet");
  return it == out.summary.rejected.end() ? 0 : it->second;
}

TEST(TightEstimator, PacketScreenLeavesOutOutliersTheOtherAntennasContradict) {
  // GIVEN the image-law tunnel drive with 5 % of its readings +20 dB (each on one antenna of
  // a packet), started at the truth, the gated count as lock test WHEN the packet screen
  // (4 σ from the packet's median) runs THEN it leaves readings out, fewer are gated and
  // the track stays decimetre-level; on the clean drive it leaves out none.
  Drive drive = tunnel_drive();
  const Drive clean = drive;
  add_outliers(drive, 5);
  const std::string image = std::string("{") + kImageConfig + ", lock: {max_gated: 3}, ";
  const std::string screen = "outliers: {packet_sigma: 4}, ";
  const RunOut counted = run(drive, image + kKnownStart + "}");
  const RunOut out = run(drive, image + screen + kKnownStart + "}");
  const auto gated = [](const RunOut& r) {
    return r.summary.rejected.at("rssi gated (chi-square)");
  };
  // Measured: 37 left out, 51 gated against 90, RMS 0.18 m (0.17 m without the screen).
  EXPECT_GT(screened(out), 0u);
  EXPECT_LT(gated(out), gated(counted));
  EXPECT_LT(rms_error(drive, out.estimates), 0.3);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
  const RunOut quiet = run(clean, image + screen + kKnownStart + "}");
  EXPECT_EQ(screened(quiet), 0u);
}

// The tunnel drive without its RFID readings in [from_s, to_s) (an RFID outage).
Drive without_readings(Drive drive, double from_s, double to_s) {
  std::erase_if(drive.events, [&](const io::Event& event) {
    const auto* rfid = std::get_if<io::RfidRecord>(&event);
    return rfid != nullptr && rfid->t >= from_s && rfid->t < to_s;
  });
  return drive;
}

TEST(TightEstimator, RoadOffsetLimitTruncatesInsteadOfClampingTheLateralSigma) {
  // GIVEN the tunnel drive without readings, started 0.05 m beyond the offset limit (half the
  // 7 m road less 0.6 m) with σ 0.46 m (the RFID outage drive of docs/methods/tight.md
  // "Session 14") WHEN the first epoch closes THEN the truncated limit pulls the estimate
  // ~0.4 m inside and leaves σ ≈ 0.27 m, where the clamp row put it at the limit with σ
  // < 0.2 m (0.18 m by hand).
  const Drive drive = without_readings(tunnel_drive(), 0.0, 1e9);
  const std::string start =
      "initial: {position: [20.0, 2.95], yaw: 0.0, speed_mps: 8.0, sigma_position_m: 0.46}";
  const RunOut truncated = run(drive, "{" + start + "}");
  const RunOut clamped = run(drive, "{road_constraint: {truncated: false}, " + start + "}");
  ASSERT_FALSE(truncated.estimates.empty());
  ASSERT_FALSE(clamped.estimates.empty());
  const Estimate& t = truncated.estimates.front();
  const Estimate& c = clamped.estimates.front();
  EXPECT_NEAR(t.position.y(), 2.55, 0.1);
  EXPECT_NEAR(std::sqrt(t.covariance(1, 1)), 0.27, 0.05);
  EXPECT_NEAR(c.position.y(), 2.9, 0.05);
  EXPECT_LT(std::sqrt(c.covariance(1, 1)), 0.2);
}

TEST(TightEstimator, OutageOpensAReSearchWhenTheReadingsReturn) {
  // GIVEN the image-law tunnel drive without readings for 3 s WHEN lock.outage_s is 2 s THEN
  // the first reading after the gap opens a re-search (epochs without fix; none without the
  // option) and the track after it is decimetre-level; on the drive without a gap the
  // estimates are those without the option.
  const Drive drive = without_readings(tunnel_drive(), 3.0, 6.0);
  const std::string image = std::string("{") + kImageConfig + ", lock: {max_gated: 3";
  const RunOut plain = run(drive, image + "}, " + kKnownStart + "}");
  const RunOut out = run(drive, image + ", outage_s: 2}, " + kKnownStart + "}");
  EXPECT_EQ(plain.summary.epochs_without_fix, 0u);
  EXPECT_GT(out.summary.epochs_without_fix, 0u);
  // Measured after 7 s: 0.08 m with the re-search, 0.13 m without.
  EXPECT_LT(rms_after(drive, out.estimates, 7.0), 0.3);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
  const Drive clean = tunnel_drive();
  const RunOut a = run(clean, image + "}, " + kKnownStart + "}");
  const RunOut b = run(clean, image + ", outage_s: 2}, " + kKnownStart + "}");
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (std::size_t k = 0; k < a.estimates.size(); ++k) {
    EXPECT_EQ(a.estimates[k].position, b.estimates[k].position);
  }
}

TEST(TightEstimator, StartScaleStepKeepsWheelScalesApartUntilTheReadingsDecide) {
  // GIVEN the synthetic drive (wheel 2 % high) WHEN the start also lays every hypothesis at
  // wheel scale ±4 % THEN it still commits to the track, later (the scales are rivals
  // until the readings separate them: 2.9 s against 0.5 s measured).
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut plain = run(drive, "{}");
  const RunOut out = run(drive, "{start: {scale_step: 0.04}}");
  ASSERT_TRUE(out.commit_time.has_value() && plain.commit_time.has_value());
  EXPECT_GT(*out.commit_time, *plain.commit_time);
  EXPECT_LT(*out.commit_time, 6.0);
  EXPECT_LT(rms_error(drive, out.estimates), 0.5);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, ReopenedScaleStartsFromTheWheel) {
  // GIVEN the synthetic drive (wheel 2 % high) WHEN the start's commit sets the wheel scale
  // back to 0 ± 2 % (start.reopen_scale_sigma) THEN the search and its commit are the same
  // (no fix before it either way), the committed track is another (the option acts) and it
  // stays < 0.5 m (0.28 m measured, 0.31 m without).
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut plain = run(drive, "{}");
  const RunOut out = run(drive, "{start: {reopen_scale_sigma: 0.02}}");
  ASSERT_TRUE(out.commit_time.has_value() && plain.commit_time.has_value());
  EXPECT_EQ(*out.commit_time, *plain.commit_time);
  ASSERT_EQ(out.estimates.size(), plain.estimates.size());
  bool committed = false;
  bool differs = false;
  for (std::size_t k = 0; k < out.estimates.size(); ++k) {
    const Estimate& e = out.estimates[k];
    if (e.t < *out.commit_time) {
      EXPECT_EQ(e.has_covariance, plain.estimates[k].has_covariance);  // no fix either way
      continue;
    }
    committed = true;
    differs = differs || e.position != plain.estimates[k].position;
  }
  ASSERT_TRUE(committed);
  EXPECT_TRUE(differs);
  EXPECT_LT(rms_error(drive, out.estimates), 0.5);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, ConfirmedStartCommitsAfterFurtherTags) {
  // GIVEN the synthetic drive WHEN the start must hold its leader's margin over the readings
  // of two further tags (start.confirm_tags) THEN it commits later than at the first margin,
  // with no fix before, still within the search's wait, and the track stays < 0.5 m.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut plain = run(drive, "{}");
  const RunOut out = run(drive, "{start: {confirm_tags: 2}}");
  ASSERT_TRUE(out.commit_time.has_value() && plain.commit_time.has_value());
  EXPECT_GT(*out.commit_time, *plain.commit_time);
  EXPECT_LT(*out.commit_time, 6.0);
  for (const Estimate& e : out.estimates) {
    if (e.t < *out.commit_time) {
      EXPECT_FALSE(e.has_covariance) << e.t;  // never a wild fix
    }
  }
  EXPECT_LT(rms_error(drive, out.estimates), 0.5);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, ScaleBankKeepsTheScaleTheReadingsFavour) {
  // GIVEN the synthetic drive (wheel 2 % high) WHEN the start's winner becomes a bank of
  // scale hypotheses 0 / ±2 % (start.scale_bank_step) THEN the search and its commit are the
  // same, the track is another (the option acts), it stays < 0.5 m, and the filter left at
  // the end holds a scale within kScaleTolerance of the truth.
  constexpr double kTrueScale = 0.02;
  constexpr double kScaleTolerance = 0.01;  // half the bank's step: nearer +2 % than 0
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut plain = run(drive, "{}");
  const RunOut out = run(drive, "{start: {scale_bank_step: 0.02}}");
  ASSERT_TRUE(out.final_scale.has_value());
  const double scale = *out.final_scale;
  ASSERT_TRUE(out.commit_time.has_value() && plain.commit_time.has_value());
  EXPECT_EQ(*out.commit_time, *plain.commit_time);
  ASSERT_EQ(out.estimates.size(), plain.estimates.size());
  bool differs = false;
  for (std::size_t k = 0; k < out.estimates.size(); ++k) {
    differs = differs || out.estimates[k].position != plain.estimates[k].position;
  }
  EXPECT_TRUE(differs);
  EXPECT_LT(rms_error(drive, out.estimates), 0.5);
  EXPECT_NEAR(scale, kTrueScale, kScaleTolerance);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

// The heading as committed until session 18 (the winner's, q_yaw 1e-5 throughout): with the
// heading reopened and held to the gyro after the commit (the defaults since session 18) the
// wrong-fringe drive below recovers from its coherent search's commit (0.17 m), so the tests
// that need that commit's failure pin the earlier heading, on both sides of each pair.
constexpr const char* kHeadingAsCommitted =
    "reopen_heading_sigma_rad: 0, committed_q_yaw_rad2ps: 0";

// The image-law tunnel drive of seed 54: with the coherent law in the start search its
// commit is on a wrong fringe (0.43 m off at the first fix). Seed 24 until session 16: with
// each tag's seed distance the median of its readings its coherent search, still 0.41 m off
// at the first fix, recovers (0.29 m RMS); of seeds 20–69, 28 commit a fringe off this way.
Drive wrong_fringe_drive() {
  geo::RoadSpec spec = straight_road();
  spec.height_m = 5.0;
  Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 54, image_channel(test_tunnel()));
  drive.road = geo::Road(spec);
  return drive;
}

TEST(TightEstimator, FringeAveragedSearchCommitsOnTheRightFringe) {
  // GIVEN the drive whose coherent-law search commits a fringe off (metres RMS after it)
  // WHEN the search's hypotheses score their rows with the fringe-averaged law (the default,
  // start.fringe_averaging) THEN the track is decimetre-level (0.05 m measured).
  const Drive drive = wrong_fringe_drive();
  const std::string image = std::string("{") + kImageConfig + ", start: {" + kHeadingAsCommitted;
  const RunOut coherent = run(drive, image + ", fringe_averaging: false}}");
  const RunOut averaged = run(drive, image + "}}");
  EXPECT_GT(rms_error(drive, coherent.estimates), 1.0);
  EXPECT_LT(rms_error(drive, averaged.estimates), 0.3);
  EXPECT_EQ(averaged.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, OffsetBankPicksTheOffsetTheReadingsFavour) {
  // GIVEN the wrong-fringe drive with the coherent-law search (its commit 0.43 m off; without
  // a lock test the filter slides: RMS 1.57 m measured) WHEN the winner becomes a bank of
  // along-track offsets 0 / ±0.5 m (start.offset_bank_m) THEN the commit is the same, the
  // output moves to the member the readings favour and the track is decimetre-level (0.10 m
  // measured). The bank is opt-in: of the 28 wrong-fringe drives among seeds 20–69 it brings
  // 7 below 0.3 m (session 16's scan).
  constexpr double kPlainAtLeast = 1.0;  // the wrong fringe: metres (1.57 measured)
  constexpr double kBankBelow = 0.3;     // decimetres (0.10 measured)
  const Drive drive = wrong_fringe_drive();
  const std::string image = std::string("{") + kImageConfig + ", start: {" + kHeadingAsCommitted +
                            ", fringe_averaging: false";
  const RunOut plain = run(drive, image + "}}");
  const RunOut out = run(drive, image + ", offset_bank_m: 0.5}}");
  ASSERT_TRUE(out.commit_time.has_value() && plain.commit_time.has_value());
  EXPECT_EQ(*out.commit_time, *plain.commit_time);
  EXPECT_GT(rms_error(drive, plain.estimates), kPlainAtLeast);
  EXPECT_LT(rms_error(drive, out.estimates), kBankBelow);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, OffsetBankLeavesARightCommitAlone) {
  // GIVEN the synthetic drive, whose search commits on the track WHEN the winner becomes a
  // bank of along-track (±0.5 m, two each side) and lateral (±0.875 m) offsets THEN the
  // output never leaves the winner: every estimate equals the one-filter run's (the other
  // members fall commit_log_ratio behind and are dropped).
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut plain = run(drive, "{}");
  const RunOut out = run(
      drive, "{start: {offset_bank_m: 0.5, offset_bank_count: 2, offset_bank_lateral_m: 0.875}}");
  ASSERT_TRUE(out.commit_time.has_value());
  ASSERT_EQ(out.estimates.size(), plain.estimates.size());
  for (std::size_t k = 0; k < plain.estimates.size(); ++k) {
    EXPECT_EQ(out.estimates[k].position, plain.estimates[k].position) << k;
  }
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, OffsetBankWithScalesLeavesARightCommitAlone) {
  // GIVEN the synthetic drive (wheel 2 % high; a right commit) WHEN the start's winner
  // becomes a bank of offsets 0 / ±0.5 m, each also at wheel scale ±2 %
  // (start.offset_bank_scale_step) THEN no member leads the winner by commit_log_ratio:
  // every estimate equals the one-filter run's, and the output's scale ends within
  // kScaleTolerance of the truth.
  constexpr double kTrueScale = 0.02;
  constexpr double kScaleTolerance = 0.01;  // half the step: nearer +2 % than 0
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 11);
  const RunOut plain = run(drive, "{}");
  const RunOut out = run(drive, "{start: {offset_bank_m: 0.5, offset_bank_scale_step: 0.02}}");
  ASSERT_TRUE(out.final_scale.has_value());
  const double scale = *out.final_scale;
  ASSERT_TRUE(out.commit_time.has_value() && plain.commit_time.has_value());
  EXPECT_EQ(*out.commit_time, *plain.commit_time);
  ASSERT_EQ(out.estimates.size(), plain.estimates.size());
  for (std::size_t k = 0; k < out.estimates.size(); ++k) {
    EXPECT_EQ(out.estimates[k].position, plain.estimates[k].position) << k;
  }
  EXPECT_NEAR(scale, kTrueScale, kScaleTolerance);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
}

TEST(TightEstimator, SelfCalibrationFitsTheImageCoefficients) {
  // GIVEN the image-law drive and coefficients mis-set to −0.2 and r1 to −66 dBm WHEN smoothed
  // with three self-calibration passes THEN the track is no worse than with the mis-set law and
  // the fitted law predicts the true mean RSSI to within 1 dB (RMS over the drive's links).
  // (Two passes sufficed with the coherent law; with the fringe-averaged law, the default
  // since session 12, the mis-set law's first track is 5.6 m RMS off instead of 3.8 m, and the
  // law after two passes is still 3.1 dB off: the EM needs its third pass, 0.05 m track.)
  geo::RoadSpec spec = straight_road();
  spec.height_m = 5.0;
  const tight::ImageLaw truth = test_tunnel();
  Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 9, image_channel(truth));
  drive.road = geo::Road(spec);
  const std::string mis_set =
      "{ranging: {r1: -66}, smooth: true, image: {frequency_mhz: 312, wall_reflection: -0.2, "
      "floor_reflection: -0.2, ceiling_reflection: -0.2}, ";
  const RunOut plain = run(drive, mis_set + kKnownStart + "}");
  TightEstimator estimator(drive.context(),
                           TightOptions::from_yaml(YAML::Load(
                               mis_set + "self_calibration: {passes: 3}, " + kKnownStart + "}")));
  std::vector<Estimate> calibrated;
  for (const io::Event& event : drive.events) estimator.process(event, calibrated);
  estimator.finish(calibrated);
  ASSERT_NE(estimator.image_law(), nullptr);
  const tight::ImageLaw& fitted = *estimator.image_law();
  double ss = 0.0;
  int n = 0;
  for (double along = -20.0; along <= 20.0; along += 0.25) {
    for (double tag_y : {-3.5, 0.0, 3.5}) {
      for (double antenna_y : {-2.5, -1.0, 0.5}) {
        const tight::ImageLink link{tag_y, 0.0, antenna_y, 0.5};
        const double d =
            std::sqrt(along * along + (antenna_y - tag_y) * (antenna_y - tag_y) + 0.25);
        const double e = tight::evaluate_image(fitted, fitted.r1, d, link).h -
                         tight::evaluate_image(truth, truth.r1, d, link).h;
        ss += e * e;
        ++n;
      }
    }
  }
  EXPECT_LT(std::sqrt(ss / n), 1.0)
      << "r1 " << fitted.r1 << " walls " << fitted.wall_reflection << " floor "
      << fitted.floor_reflection << " ceiling " << fitted.ceiling_reflection;
  EXPECT_LE(rms_error(drive, calibrated), rms_error(drive, plain.estimates));
  EXPECT_EQ(estimator.summary().events_accounted(), drive.events.size());
}

TEST(TightEstimator, ReorderWindowProcessesDelayedReadingsInTimeOrder) {
  // GIVEN the drive with every 5th RFID reading arriving 0.15 s late (after the events of
  // the next 0.15 s) WHEN located with reorder_window_s 0.3 THEN the estimates equal those of
  // the drive in time order with the same window (which fixes the order of events at one
  // time); without the window the late readings are rejected.
  const Drive sorted = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  Drive delayed = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  std::vector<io::Event> late;
  std::vector<io::Event> stream;
  int rfid = 0;
  for (const io::Event& event : sorted.events) {
    const double t = io::event_time(event);
    for (auto it = late.begin(); it != late.end();) {
      if (io::event_time(*it) + 0.15 < t) {
        stream.push_back(*it);
        it = late.erase(it);
      } else {
        ++it;
      }
    }
    if (std::holds_alternative<io::RfidRecord>(event) && ++rfid % 5 == 0) {
      late.push_back(event);
    } else {
      stream.push_back(event);
    }
  }
  stream.insert(stream.end(), late.begin(), late.end());
  delayed.events = stream;
  ASSERT_EQ(delayed.events.size(), sorted.events.size());
  const RunOut reference = run(sorted, std::string("{reorder_window_s: 0.3, ") + kKnownStart + "}");
  const RunOut reordered =
      run(delayed, std::string("{reorder_window_s: 0.3, ") + kKnownStart + "}");
  ASSERT_EQ(reordered.estimates.size(), reference.estimates.size());
  for (std::size_t k = 0; k < reference.estimates.size(); ++k) {
    EXPECT_EQ(reordered.estimates[k].t, reference.estimates[k].t);
    EXPECT_EQ(reordered.estimates[k].position, reference.estimates[k].position);
  }
  EXPECT_EQ(reordered.summary.events_accounted(), delayed.events.size());
  const RunOut strict = run(delayed, kKnownStart);
  std::size_t backwards = 0;
  for (const auto& [reason, count] : strict.summary.rejected) {
    if (reason.find("backwards") != std::string::npos) backwards += count;
  }
  EXPECT_GT(backwards, 100u);
}

TEST(TightEstimator, StartsFromAGnssFixAndUsesLaterFixes) {
  // GIVEN the drive with a GNSS fix (σ 1 m, the truth + N(0, 1 m)) at 1 Hz from t = 0.5 s
  // and no initial state WHEN located THEN the filter starts at the first fix (no search),
  // every fix is used, and the track is as good as from a known start; with use_gnss: false
  // the fixes are ignored and the search starts it.
  Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  std::mt19937 rng(4);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<io::Event> events;
  double next_fix = 0.5;
  for (const io::Event& event : drive.events) {
    const double t = io::event_time(event);
    if (t >= next_fix) {
      io::GnssRecord fix;
      fix.t = next_fix;
      const Eigen::Vector2d p = drive.truth(next_fix);
      fix.position = Eigen::Vector3d(p.x() + gauss(rng), p.y() + gauss(rng), 0.0);
      fix.sigma_h_m = 1.0;
      events.emplace_back(fix);
      next_fix += 1.0;
    }
    events.push_back(event);
  }
  const std::size_t fixes = events.size() - drive.events.size();
  drive.events = events;
  const RunOut out = run(drive, "{}");
  ASSERT_TRUE(out.commit_time.has_value());
  EXPECT_NEAR(*out.commit_time, 0.5, 1e-9);
  EXPECT_LT(rms_error(drive, out.estimates), 0.5);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
  EXPECT_EQ(out.summary.ignored.count("gnss not used by configuration"), 0u);
  const RunOut off = run(drive, "{use_gnss: false}");
  ASSERT_NE(off.summary.ignored.count("gnss not used by configuration"), 0u);
  EXPECT_GT(off.summary.ignored.at("gnss not used by configuration") +
                off.summary.ignored.at("before initialisation"),
            0u);
  EXPECT_EQ(off.summary.events_accounted(), drive.events.size());
  EXPECT_GT(fixes, 5u);
}

TEST(TightEstimator, OdometryAloneDrivesTheFilter) {
  // GIVEN the drive with its IMU and wheel replaced by odometry at 100 Hz (speed 2 % high +
  // noise, yaw rate noise) WHEN located from a known start THEN it tracks like the IMU drive
  // and every odometry sample is used.
  Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  std::mt19937 rng(6);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<io::Event> events;
  std::size_t odometry = 0;
  for (const io::Event& event : drive.events) {
    if (const auto* imu = std::get_if<io::ImuRecord>(&event)) {
      events.emplace_back(
          io::OdometryRecord{imu->t, 1.02 * kDriveSpeed + 0.05 * gauss(rng), 0.003 * gauss(rng)});
      ++odometry;
    } else if (!std::holds_alternative<io::WheelRecord>(event)) {
      events.push_back(event);
    }
  }
  drive.events = events;
  const RunOut out = run(drive, kKnownStart);
  EXPECT_LT(rms_error(drive, out.estimates), 0.4);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
  EXPECT_GT(out.summary.events_used, odometry);
}

TEST(TightModel, RangeJacobianMatchesCentralDifferences) {
  tight::RssiReading reading;
  reading.p_tag_enu = Eigen::Vector3d(6.0, 1.0, 0.0);
  reading.p_antenna_body = Eigen::Vector3d(1.75, -0.75, 0.5);
  for (double yaw : {0.3, std::numbers::pi - 1e-3, -2.0}) {
    const State x = sample_state(yaw);
    const tight::ScalarPrediction p = tight::predict_range(x, reading);
    const Eigen::MatrixXd numeric = numerical_jacobian(
        [&](const State& s) -> Eigen::VectorXd {
          return Eigen::VectorXd::Constant(1, tight::predict_range(s, reading).value);
        },
        x);
    EXPECT_LT((p.H - numeric.row(0)).cwiseAbs().maxCoeff(), kJacobianTol) << "yaw " << yaw;
  }
}

TEST(TightEstimator, RangesUpdateTheFilterDirectly) {
  // GIVEN the drive with every RSSI reading replaced by a range of its link (σ 0.1 m) WHEN
  // located from a known start THEN the track is decimetre-level and every range is used.
  Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  std::mt19937 rng(8);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::size_t ranges = 0;
  for (io::Event& event : drive.events) {
    if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
      const Eigen::Vector2d p = drive.truth(rfid->t);
      const Eigen::Vector3d& l = drive.meta.antennas[static_cast<std::size_t>(rfid->antenna)];
      const Eigen::Vector3d antenna(p.x() + l.x(), p.y() + l.y(), l.z());
      const double d = (antenna - drive.tags.find(rfid->tag_id)->position_enu).norm();
      event = io::RangeRecord{rfid->t, rfid->antenna, rfid->tag_id, d + 0.1 * gauss(rng), 0.1};
      ++ranges;
    }
  }
  ASSERT_GT(ranges, 1000u);
  const RunOut out = run(drive, kKnownStart);
  EXPECT_LT(rms_error(drive, out.estimates), 0.15);
  EXPECT_EQ(out.summary.events_accounted(), drive.events.size());
  EXPECT_EQ(out.summary.ignored.count("sensor not used by this method"), 0u);
}

TEST(TightEstimator, RegressionOnAFixedSeedDrive) {
  // Measured 2026-12-17 on this drive: filtered RMS 0.17 m. The bound leaves a margin of
  // 0.1 m for platform differences in libm; a change beyond it is a change in the method.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 21);
  const RunOut out = run(drive, kKnownStart);
  EXPECT_LT(rms_error(drive, out.estimates), 0.27);
  for (const Estimate& e : out.estimates) EXPECT_EQ(e.lane, 0);
}

TEST(TightEstimator, SelfCalibrationRecoversAMisSetLaw) {
  // GIVEN a law set 6 dB too strong (r1 = −64 instead of the drive's −70 dBm) WHEN the drive
  // is smoothed with two self-calibration passes THEN the refitted law is within 1 dB and
  // 0.15 of the exponent (2 dB noise, ~2 400 readings) and the track is no worse.
  const Drive drive = make_drive(kDriveX0, kDriveSpeed, kDriveSeconds, 9);
  const std::string start = std::string(", ") + kKnownStart + "}";
  const std::string mis_set = "{ranging: {r1: -64, exponent: 2.0}, smooth: true";
  TightEstimator estimator(
      drive.context(),
      TightOptions::from_yaml(YAML::Load(mis_set + ", self_calibration: {passes: 2}" + start)));
  std::vector<Estimate> calibrated;
  for (const io::Event& event : drive.events) estimator.process(event, calibrated);
  estimator.finish(calibrated);
  EXPECT_NEAR(estimator.law().r1, -70.0, 1.0);
  EXPECT_NEAR(estimator.law().exponent, 2.0, 0.15);
  EXPECT_EQ(estimator.summary().events_accounted(), drive.events.size());
  const RunOut plain = run(drive, mis_set + start);
  EXPECT_LE(rms_error(drive, calibrated), rms_error(drive, plain.estimates));
}

TEST(TightOptions, UnknownKeysAndBadValuesNameTheField) {
  EXPECT_THROW(static_cast<void>(TightOptions::from_yaml(YAML::Load("{rssi_sigmaa: 3}"))), Error);
  EXPECT_THROW(static_cast<void>(TightOptions::from_yaml(YAML::Load("{rssi_sigma: -1}"))), Error);
  EXPECT_THROW(
      static_cast<void>(TightOptions::from_yaml(YAML::Load("{smooth: true, smoother_lag_s: 2}"))),
      Error);
  EXPECT_THROW(
      static_cast<void>(TightOptions::from_yaml(YAML::Load("{self_calibration: {passes: 2}}"))),
      Error);  // needs smooth: true
  try {
    static_cast<void>(TightOptions::from_yaml(YAML::Load("{start: {station_step_m: 0}}")));
    FAIL() << "expected an Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("start.station_step_m"), std::string::npos);
  }
  for (const char* bad :
       {"{compass_disturbance: {sigma_rad: -0.01}}", "{compass_disturbance: {decorrelation_m: 0}}",
        "{compass_disturbance: {sigma: 0.03}}"}) {
    EXPECT_THROW(static_cast<void>(TightOptions::from_yaml(YAML::Load(bad))), Error) << bad;
  }
}

TEST(TightOptions, RssiSigmaDefaultsToTheDatasetUnit) {
  Drive drive = make_drive(kDriveX0, kDriveSpeed, 1.0, 1);
  EXPECT_EQ(TightOptions{}.rssi_sigma, 0.0);  // 0 = the unit's default
  EXPECT_EQ(TightEstimator(drive.context(), TightOptions{}).rssi_sigma(), kDefaultRssiSigmaDb);
  drive.meta.rssi_unit = io::RssiUnit::kNormalised255;
  EXPECT_EQ(TightEstimator(drive.context(),
                           TightOptions::from_yaml(YAML::Load("ranging: {r1: 170, exponent: 8.5}")))
                .rssi_sigma(),
            kDefaultRssiSigma255);
  EXPECT_EQ(TightEstimator(drive.context(),
                           TightOptions::from_yaml(YAML::Load("{ranging: {r1: 170, exponent: 8.5}, "
                                                              "rssi_sigma: 5}")))
                .rssi_sigma(),
            5.0);
  EXPECT_THROW(static_cast<void>(TightOptions::from_yaml(YAML::Load("{start: {widen_m: -1}}"))),
               Error);
  for (const char* bad : {"{start: {scale_step: 0.3}}",
                          "{start: {reopen_scale_sigma: 0.3}}",
                          "{start: {reopen_scale_sigma: -0.01}}",
                          "{lock: {outage_s: -1}}",
                          "{outliers: {packet_sigma: -1}}",
                          "{outliers: {min_rows: 2}}",
                          "{start: {confirm_tags: -1}}",
                          "{start: {confirm_tags: 21}}",
                          "{start: {scale_bank_step: -0.01}}",
                          "{start: {scale_bank_step: 0.2}}",
                          "{start: {max_wait_m: -1}}",
                          "{start: {extend_lead: -1}}",
                          "{start: {extend_s: 0}}",
                          "{road_constraint: {heading_release_radps: -0.1}}",
                          "{road_constraint: {heading_release_s: -1}}",
                          "{start: {offset_bank_m: -0.5}}",
                          "{start: {offset_bank_m: 11}}",
                          "{start: {offset_bank_count: 0}}",
                          "{start: {offset_bank_count: 6}}",
                          "{start: {offset_bank_lateral_m: -1}}",
                          "{start: {offset_bank_m: 0.5, scale_bank_step: 0.03}}",
                          "{start: {offset_bank_scale_step: -0.01}}",
                          "{start: {offset_bank_scale_step: 0.2}}"}) {
    EXPECT_THROW(static_cast<void>(TightOptions::from_yaml(YAML::Load(bad))), Error) << bad;
  }
}

TEST(TightOptions, NormalisedRssiNeedsALaw) {
  Drive drive = make_drive(kDriveX0, kDriveSpeed, 1.0, 1);
  drive.meta.rssi_unit = io::RssiUnit::kNormalised255;
  EXPECT_THROW(TightEstimator(drive.context(), TightOptions{}), Error);
  const TightEstimator ok(drive.context(),
                          TightOptions::from_yaml(YAML::Load("ranging: {r1: 170, exponent: 8.5}")));
  EXPECT_EQ(ok.law().r1, 170.0);

  // No tag map (a GNSS / IMU-only drive): no reading can be converted, none needs a law; the
  // drive's readings are then unknown tags, every event still accounted.
  drive.tags = site::TagDatabase();
  TightEstimator untagged(drive.context(), TightOptions{});
  std::vector<Estimate> out;
  for (const io::Event& event : drive.events) untagged.process(event, out);
  untagged.finish(out);
  EXPECT_EQ(untagged.summary().events_accounted(), drive.events.size());
  EXPECT_GT(untagged.summary().rejected.count("unknown_tag"), 0u);
}

}  // namespace

}  // namespace tagnav::estimators
