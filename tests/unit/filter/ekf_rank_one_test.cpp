// The EKF's one-row update (Ekf::update_one_row, the rank-1 algebra) against the textbook
// Joseph product in long double, against the general stacked path, and its statuses.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>

#include "tagnav/filter/ekf.hpp"

namespace tagnav::filter {
namespace {

constexpr int kN = 5;
using State = Vector<kN>;
using Cov = Matrix<kN>;
using LongState = Eigen::Matrix<long double, kN, 1>;
using LongCov = Eigen::Matrix<long double, kN, kN>;

// A linear 5-state process (the update under test does not depend on it).
struct Still {
  static constexpr int kStateDim = kN;
  using State = Vector<kN>;
  using Input = double;
  static constexpr bool is_angle(int i) { return i == 4; }
  State predict(const State& x, const Input&, double) const { return x; }
  Cov noise(const State&, const Input&, double dt) const { return 1e-3 * dt * Cov::Identity(); }
  Cov jacobian(const State&, const Input&, double) const { return Cov::Identity(); }
};

// One linear row z = h^T x with variance r, with the in-place interface (so that a one-row
// update takes the rank-1 path) and optionally as an angle row.
struct InPlaceRow {
  Eigen::Matrix<double, 1, kN> h;
  double r = 1.0;
  bool angle = false;
  Eigen::Index size() const { return 1; }
  bool is_angle(Eigen::Index) const { return angle; }
  void predict_into(const State& x, Eigen::Ref<Eigen::VectorXd> z) const { z(0) = h.dot(x); }
  void jacobian_into(const State&, Eigen::Ref<MeasurementJacobian<kN>> H) const { H.row(0) = h; }
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const { R(0, 0) = r; }
  Eigen::VectorXd predict(const State& x) const { return Eigen::VectorXd::Constant(1, h.dot(x)); }
  MeasurementJacobian<kN> jacobian(const State&) const { return h; }
  Eigen::MatrixXd noise() const { return Eigen::MatrixXd::Constant(1, 1, r); }
};

// The same row without the in-place interface: the filter's general (heap-sized, Cholesky)
// update path.
struct PlainRow {
  InPlaceRow row;
  Eigen::Index size() const { return 1; }
  bool is_angle(Eigen::Index i) const { return row.is_angle(i); }
  Eigen::VectorXd predict(const State& x) const { return row.predict(x); }
  MeasurementJacobian<kN> jacobian(const State& x) const { return row.jacobian(x); }
  Eigen::MatrixXd noise() const { return row.noise(); }
};

static_assert(InPlaceDifferentiableMeasurementModel<InPlaceRow, kN>);
static_assert(!InPlaceMeasurementModel<PlainRow, kN>);

Cov random_spd(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Cov A;
  for (int i = 0; i < kN * kN; ++i) A(i) = n(rng);
  Cov P = A * A.transpose() + 0.1 * Cov::Identity();
  return 0.5 * (P + P.transpose());
}

// The textbook update in long double: K = P h / (h^T P h + r), x + K y and the full Joseph
// product (I - K h^T) P (I - K h^T)^T + K r K^T (or (I - K h^T) P).
void reference_update(const State& x, const Cov& P, const InPlaceRow& row, double z, bool joseph,
                      LongState& x_out, LongCov& P_out) {
  const LongCov Pl = P.cast<long double>();
  const LongState hl = row.h.transpose().cast<long double>();
  const long double s = hl.dot(Pl * hl) + static_cast<long double>(row.r);
  const LongState K = Pl * hl / s;
  x_out = x.cast<long double>() + K * (static_cast<long double>(z) - hl.dot(x.cast<long double>()));
  const LongCov A = LongCov::Identity() - K * hl.transpose();
  P_out =
      joseph ? LongCov(A * Pl * A.transpose() + K * static_cast<long double>(row.r) * K.transpose())
             : LongCov(A * Pl);
}

// The rank-1 arithmetic and the long-double product differ by double round-off on entries of
// O(1..10) (products of O(10) numbers, a division): 1e-13 relative to the largest entry.
constexpr double kRoundOffRelative = 1e-13;

TEST(EkfRankOne, EqualsTheFullJosephProductToRoundOff) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> variance(0.01, 4.0);
  for (int joseph = 0; joseph < 2; ++joseph) {
    for (int trial = 0; trial < 200; ++trial) {
      const Cov P = random_spd(rng);
      State x;
      for (int i = 0; i < kN; ++i) x(i) = 0.3 * n(rng);
      InPlaceRow row;
      for (int i = 0; i < kN; ++i) row.h(i) = n(rng);
      row.r = variance(rng);
      const double z = row.h.dot(x) + n(rng);
      EkfOptions options;
      options.joseph_form = joseph != 0;
      Ekf<Still> ekf(Still{}, x, P, options);
      ASSERT_TRUE(ekf.update(row, Eigen::VectorXd::Constant(1, z)).applied());
      LongState x_ref;
      LongCov P_ref;
      reference_update(x, P, row, z, joseph != 0, x_ref, P_ref);
      const double scale = std::max(1.0, P.cwiseAbs().maxCoeff());
      EXPECT_LT((ekf.state().cast<long double>() - x_ref).cwiseAbs().maxCoeff(),
                kRoundOffRelative * scale)
          << "trial " << trial;
      EXPECT_LT((ekf.covariance().cast<long double>() - P_ref).cwiseAbs().maxCoeff(),
                kRoundOffRelative * scale)
          << "trial " << trial;
      // Exactly symmetric: each entry is evaluated so that (i, j) and (j, i) are the same sum.
      EXPECT_TRUE(ekf.covariance() == ekf.covariance().transpose());
    }
  }
}

// The algebra the rank-1 Joseph form rests on, for any gain K (not only the optimal one):
// (I - K h^T) P (I - K h^T)^T + K r K^T = P - K (P h)^T - (P h) K^T + (h^T P h + r) K K^T.
TEST(EkfRankOne, JosephExpansionHoldsForAnyGain) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const LongCov P = random_spd(rng).cast<long double>();
    LongState h, K;
    for (int i = 0; i < kN; ++i) {
      h(i) = n(rng);
      K(i) = n(rng);
    }
    const long double r = 0.5L + trial * 0.01L;
    const LongCov A = LongCov::Identity() - K * h.transpose();
    const LongCov product = A * P * A.transpose() + K * r * K.transpose();
    const LongState ph = P * h;
    const LongCov expanded =
        P - K * ph.transpose() - ph * K.transpose() + (h.dot(ph) + r) * K * K.transpose();
    // long double round-off on O(10..100) entries.
    EXPECT_LT((product - expanded).cwiseAbs().maxCoeff(), 1e-14L * (1 + product.norm()));
  }
}

TEST(EkfRankOne, EqualsTheGeneralStackedPathToRoundOff) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int joseph = 0; joseph < 2; ++joseph) {
    EkfOptions options;
    options.joseph_form = joseph != 0;
    const Cov P0 = random_spd(rng);
    const State x0 = State::Constant(0.1);
    Ekf<Still> fast(Still{}, x0, P0, options);
    Ekf<Still> general(Still{}, x0, P0, options);
    for (int k = 0; k < 100; ++k) {
      InPlaceRow row;
      for (int i = 0; i < kN; ++i) row.h(i) = n(rng);
      row.r = 0.2;
      row.angle = k % 3 == 0;
      const Eigen::VectorXd z = Eigen::VectorXd::Constant(1, row.h.dot(fast.state()) + n(rng));
      ASSERT_TRUE(fast.update(row, z).applied());
      ASSERT_TRUE(general.update(PlainRow{row}, z).applied());
      ASSERT_TRUE(fast.predict(0.0, 0.1).ok());
      ASSERT_TRUE(general.predict(0.0, 0.1).ok());
      // 100 steps of round-off on O(0.01..1) numbers.
      ASSERT_LT((fast.state() - general.state()).cwiseAbs().maxCoeff(), 1e-12) << k;
      ASSERT_LT((fast.covariance() - general.covariance()).cwiseAbs().maxCoeff(), 1e-12) << k;
    }
  }
}

TEST(EkfRankOne, WrapsAnAngleInnovation) {
  const State x = (State() << 0, 0, 0, 0, 3.1).finished();
  Ekf<Still> ekf(Still{}, x, 0.01 * Cov::Identity());
  InPlaceRow compass;
  compass.h = Eigen::Matrix<double, 1, kN>::Unit(4);
  compass.r = 0.01;
  compass.angle = true;
  // Measured -3.1 rad: 0.083 rad past +pi from 3.1, not 6.2 rad below it.
  ASSERT_TRUE(ekf.update(compass, Eigen::VectorXd::Constant(1, -3.1)).applied());
  const double innovation = 2.0 * M_PI - 6.2;
  EXPECT_NEAR(math::angle_difference(ekf.state()(4), 3.1), 0.5 * innovation, 1e-12);
}

TEST(EkfRankOne, StatusesLeaveTheFilterUnchanged) {
  std::mt19937 rng(2);
  const Cov P = random_spd(rng);
  const State x = State::Constant(0.5);
  InPlaceRow row;
  row.h << 1, 0, 0, 0, 0;
  row.r = 0.1;
  const auto unchanged = [&](const Ekf<Still>& ekf) {
    return ekf.state() == x && ekf.covariance() == P;
  };
  {
    Ekf<Still> ekf(Still{}, x, P);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(ekf.update(row, Eigen::VectorXd::Constant(1, nan)).status, UpdateStatus::kNotFinite);
    EXPECT_TRUE(unchanged(ekf));
    InPlaceRow bad = row;
    bad.h(2) = nan;
    EXPECT_EQ(ekf.update(bad, Eigen::VectorXd::Constant(1, 0.0)).status, UpdateStatus::kNotFinite);
    InPlaceRow blind = row;  // h = 0 and r = 0: S = 0
    blind.h.setZero();
    blind.r = 0.0;
    EXPECT_EQ(ekf.update(blind, Eigen::VectorXd::Constant(1, 0.0)).status,
              UpdateStatus::kInnovationNotPositiveDefinite);
    EXPECT_EQ(ekf.update(row, Eigen::Vector2d(0.0, 0.0)).status, UpdateStatus::kDimensionMismatch);
    EXPECT_TRUE(unchanged(ekf));
  }
  {
    EkfOptions options;
    options.gate_probability = 0.99;
    options.diagnostics = true;
    Ekf<Still> ekf(Still{}, x, P, options);
    const double s = P(0, 0) + row.r;
    const double y = 10.0 * std::sqrt(s);  // 10 sigma
    const UpdateResult result = ekf.update(row, Eigen::VectorXd::Constant(1, x(0) + y));
    EXPECT_EQ(result.status, UpdateStatus::kGated);
    EXPECT_NEAR(result.nis, 100.0, 1e-9);
    EXPECT_GT(result.gate_threshold, 6.0);  // chi-square(1) at 0.99: 6.63
    ASSERT_TRUE(result.diagnostics.has_value());
    ASSERT_EQ(result.diagnostics->innovation.size(), 1);
    EXPECT_NEAR(result.diagnostics->innovation(0), y, 1e-12);
    ASSERT_EQ(result.diagnostics->innovation_covariance.size(), 1);
    EXPECT_NEAR(result.diagnostics->innovation_covariance(0, 0), s, 1e-12);
    EXPECT_TRUE(unchanged(ekf));
  }
}

}  // namespace
}  // namespace tagnav::filter
