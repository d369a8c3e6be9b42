// tight's start seeds (tight_start.hpp): each tag's distance is the upper median of its
// readings' implied distances, so one reading too strong (one antenna's multipath spike) does
// not choose where the hypotheses are laid.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tagnav/estimators/tight_start.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators::tight {
namespace {

TEST(TightStart, PerTagMedianByHand) {
  // GIVEN tag A read three times (2.0, 0.2, 2.2 m implied), B once (5.0 m) and C twice (0.3
  // and 3.1 m) WHEN reduced per tag THEN one seed each, in the order first read, at the upper
  // median: A 2.0 m (the middle of three), B 5.0 m, C 3.1 m (the larger of two).
  const Eigen::Vector3d a(10.0, 1.75, 0.0);
  const Eigen::Vector3d b(20.0, -1.75, 0.0);
  const Eigen::Vector3d c(30.0, 0.0, 0.0);
  const std::vector<SeedReading> readings{{a, 2.0}, {b, 5.0}, {a, 0.2},
                                          {c, 0.3}, {a, 2.2}, {c, 3.1}};
  const std::vector<SeedReading> seeds = per_tag_median(readings);
  ASSERT_EQ(seeds.size(), 3U);
  EXPECT_EQ(seeds[0].p_tag_enu, a);
  EXPECT_EQ(seeds[0].implied_distance_m, 2.0);
  EXPECT_EQ(seeds[1].p_tag_enu, b);
  EXPECT_EQ(seeds[1].implied_distance_m, 5.0);
  EXPECT_EQ(seeds[2].p_tag_enu, c);
  EXPECT_EQ(seeds[2].implied_distance_m, 3.1);
}

// Stations of the laid hypotheses nearest to `station` on a straight road along +x.
double nearest_station(const std::vector<StartHypothesis>& laid, double station) {
  double best = 1e9;
  for (const StartHypothesis& h : laid) best = std::min(best, std::abs(h.x(0) - station));
  return best;
}

TEST(TightStart, OneTooStrongReadingPerFarTagDoesNotMoveTheSearch) {
  // GIVEN a car at station 50 m of a straight two-lane road, reading two near tags (stations
  // 47 and 53) on four antennas at 7–9 m implied, and three far tags (stations 80, 95, 110) on
  // four antennas at their distance ±10 %, one of each far tag's readings 20 dB too strong
  // (implying a tenth of its distance, 3–6 m: the window's three strongest readings) WHEN the
  // hypotheses are laid THEN some lie within a station step of the car; laid from the three
  // strongest readings of distinct tags (the seeding before session 16) none lies within
  // 15 m of it.
  geo::RoadSpec spec;
  spec.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(300, 0, 0)};
  spec.lane_widths_m = {3.5, 3.5};
  const geo::Road road(spec);
  const site::TagDatabase tags;  // unused by lay_hypotheses
  std::vector<SeedReading> readings;
  for (const double station : {47.0, 53.0}) {
    for (const double d : {7.0, 7.5, 8.0, 9.0}) readings.push_back({{station, 0.0, 0.0}, d});
  }
  for (const double station : {80.0, 95.0, 110.0}) {
    const double d = station - 50.0;
    for (const double implied : {d, 1.1 * d, 0.9 * d, 0.1 * d}) {
      readings.push_back({{station, 0.0, 0.0}, implied});
    }
  }
  const StartPriors priors;
  TightOptions::Start options;
  options.max_hypotheses = 20000;
  constexpr double kMaxRangeM = 100.0;
  const std::vector<StartHypothesis> laid =
      lay_hypotheses(&road, tags, readings, priors, options, kMaxRangeM);
  ASSERT_FALSE(laid.empty());
  EXPECT_LE(nearest_station(laid, 50.0), options.station_step_m);

  const std::vector<SeedReading> strongest{
      {{80.0, 0.0, 0.0}, 3.0}, {{95.0, 0.0, 0.0}, 4.5}, {{110.0, 0.0, 0.0}, 6.0}};
  const std::vector<StartHypothesis> misled =
      lay_hypotheses(&road, tags, strongest, priors, options, kMaxRangeM);
  ASSERT_FALSE(misled.empty());
  EXPECT_GT(nearest_station(misled, 50.0), 15.0);
}

}  // namespace
}  // namespace tagnav::estimators::tight
