// Drift through GNSS gaps (eval/gnss_gaps.hpp): a hand-made drive at 10 m/s whose error grows
// by a known rate inside a 20 s gap.
#include <gtest/gtest.h>

#include <cmath>

#include "tagnav/core/error.hpp"
#include "tagnav/eval/gnss_gaps.hpp"

namespace tagnav::eval {
namespace {

// Truth along x at 10 m/s for 60 s (10 Hz); fixes at 1 Hz except inside (gap_begin, gap_end).
struct Drive {
  std::vector<io::GroundTruthRecord> truth;
  std::vector<io::GnssRecord> gnss;
  Metrics metrics;
};

Drive drive(double gap_begin, double gap_end, double growth_per_100m) {
  Drive d;
  for (int k = 0; k <= 600; ++k) {
    io::GroundTruthRecord r;
    r.t = 0.1 * k;
    r.position = Eigen::Vector3d(10.0 * r.t, 0.0, 0.0);
    d.truth.push_back(r);
  }
  for (int k = 0; k <= 60; ++k) {
    if (k > gap_begin && k < gap_end) continue;
    io::GnssRecord fix;
    fix.t = k;
    d.gnss.push_back(fix);
  }
  // Estimates every 0.5 s: error 0.3 m outside the gap, 0.3 m + growth * driven / 100 inside.
  for (int k = 0; k <= 120; ++k) {
    EpochError e;
    e.t = 0.5 * k;
    const double driven = e.t > gap_begin && e.t <= gap_end ? 10.0 * (e.t - gap_begin) : 0.0;
    e.horizontal_m = 0.3 + growth_per_100m * driven / 100.0;
    d.metrics.per_epoch.push_back(e);
  }
  return d;
}

TEST(GnssGapDrift, LinearGrowthIsMeasuredExactly) {
  const Drive d = drive(20.0, 40.0, 0.5);
  const auto gaps = gnss_gap_drift(d.metrics, d.truth, d.gnss);
  ASSERT_EQ(gaps.size(), 1u);
  const GnssGapDrift& g = gaps[0];
  EXPECT_DOUBLE_EQ(g.t_begin_s, 20.0);
  EXPECT_DOUBLE_EQ(g.t_end_s, 40.0);
  EXPECT_NEAR(g.distance_m, 200.0, 1e-9);
  EXPECT_EQ(g.epochs, 41u);  // t = 20, 20.5, ..., 40
  EXPECT_DOUBLE_EQ(g.error_begin_m, 0.3);
  EXPECT_NEAR(g.error_end_m, 0.3 + 0.5 * 2.0, 1e-12);
  EXPECT_NEAR(g.error_max_m, 1.3, 1e-12);
  EXPECT_NEAR(g.growth_m_per_100m, 0.5, 1e-12);
  EXPECT_NEAR(g.worst_m_per_100m, 0.5, 1e-12);
}

TEST(GnssGapDrift, ShortGapsAndShortDistancesAreNotRated) {
  // A 3 s gap is below the 5 s default: not a gap. A 6 s gap (60 m) is a gap, but shorter
  // than 100 m: no rate.
  EXPECT_TRUE(gnss_gap_drift(drive(20.0, 23.0, 1.0).metrics, drive(20.0, 23.0, 1.0).truth,
                             drive(20.0, 23.0, 1.0).gnss)
                  .empty());
  const Drive d = drive(20.0, 26.0, 1.0);
  const auto gaps = gnss_gap_drift(d.metrics, d.truth, d.gnss);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_NEAR(gaps[0].distance_m, 60.0, 1e-9);
  EXPECT_TRUE(std::isnan(gaps[0].growth_m_per_100m));
  EXPECT_TRUE(std::isnan(gaps[0].worst_m_per_100m));
  GnssGapOptions options;
  options.min_distance_m = 50.0;
  const auto rated = gnss_gap_drift(d.metrics, d.truth, d.gnss, options);
  ASSERT_EQ(rated.size(), 1u);
  EXPECT_NEAR(rated[0].growth_m_per_100m, 1.0, 1e-12);
}

TEST(GnssGapDrift, WorstPointCatchesAnErrorThatComesBack) {
  // The error rises by 3 m over the first 150 m and falls back by the gap's end: the net
  // growth is 0, the worst point 2 m per 100 m.
  Drive d = drive(20.0, 40.0, 0.0);
  for (auto& e : d.metrics.per_epoch) {
    if (e.t > 20.0 && e.t <= 35.0) e.horizontal_m = 0.3 + 0.02 * 10.0 * (e.t - 20.0);
    if (e.t > 35.0 && e.t <= 40.0) e.horizontal_m = 0.3 + 3.0 * (40.0 - e.t) / 5.0;
  }
  const auto gaps = gnss_gap_drift(d.metrics, d.truth, d.gnss);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_NEAR(gaps[0].growth_m_per_100m, 0.0, 1e-12);
  EXPECT_NEAR(gaps[0].worst_m_per_100m, 2.0, 1e-12);
  EXPECT_NEAR(gaps[0].error_max_m, 3.3, 1e-12);
}

TEST(GnssGapDrift, OptionsAreChecked) {
  GnssGapOptions options;
  options.min_gap_s = 0.0;
  EXPECT_THROW(options.validate(), Error);
  options = {};
  options.min_distance_m = std::nan("");
  EXPECT_THROW(options.validate(), Error);
}

}  // namespace
}  // namespace tagnav::eval
