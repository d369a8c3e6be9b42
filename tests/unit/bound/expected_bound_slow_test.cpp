// compute_expected_bound (no noise drawn) against the bound of simulated drives with the
// readings they actually decoded, on a Togashi preset (docs/bound.md "Expected readings").
// Label `slow` (six simulated/expected drives).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::bound {
namespace {

std::string preset(const std::string& name) {
  const char* root = std::getenv("TAGNAV_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/scenarios/" + name + ".yaml";
}

TEST(ExpectedBound, MatchesTheDecodedReadingsBoundOnAverage) {
  // GIVEN togashi_main_2 (collisions, capture, fading, 8 antennas) and three seeds
  const sim::Scenario scenario = sim::load_scenario(preset("togashi_main_2"));
  BoundOptions options;
  options.summary_start_s = 1.0;  // after the prior
  options.summary_end_s = 100.0;
  double decoded = 0.0, expected = 0.0;
  for (const std::uint64_t seed : {101u, 102u, 103u}) {
    // WHEN both bounds are computed
    const BoundResult d = compute_scenario_bound(scenario, seed, options);
    const BoundResult e = compute_expected_bound(scenario, seed, options);
    ASSERT_EQ(d.epochs.size(), e.epochs.size());
    decoded += d.rms_horizontal_m / 3.0;
    expected += e.rms_horizontal_m / 3.0;
    for (const auto& epoch : e.epochs) ASSERT_TRUE(std::isfinite(epoch.horizontal_m));
  }
  // THEN they agree on average: the seed-to-seed spread of the decoded bound is ~5 % here
  // (seeds 1-3: 0.64-0.70 m), the expected one replaces the drawn collisions and fades by
  // their probabilities.
  EXPECT_NEAR(expected / decoded, 1.0, 0.08) << "expected " << expected << " decoded " << decoded;
}

}  // namespace
}  // namespace tagnav::bound
