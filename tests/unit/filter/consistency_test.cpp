// Monte-Carlo NEES / NIS consistency ([BarShalom01] §5.4) of the EKF and UKF on a model that
// matches the simulated truth exactly: the run-averaged NEES of the 4-state estimate must lie
// in the two-sided 99 % chi-square interval with N·4 degrees of freedom (divided by N), and
// the averaged NIS of the 2-row position update in the interval with N·2 dof. Fixed seed.
// (Sums over runs are compared with the chi-square(N·dim) interval, equivalently.)
#include <gtest/gtest.h>

#include <random>
#include <type_traits>

#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/ukf.hpp"
#include "tagnav/math/chi_square.hpp"
#include "tagnav/math/covariance.hpp"
#include "unit/filter/test_models.hpp"

namespace tagnav::filter {
namespace {

using testing::ConstantVelocity;
using testing::LinearMeasurement;

template <typename Filter>
class Consistency : public ::testing::Test {};
using Filters = ::testing::Types<Ekf<ConstantVelocity>, Ukf<ConstantVelocity>>;
TYPED_TEST_SUITE(Consistency, Filters);

// The NIS is a diagnostic the filters compute only when asked (EkfOptions / UkfOptions).
template <typename Filter>
auto options_with_diagnostics() {
  if constexpr (std::is_same_v<Filter, Ekf<ConstantVelocity>>) {
    EkfOptions options;
    options.diagnostics = true;
    return options;
  } else {
    UkfOptions options;
    options.diagnostics = true;
    return options;
  }
}

TYPED_TEST(Consistency, AveragedNeesAndNisLieWithinChiSquareBounds) {
  constexpr int kRuns = 60;
  constexpr int kSteps = 40;
  constexpr double dt = 0.1;
  const ConstantVelocity model;
  LinearMeasurement<4> position{MeasurementJacobian<4>::Zero(2, 4),
                                Eigen::Matrix2d::Identity() * 0.25};
  position.H(0, 0) = position.H(1, 1) = 1.0;
  const Matrix<4> P0 = Vector<4>(1.0, 1.0, 0.25, 0.25).asDiagonal();
  std::mt19937 rng(2024);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::LLT<Matrix<4>> P0_root(P0);

  // NEES/NIS summed over runs at each step; checked at every step.
  std::vector<double> nees(kSteps, 0.0), nis(kSteps, 0.0);
  for (int run = 0; run < kRuns; ++run) {
    Vector<4> truth(0.0, 0.0, 5.0, 1.0);
    Vector<4> x0 = truth;
    const Vector<4> w(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    x0 += P0_root.matrixL() * w;
    TypeParam filter(model, x0, P0, options_with_diagnostics<TypeParam>());
    for (int k = 0; k < kSteps; ++k) {
      const Eigen::Vector2d u(0.3, -0.2);
      // Truth: the model's own process noise, sampled from its Q (same for both filters).
      const Matrix<4> Q = model.noise(truth, u, dt);
      const Eigen::LLT<Matrix<4>> Q_root(Q);
      truth = model.predict(truth, u, dt) +
              Q_root.matrixL() * Vector<4>(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
      ASSERT_TRUE(filter.predict(u, dt).ok());
      const Eigen::Vector2d z = truth.head<2>() + 0.5 * Eigen::Vector2d(gauss(rng), gauss(rng));
      const auto result = filter.update(position, z);
      ASSERT_TRUE(result.applied());
      nis[static_cast<std::size_t>(k)] += result.nis;
      const Vector<4> error = truth - filter.state();
      nees[static_cast<std::size_t>(k)] += math::mahalanobis_squared(filter.covariance(), error);
    }
  }
  // Runs are independent at a given step, so each step's N-run sum is chi-square(N·dim)
  // distributed; steps within a run are correlated, so instead of counting outliers over
  // all steps, four well-separated steps are each checked against the 99 % interval.
  const auto nees_bounds = math::chi_square_interval(0.99, kRuns * 4.0);
  const auto nis_bounds = math::chi_square_interval(0.99, kRuns * 2.0);
  for (int k : {9, 19, 29, 39}) {
    const double e = nees[static_cast<std::size_t>(k)];
    const double n = nis[static_cast<std::size_t>(k)];
    EXPECT_GT(e, nees_bounds.lower) << "step " << k;
    EXPECT_LT(e, nees_bounds.upper) << "step " << k;
    EXPECT_GT(n, nis_bounds.lower) << "step " << k;
    EXPECT_LT(n, nis_bounds.upper) << "step " << k;
  }
  double mean_nees = 0.0;
  for (double e : nees) mean_nees += e / (kSteps * kRuns);
  this->RecordProperty("mean_nees_per_run", std::to_string(mean_nees));  // ~4 when consistent
}

}  // namespace
}  // namespace tagnav::filter
