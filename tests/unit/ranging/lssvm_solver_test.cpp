#include "tagnav/ranging/lssvm_solver.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "tagnav/core/error.hpp"

namespace tagnav::ranging::lssvm {
namespace {

// Relative accuracy of the KKT identities: a 40×40 Cholesky with cond(Ω + I/γ) ≤ 1 + Nγ ≈ 4e3
// loses ~12 digits at worst of 16.
constexpr double kKktRelTol = 1e-8;

struct Data {
  Eigen::VectorXd x, y;
};

// Standardised inputs on [−2, 2] with a smooth response and optional noise.
Data noisy_data(int n, double noise_sd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  Data d{Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (int i = 0; i < n; ++i) {
    d.x[i] = ux(rng);
    d.y[i] = std::exp(-0.8 * d.x[i]) + 0.3 * std::sin(2.0 * d.x[i]) + noise_sd * noise(rng);
  }
  return d;
}

TEST(LssvmSolve, SatisfiesKktConditionsOfEquation5) {
  const Data d = noisy_data(40, 0.1, 11);
  for (const double gamma : {0.5, 10.0, 100.0}) {
    const Eigen::MatrixXd omega = kernel_matrix(d.x, d.x, 0.4);
    const Solution s = solve(omega, d.y, gamma);
    ASSERT_TRUE(s.ok);
    const Eigen::VectorXd e = d.y - fitted(omega, s);  // eq. (3): e_k = y_k − f(x_k)
    const double scale = s.alpha.cwiseAbs().sum();
    EXPECT_LE(std::abs(s.alpha.sum()), kKktRelTol * scale) << "Σα = 0, gamma " << gamma;
    EXPECT_LE((s.alpha - gamma * e).cwiseAbs().maxCoeff(),
              kKktRelTol * s.alpha.cwiseAbs().maxCoeff())
        << "α = γ e, gamma " << gamma;
  }
}

// Quantised inputs (a 0.25 grid on [−2, 2]: 17 distinct values) with repeated samples, as
// integer RSSI readings are after standardisation.
Data quantised_data(int n, std::uint64_t seed) {
  Data d = noisy_data(n, 0.2, seed);
  for (int i = 0; i < n; ++i) d.x[i] = 0.25 * std::round(4.0 * d.x[i]);
  return d;
}

TEST(LssvmGrouped, GroupsEqualInputsWithCountsAndMeans) {
  Eigen::VectorXd x(6), y(6);
  x << 0.5, -1.0, 0.5, 2.0, -1.0, 0.5;
  y << 1.0, 4.0, 2.0, 7.0, 6.0, 6.0;
  const GroupedSamples g = group_equal_inputs(x, y);
  ASSERT_EQ(g.inputs.size(), 3);
  EXPECT_EQ(g.inputs[0], -1.0);
  EXPECT_EQ(g.inputs[1], 0.5);
  EXPECT_EQ(g.inputs[2], 2.0);
  EXPECT_EQ(g.counts[0], 2.0);
  EXPECT_EQ(g.counts[1], 3.0);
  EXPECT_EQ(g.counts[2], 1.0);
  EXPECT_DOUBLE_EQ(g.mean_targets[0], 5.0);
  EXPECT_DOUBLE_EQ(g.mean_targets[1], 3.0);
  EXPECT_DOUBLE_EQ(g.mean_targets[2], 7.0);
  const std::vector<Eigen::Index> expected{1, 0, 1, 2, 0, 1};
  EXPECT_EQ(g.group, expected);
}

TEST(LssvmGrouped, EqualsTheFullSolveSummedOverEqualInputs) {
  const Data d = quantised_data(150, 13);
  const GroupedSamples g = group_equal_inputs(d.x, d.y);
  ASSERT_LT(g.inputs.size(), 20);  // the reduction is real: 150 samples, ≤ 17 inputs
  // The 150×150 and the U×U solves are both well conditioned (cond ≤ 1 + Nγ); their results
  // are O(1..γ) and agree to ~1e-12 relative; 1e-9 leaves room for the larger γ.
  constexpr double kSameModelRelTol = 1e-9;
  for (const double sigma : {0.2, 0.6}) {
    for (const double gamma : {0.05, 2.0, 300.0}) {
      const Solution full = solve(kernel_matrix(d.x, d.x, sigma), d.y, gamma);
      const Solution grouped = solve_grouped(kernel_matrix(g.inputs, g.inputs, sigma), g, gamma);
      ASSERT_TRUE(full.ok && grouped.ok);
      Eigen::VectorXd summed = Eigen::VectorXd::Zero(g.inputs.size());
      for (Eigen::Index k = 0; k < d.x.size(); ++k) {
        summed[g.group[static_cast<std::size_t>(k)]] += full.alpha[k];
      }
      const double scale = summed.cwiseAbs().maxCoeff();
      EXPECT_LE((grouped.alpha - summed).cwiseAbs().maxCoeff(), kSameModelRelTol * scale)
          << "sigma " << sigma << " gamma " << gamma;
      EXPECT_NEAR(grouped.bias, full.bias, kSameModelRelTol * std::max(1.0, std::abs(full.bias)))
          << "sigma " << sigma << " gamma " << gamma;
    }
  }
}

TEST(LssvmGrouped, WithoutRepeatsIsTheFullSolve) {
  const Data d = noisy_data(40, 0.1, 3);
  const GroupedSamples g = group_equal_inputs(d.x, d.y);
  ASSERT_EQ(g.inputs.size(), 40);
  const Solution full = solve(kernel_matrix(d.x, d.x, 0.4), d.y, 10.0);
  const Solution grouped = solve_grouped(kernel_matrix(g.inputs, g.inputs, 0.4), g, 10.0);
  ASSERT_TRUE(full.ok && grouped.ok);
  for (Eigen::Index k = 0; k < 40; ++k) {
    EXPECT_NEAR(grouped.alpha[g.group[static_cast<std::size_t>(k)]], full.alpha[k],
                kKktRelTol * full.alpha.cwiseAbs().maxCoeff());
  }
  EXPECT_NEAR(grouped.bias, full.bias, kKktRelTol);
}

TEST(LssvmLoo, ClosedFormEqualsExplicitRefits) {
  const Data d = noisy_data(25, 0.2, 5);
  const double gamma = 7.0, sigma = 0.6;
  const LooResult loo = leave_one_out(kernel_matrix(d.x, d.x, sigma), d.y, gamma);
  ASSERT_TRUE(loo.ok);
  // Both sides are O(1) and come from well-conditioned 25×25 solves.
  constexpr double kLooTol = 1e-10;
  double mse = 0.0;
  for (int k = 0; k < 25; ++k) {
    Eigen::VectorXd xr(24), yr(24);
    for (int i = 0, j = 0; i < 25; ++i) {
      if (i == k) continue;
      xr[j] = d.x[i];
      yr[j] = d.y[i];
      ++j;
    }
    const Solution s = solve(kernel_matrix(xr, xr, sigma), yr, gamma);
    ASSERT_TRUE(s.ok);
    Eigen::VectorXd xk(1);
    xk[0] = d.x[k];
    const double f_minus_k = (kernel_matrix(xk, xr, sigma) * s.alpha)(0) + s.bias;
    EXPECT_NEAR(loo.residuals[k], d.y[k] - f_minus_k, kLooTol) << "k = " << k;
    mse += (d.y[k] - f_minus_k) * (d.y[k] - f_minus_k);
  }
  EXPECT_NEAR(loo.mse, mse / 25.0, kLooTol);
}

TEST(LssvmSearch, FindsInteriorOptimumThatBeatsTheGrid) {
  const Data d = noisy_data(80, 0.1, 9);
  SearchOptions options;
  const SearchResult r = search_hyper_parameters(d.x, d.y, options);
  ASSERT_TRUE(r.ok);
  EXPECT_GT(r.evaluations, options.gamma_points * options.sigma_points);
  // The LOO MSE cannot be below the noise variance by much, nor far above it for a smooth
  // response with 80 points: within [0.5, 2] × 0.01.
  EXPECT_GT(r.loo_mse, 0.5 * 0.01);
  EXPECT_LT(r.loo_mse, 2.0 * 0.01);
  // No grid point is better than the refined optimum.
  const double step_g =
      (options.log10_gamma_max - options.log10_gamma_min) / (options.gamma_points - 1);
  const double step_s =
      (options.log10_sigma_max - options.log10_sigma_min) / (options.sigma_points - 1);
  for (int i = 0; i < options.sigma_points; ++i) {
    for (int j = 0; j < options.gamma_points; ++j) {
      const double sigma = std::pow(10.0, options.log10_sigma_min + i * step_s);
      const double gamma = std::pow(10.0, options.log10_gamma_min + j * step_g);
      const LooResult loo = leave_one_out(kernel_matrix(d.x, d.x, sigma), d.y, gamma);
      if (loo.ok) {
        EXPECT_GE(loo.mse, r.loo_mse);
      }
    }
  }
}

TEST(LssvmSearch, RejectsInvalidOptions) {
  SearchOptions options;
  options.gamma_points = 1;
  EXPECT_THROW(options.validate(), Error);
}

TEST(FixedSize, ApproachesExactSolveAsPrototypesGrowToN) {
  const Data d = noisy_data(150, 0.1, 21);
  const double gamma = 50.0, sigma = 0.3;
  const Eigen::MatrixXd omega = kernel_matrix(d.x, d.x, sigma);
  const Solution exact = solve(omega, d.y, gamma);
  ASSERT_TRUE(exact.ok);
  Eigen::VectorXd grid = Eigen::VectorXd::LinSpaced(201, -2.0, 2.0);
  const Eigen::VectorXd f_exact =
      (kernel_matrix(grid, d.x, sigma) * exact.alpha).array() + exact.bias;
  double previous = HUGE_VAL;
  for (const std::size_t m : {6, 10, 16, 30, 150}) {
    const FixedSizeSolution fs =
        solve_fixed_size(d.x, d.y, quantile_prototypes(d.x, m), gamma, sigma);
    ASSERT_TRUE(fs.ok) << m;
    const Eigen::VectorXd f = (kernel_matrix(grid, fs.centres, sigma) * fs.beta).array() + fs.bias;
    const double gap = (f - f_exact).cwiseAbs().maxCoeff();
    EXPECT_LE(gap, previous * 1.0001) << "prototypes " << m;  // non-increasing
    previous = gap;
  }
  // All N points as candidates: the pivoted Cholesky keeps every direction above 1e-12
  // variance, so the result equals eq. (6) to that level (response O(1)).
  constexpr double kFullRankTol = 1e-5;
  EXPECT_LT(previous, kFullRankTol);
}

TEST(FixedSize, QuantilePrototypesDropTies) {
  Eigen::VectorXd x(8);
  x << 3, 1, 1, 1, 2, 2, 3, 3;
  const Eigen::VectorXd p = quantile_prototypes(x, 8);
  ASSERT_EQ(p.size(), 3);
  EXPECT_EQ(p[0], 1.0);
  EXPECT_EQ(p[2], 3.0);
}

TEST(StratifiedSubsample, SpreadsOverSortedInputs) {
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(100, 0.0, 99.0).reverse();
  const auto picked = stratified_subsample(x, 10);
  ASSERT_EQ(picked.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i)
    EXPECT_EQ(x[static_cast<Eigen::Index>(picked[i])], 5.0 + 10.0 * i);
}

}  // namespace
}  // namespace tagnav::ranging::lssvm
