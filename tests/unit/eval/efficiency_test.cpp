// eval::efficiency: RMS error over RMS bound on the epochs both have.
#include "tagnav/eval/efficiency.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace tagnav::eval {
namespace {

bound::BoundResult constant_bound(double t0, double t1, double horizontal, double cross) {
  bound::BoundResult b;
  for (double t = t0; t <= t1 + 1e-9; t += 0.5) {
    bound::EpochBound e;
    e.t = t;
    e.horizontal_m = horizontal;
    e.cross_m = cross;
    e.along_m = std::sqrt(horizontal * horizontal - cross * cross);
    e.smooth_horizontal_m = 0.5 * horizontal;
    b.epochs.push_back(e);
  }
  return b;
}

TEST(Efficiency, RatioOfRmsErrorToRmsBoundOnCommonEpochs) {
  Metrics m;
  for (int k = 0; k <= 20; ++k) {
    EpochError e;
    e.t = 0.5 * k;  // 0 .. 10 s; the bound covers 2 .. 8 s
    e.horizontal_m = (k % 2 == 0) ? 3.0 : 4.0;
    e.has_road = true;
    e.lateral_m = (k % 2 == 0) ? 1.0 : -1.0;
    m.per_epoch.push_back(e);
  }
  const Efficiency e = efficiency(m, constant_bound(2.0, 8.0, 0.5, 0.2));
  ASSERT_TRUE(e.valid());
  EXPECT_EQ(e.epochs, 13u);  // t = 2, 2.5, ..., 8
  // 7 epochs at 3 m (even k = 4..16) and 6 at 4 m.
  const double rms = std::sqrt((7 * 9.0 + 6 * 16.0) / 13.0);
  EXPECT_NEAR(e.rms_horizontal_m, rms, 1e-12);
  EXPECT_NEAR(e.bound_horizontal_m, 0.5, 1e-12);
  EXPECT_NEAR(e.ratio_horizontal, rms / 0.5, 1e-12);
  EXPECT_NEAR(e.smooth_ratio_horizontal, rms / 0.25, 1e-12);
  EXPECT_EQ(e.cross_epochs, 13u);
  EXPECT_NEAR(e.ratio_cross, 1.0 / 0.2, 1e-12);
}

TEST(Efficiency, NoOverlapIsInvalid) {
  Metrics m;
  EpochError e;
  e.t = 20.0;
  m.per_epoch.push_back(e);
  EXPECT_FALSE(efficiency(m, constant_bound(0.0, 5.0, 1.0, 0.5)).valid());
  EXPECT_EQ(efficiency(m, constant_bound(0.0, 5.0, 1.0, 0.5)).cross_epochs, 0u);
}

}  // namespace
}  // namespace tagnav::eval
