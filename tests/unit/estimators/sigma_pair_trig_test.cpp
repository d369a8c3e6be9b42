// song::pair_cos_sin_small_delta (song_motion_model.hpp), the sincos-free cos ψ, sin ψ of a
// symmetric sigma pair ψ0 ± δ used by MotionModel::predict_points: against std::cos/std::sin
// of the pair's own angles, and its fallbacks to pair_cos_sin().
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tagnav/estimators/song_motion_model.hpp"

namespace tagnav::estimators::song {
namespace {

// Polynomials truncated below half an ulp, then one angle addition from c0, s0: a few ulps
// (2.2e-16 each) of values in [−1, 1]; measured ≤ 4.5e-16.
constexpr double kTrigRoundOff = 1e-15;

TEST(PairCosSinSmallDelta, EqualsSincosOfBothPointsUpToRoundOff) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> heading(-3.2, 3.2);
  std::uniform_real_distribution<double> spread(-0.5, 0.5);
  double worst = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    const double psi0 = heading(rng);
    const double delta = trial < 10 ? 1e-3 * trial : spread(rng);
    const double psi_plus = psi0 + delta;
    const double psi_minus = psi0 - delta;
    const PairCosSin cs =
        pair_cos_sin_small_delta(psi0, std::cos(psi0), std::sin(psi0), psi_plus, psi_minus);
    for (const double e : {cs.c_plus - std::cos(psi_plus), cs.s_plus - std::sin(psi_plus),
                           cs.c_minus - std::cos(psi_minus), cs.s_minus - std::sin(psi_minus)}) {
      worst = std::max(worst, std::abs(e));
    }
  }
  EXPECT_LE(worst, kTrigRoundOff);
}

TEST(PairCosSinSmallDelta, WideOrAsymmetricPairsTakePairCosSin) {
  const double psi0 = 0.8;
  const double c0 = std::cos(psi0);
  const double s0 = std::sin(psi0);
  for (const auto& [plus, minus] : {std::pair{psi0 + 0.6, psi0 - 0.6},     // |δ| > 0.5
                                    std::pair{psi0 + 0.1, psi0 - 0.2}}) {  // asymmetric
    const PairCosSin fast = pair_cos_sin_small_delta(psi0, c0, s0, plus, minus);
    const PairCosSin direct = pair_cos_sin(psi0, c0, s0, plus, minus);
    EXPECT_EQ(fast.c_plus, direct.c_plus);
    EXPECT_EQ(fast.s_plus, direct.s_plus);
    EXPECT_EQ(fast.c_minus, direct.c_minus);
    EXPECT_EQ(fast.s_minus, direct.s_minus);
  }
}

}  // namespace
}  // namespace tagnav::estimators::song
