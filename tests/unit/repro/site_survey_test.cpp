// survey_site: the simulated site survey the demo ranges with (repro/site_survey.hpp).
#include "tagnav/repro/site_survey.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tagnav/core/error.hpp"
#include "tagnav/repro/presets.hpp"

namespace tagnav::repro {
namespace {

// A model generalises when its error on an independent survey of the same site is close to
// its error on its own samples: the LS-SVM's (γ, σ) are chosen by leave-one-out error, so a
// gap beyond 50 % (plus 0.5 m for the draw of 240-odd fading means) would mean over-fitting.
constexpr double kGeneralisationRatio = 1.5;
constexpr double kGeneralisationSlackM = 0.5;

TEST(SiteSurvey, SurveysTheScenarioChannelToItsReachWithItsMountingHeights) {
  const sim::Scenario scenario = preset_scenario("default");
  SiteSurveyOptions options;
  options.model = ranging::ModelKind::kLogDistance;  // fast; the geometry is what is tested
  const SiteSurvey survey = survey_site(scenario, 1, options);
  ASSERT_FALSE(survey.samples.samples.empty());
  double farthest = 0.0;
  for (const auto& s : survey.samples.samples) {
    // every distance is an integer multiple of the step
    EXPECT_NEAR(std::remainder(s.distance, options.step_m), 0.0, 1e-12) << s.distance;
    farthest = std::max(farthest, s.distance);
  }
  EXPECT_LE(farthest, std::min(scenario.channel.max_range_m, 30.0) + 1e-12);
  EXPECT_GT(farthest, 20.0) << "a 40 m channel must be surveyed beyond S's 9 m";
  double antenna_height = 0.0;
  for (const auto& a : scenario.vehicle.antennas) antenna_height += a.z();
  antenna_height /= static_cast<double>(scenario.vehicle.antennas.size());
  EXPECT_DOUBLE_EQ(survey.reader_height_m, antenna_height);
  EXPECT_DOUBLE_EQ(survey.tag_height_m, scenario.tags.front().boundaries.height_m);
  ASSERT_NE(survey.model, nullptr);
  EXPECT_NE(survey.description.find("default"), std::string::npos);
}

TEST(SiteSurvey, IsDeterministicPerSeedAndLssvmGeneralisesToAnIndependentSurvey) {
  const sim::Scenario scenario = preset_scenario("default");
  const SiteSurvey first = survey_site(scenario, 1);
  const SiteSurvey again = survey_site(scenario, 1);
  const SiteSurvey other = survey_site(scenario, 2);
  ASSERT_EQ(first.samples.samples.size(), again.samples.samples.size());
  for (const double rssi : {-60.0, -75.0, -85.0}) {
    EXPECT_EQ(first.model->distance(rssi), again.model->distance(rssi)) << rssi;
  }
  bool differs = false;
  for (std::size_t i = 0; i < std::min(first.samples.samples.size(), other.samples.samples.size());
       ++i) {
    differs = differs || first.samples.samples[i].rssi != other.samples.samples[i].rssi;
  }
  EXPECT_TRUE(differs) << "seed 2 must draw its own fading and shadowing";

  const double own = first.statistics.distance_error.rms;
  const double independent =
      ranging::evaluate(*first.model, other.samples.samples).distance_error.rms;
  EXPECT_TRUE(std::isfinite(own) && own > 0.0);
  EXPECT_LT(independent, kGeneralisationRatio * own + kGeneralisationSlackM)
      << "own " << own << " m, independent " << independent << " m";
}

TEST(SiteSurvey, UsableReachIsTheFarthestCandidateWithinTheLeaveOneOutError) {
  const sim::Scenario scenario = preset_scenario("default");
  const SiteSurvey chosen = survey_site(scenario, 1);
  EXPECT_GT(chosen.usable_range_m, 0.0);
  EXPECT_LE(chosen.loo_error_m, SiteSurveyOptions{}.max_loo_error_m);
  // A stricter bound can only shorten the reach, a looser one only lengthen it.
  SiteSurveyOptions strict;
  strict.max_loo_error_m = 0.5 * chosen.loo_error_m;
  SiteSurveyOptions loose;
  loose.max_loo_error_m = 4.0 * SiteSurveyOptions{}.max_loo_error_m;
  double strict_reach = 0.0;
  try {
    strict_reach = survey_site(scenario, 1, strict).usable_range_m;
  } catch (const Error&) {
    strict_reach = 0.0;  // no reach at all is "shorter" too
  }
  EXPECT_LT(strict_reach, chosen.usable_range_m);
  EXPECT_GE(survey_site(scenario, 1, loose).usable_range_m, chosen.usable_range_m);
  // 0 switches the selection off: the whole surveyed reach.
  SiteSurveyOptions off;
  off.max_loo_error_m = 0.0;
  EXPECT_DOUBLE_EQ(survey_site(scenario, 1, off).usable_range_m,
                   std::min(scenario.channel.max_range_m, 30.0));
  // The model is fitted on every location either way.
  EXPECT_EQ(chosen.statistics.distance_error.count, chosen.samples.samples.size());
}

TEST(SiteSurvey, RejectsBadOptions) {
  const sim::Scenario scenario = preset_scenario("default");
  SiteSurveyOptions options;
  options.step_m = 0.0;
  EXPECT_THROW((void)survey_site(scenario, 1, options), Error);
  options = {};
  options.max_distance_m = 0.2;  // not beyond one step
  EXPECT_THROW((void)survey_site(scenario, 1, options), Error);
  options = {};
  options.tags = 0;
  EXPECT_THROW((void)survey_site(scenario, 1, options), Error);
  options = {};
  options.max_loo_error_m = 1e-9;  // no reach ranges this well
  EXPECT_THROW((void)survey_site(scenario, 1, options), Error);
}

}  // namespace
}  // namespace tagnav::repro
