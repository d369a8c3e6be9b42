// The small dense kernels the filter updates are built on (update_rows.hpp, sigma_points.hpp,
// detail.hpp): the 5 × 5 LDL^T-based Cholesky factor, the small Cholesky with reciprocal
// pivots and its substitutions, and the one-pass finiteness check. Each is checked against
// Eigen's own decompositions or the definition, on random SPD matrices and on failure cases.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>

#include "tagnav/filter/detail.hpp"
#include "tagnav/filter/sigma_points.hpp"
#include "tagnav/filter/update_rows.hpp"

namespace tagnav::filter {
namespace {

// Factors of well-conditioned (cond ≤ ~1e3) O(1) matrices agree to a few ulps times the
// size; 1e-12 relative leaves a margin of ~100 over what was measured (≤ 2e-15).
constexpr double kFactorRelTol = 1e-12;
// d · fl(1 / d) is within an ulp or two (2.2e-16 each) of 1.
constexpr double kReciprocalTol = 1e-15;

template <int N>
Matrix<N> random_spd(std::mt19937_64& rng) {
  std::normal_distribution<double> unit(0.0, 1.0);
  Matrix<N> A;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) A(i, j) = unit(rng);
  }
  return A * A.transpose() + 0.1 * Matrix<N>::Identity();
}

TEST(CholeskyLower, EqualsEigensFactorOnRandomSpdMatrices) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const Matrix<5> P = random_spd<5>(rng);
    Matrix<5> L;
    ASSERT_TRUE(detail::cholesky_lower(P, L));
    const Matrix<5> reference = P.llt().matrixL();
    EXPECT_LE((L - reference).cwiseAbs().maxCoeff(), kFactorRelTol * reference.norm()) << trial;
    EXPECT_TRUE(L.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().isZero(0.0));
    EXPECT_LE((L * L.transpose() - P).cwiseAbs().maxCoeff(), kFactorRelTol * P.norm());
  }
}

// The LDL^T recurrence of cholesky_lower as plain loops (its form before the compile-time
// unrolling): the unrolled factor must perform the same operations in the same order.
template <int N>
Matrix<N> ldlt_cholesky_loops(const Matrix<N>& P) {
  Matrix<N> E;
  Matrix<N> L = Matrix<N>::Zero();
  for (int j = 0; j < N; ++j) {
    double pivot = P(j, j);
    for (int k = 0; k < j; ++k) pivot -= L(j, k) * E(j, k);
    const double inv_pivot = 1.0 / pivot;
    L(j, j) = pivot;
    for (int i = j + 1; i < N; ++i) {
      double v = P(i, j);
      for (int k = 0; k < j; ++k) v -= L(i, k) * E(j, k);
      E(i, j) = v;
      L(i, j) = v * inv_pivot;
    }
  }
  for (int j = 0; j < N; ++j) {
    const double d = std::sqrt(L(j, j));
    L(j, j) = d;
    for (int i = j + 1; i < N; ++i) L(i, j) *= d;
  }
  return L;
}

TEST(CholeskyLower, UnrolledFactorIsBitIdenticalToTheLoops) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    const Matrix<5> P = random_spd<5>(rng);
    Matrix<5> L = Matrix<5>::Constant(7.0);  // the upper triangle must be overwritten
    ASSERT_TRUE(detail::cholesky_lower(P, L));
    EXPECT_EQ(L, ldlt_cholesky_loops(P)) << trial;
    const Matrix<3> P3 = random_spd<3>(rng);
    Matrix<3> L3;
    ASSERT_TRUE(detail::cholesky_lower(P3, L3));
    EXPECT_EQ(L3, ldlt_cholesky_loops(P3)) << trial;
  }
}

TEST(CholeskyLower, RefusesIndefiniteAndNonFiniteMatrices) {
  Matrix<5> L;
  Matrix<5> P = Matrix<5>::Identity();
  P(3, 3) = -1e-3;
  EXPECT_FALSE(detail::cholesky_lower(P, L));
  P = Matrix<5>::Identity();
  P(4, 4) = 0.0;  // semidefinite: the last pivot is exactly 0
  EXPECT_FALSE(detail::cholesky_lower(P, L));
  P = Matrix<5>::Identity();
  P(2, 1) = P(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(detail::cholesky_lower(P, L));
  P = Matrix<5>::Identity();
  P(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(detail::cholesky_lower(P, L));
}

TEST(SmallCholesky, FactorsAndSolvesWithReciprocalPivots) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Matrix3d S = random_spd<3>(rng);
    Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
    Eigen::Vector3d inv_diag;
    ASSERT_TRUE(detail::small_cholesky(S, L, inv_diag));
    const Eigen::Matrix3d reference = S.llt().matrixL();
    EXPECT_LE((L.triangularView<Eigen::Lower>().toDenseMatrix() - reference).cwiseAbs().maxCoeff(),
              kFactorRelTol * reference.norm());
    EXPECT_LE((inv_diag.cwiseProduct(L.diagonal()) - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff(),
              kReciprocalTol);
    // S X = B through the two substitutions; and |L^-1 y|² = y^T S^-1 y.
    Eigen::Matrix<double, 3, 5> B;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 5; ++j) B(i, j) = unit(rng);
    }
    Eigen::Matrix<double, 3, 5> X = B;
    detail::forward_substitute(L, inv_diag, X);
    detail::backward_substitute(L, inv_diag, X);
    EXPECT_LE((S * X - B).cwiseAbs().maxCoeff(), kFactorRelTol * S.norm() * X.norm());
    const Eigen::Vector3d y = B.col(0);
    const double reference_nis = y.dot(S.llt().solve(y));
    EXPECT_NEAR(detail::small_mahalanobis_squared(L, inv_diag, y), reference_nis,
                kFactorRelTol * std::max(1.0, reference_nis));
  }
  Eigen::Matrix2d S;
  S << 1.0, 2.0, 2.0, 1.0;  // indefinite
  Eigen::Matrix2d L = Eigen::Matrix2d::Zero();
  Eigen::Vector2d inv_diag;
  EXPECT_FALSE(detail::small_cholesky(S, L, inv_diag));
}

TEST(AllFinite, IsTrueExactlyWhenEveryEntryOfEveryArgumentIsFinite) {
  const Eigen::Vector3d x(1.0, -0.0, 1e308);
  const Matrix<2> P = Matrix<2>::Constant(-1e308);
  EXPECT_TRUE(detail::all_finite(x, P));
  EXPECT_TRUE(detail::all_finite(Eigen::VectorXd()));  // nothing to check
  for (const double bad :
       {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
        std::numeric_limits<double>::quiet_NaN()}) {
    Eigen::Vector3d y = x;
    y(1) = bad;
    EXPECT_FALSE(detail::all_finite(y)) << bad;
    EXPECT_FALSE(detail::all_finite(P, y)) << bad;
    Matrix<2> Q = P;
    Q(1, 0) = bad;
    EXPECT_FALSE(detail::all_finite(x, Q)) << bad;
  }
}

}  // namespace
}  // namespace tagnav::filter
