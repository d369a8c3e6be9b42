// tagnav plan (repro/plan.hpp): T §VI's cost figures, the Pareto front on a hand-made set,
// strict plan-file errors, and a two-candidate sweep where more antennas must give a lower
// bound at the same cost (so only the 8-antenna car is on the front).
#include "tagnav/repro/plan.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tagnav/core/error.hpp"

namespace tagnav::repro {
namespace {

namespace fs = std::filesystem;

constexpr double kUsdTol = 1e-6;  // sums of a few products of round numbers

TEST(PlanCost, ReproducesTogashiSectionVI) {
  // GIVEN T §VI: a 4-lane road, tags every 1 m on its 5 lane boundaries = 5,000 tags per km,
  // 30 $ tags, 1 $ batteries lasting a year, tags living 5 years
  CostModel model;
  model.tag_usd = 30.0;
  const Cost cost = price(model, 5000.0);
  // THEN the installation is T's "about 150-thousand dollars"
  EXPECT_NEAR(cost.install_usd_per_km, 150000.0, kUsdTol);
  // and the yearly upkeep 5,000 batteries + 1,000 tags = 35 k$ (T: "about 14 batteries ... and
  // about 3 RFIDs daily", 36.5 k$ a year with its rounded daily counts)
  EXPECT_NEAR(cost.maintenance_usd_per_km_year, 5000.0 * 1.0 + 1000.0 * 30.0, kUsdTol);
  EXPECT_NEAR(5000.0 / 365.0, 14.0, 0.5);  // batteries per day
  EXPECT_NEAR(1000.0 / 365.0, 3.0, 0.5);   // tags per day
  EXPECT_NEAR(cost.total_usd_per_km, 150000.0 + 5.0 * 35000.0, kUsdTol);
  model.tag_lifetime_years = 0.0;
  EXPECT_THROW(model.validate(), Error);
}

TEST(PlanPareto, KeepsExactlyTheNonDominatedPoints) {
  const double nan = std::nan("");
  const std::vector<double> a{1.0, 2.0, 3.0, 4.0, nan, 2.0};
  const std::vector<double> b{5.0, 3.0, 4.0, 1.0, 0.0, 3.0};
  // (3, 4) is dominated by (2, 3); the NaN point is never on the front; equal points both stay.
  EXPECT_EQ(pareto_front(a, b), (std::vector<std::size_t>{0, 1, 3, 5}));
}

std::string small_plan(const std::string& extra = "") {
  return "road: {shape: straight, length_m: 1000, lanes: 2, lane_width_m: 3.5}\n"
         "profile: togashi\nspeed_kmh: 30\nsegment_m: 60\n"
         "sweep: {spacing_m: [2], layouts: [edges], antennas: [1, 8], tx_interval_s: [3]}\n" +
         extra;
}

TEST(PlanFile, ErrorsNameLineAndField) {
  auto error_of = [](const std::string& text) {
    try {
      (void)parse_plan(text, "p.yaml");
    } catch (const Error& e) {
      return e.where().field + "@" + std::to_string(e.where().line);
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error_of(small_plan("spede_kmh: 3\n")), "spede_kmh@6");
  EXPECT_EQ(error_of("road: {length_m: 100}\nsweep:\n  antennas: [3]\n"), "sweep.antennas[0]@3");
  EXPECT_EQ(error_of("road: {length_m: 100}\nsweep: {layouts: [roof]}\n"), "sweep.layouts[0]@2");
  EXPECT_EQ(error_of("profile: togashi\n"), "road@1");
  // Non-scalar keys and values are errors with their line, not yaml-cpp exceptions.
  EXPECT_EQ(error_of(small_plan("? [a]\n: 1\n")), "@6");
  EXPECT_EQ(error_of("road: {length_m: 100}\nprofile: [togashi]\n"), "profile@2");
  // A road value of the wrong kind reaches the scenario reader, which names it (parse_plan
  // or plan_scenario, whichever reads it first).
  auto simulate_plan = [](const std::string& text) {
    const PlanSpec odd = parse_plan(text, "p.yaml");
    (void)plan_scenario(odd, plan_candidates(odd).front());
  };
  EXPECT_THROW(simulate_plan("road: {shape: [straight], length_m: 1000}\n"
                             "sweep: {spacing_m: [2], layouts: [edges]}\n"),
               Error);
  EXPECT_THROW(simulate_plan("road: {length_m: long}\nsweep: {spacing_m: [2], layouts: [edges]}\n"),
               Error);
  const PlanSpec spec = parse_plan(small_plan(), "p.yaml");
  EXPECT_EQ(plan_candidates(spec).size(), 2U);
  // The straight road is cut to the simulated stretch.
  const sim::Scenario s = plan_scenario(spec, plan_candidates(spec).back());
  EXPECT_EQ(s.vehicle.antennas.size(), 8U);
  EXPECT_DOUBLE_EQ(s.channel.tx_interval_s, 3.0);
}

TEST(PlanRun, MoreAntennasLowerTheBoundAtTheSameCost) {
  // GIVEN one layout with a 1-antenna and an 8-antenna car
  const PlanSpec spec = parse_plan(small_plan(), "p.yaml");
  PlanOptions options;
  options.threads = 2;
  options.max_simulated = 1;
  options.methods = {"togashi"};
  options.target_lateral_p95_m = 100.0;  // reachable: the answer must be a front candidate
  const PlanResult result = run_plan(spec, options);
  ASSERT_EQ(result.rows.size(), 2U);
  const PlanRow& one = result.rows[0];
  const PlanRow& eight = result.rows[1];
  EXPECT_EQ(one.candidate.antennas, 1);
  // THEN both cost the same (the car is not priced per km), the tags are T's edges every 2 m
  EXPECT_DOUBLE_EQ(one.cost.total_usd_per_km, eight.cost.total_usd_per_km);
  EXPECT_NEAR(one.cost.tags_per_km, 1000.0, 40.0);  // 2 edges x 500 per km, cut-stretch ends
  // and eight antennas see more readings: a lower bound, so only they are on the front
  ASSERT_TRUE(std::isfinite(one.bound_cross_m));
  EXPECT_LT(eight.bound_cross_m, one.bound_cross_m);
  EXPECT_DOUBLE_EQ(eight.bound_lateral_p95_m, 1.959963984540054 * eight.bound_cross_m);
  EXPECT_TRUE(eight.pareto);
  EXPECT_FALSE(one.pareto);
  EXPECT_TRUE(eight.simulated);
  EXPECT_EQ(eight.best_method, "togashi");
  EXPECT_GE(eight.best_rms_m, 0.0);
  EXPECT_EQ(result.cheapest_by_bound, 1);

  const fs::path dir = fs::temp_directory_path() / ("tagnav_plan_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const auto files = write_plan_outputs(result, dir);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  EXPECT_TRUE(fs::exists(dir / "plan.html"));
  std::ifstream csv(dir / "plan.csv");
  std::string line;
  std::size_t lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 3U);  // header + 2 candidates
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tagnav::repro
