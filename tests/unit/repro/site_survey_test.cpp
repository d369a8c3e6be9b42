// survey_site: the simulated site survey the demo ranges with (repro/site_survey.hpp).
#include "tagnav/repro/site_survey.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/sim/simulate.hpp"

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

// The survey drive of `tagnav calibrate --survey`: readings paired with the reference
// trajectory recover the simulator's image-law coefficients. Tolerances: 0.1 on Γ_wall and
// Γ_ceiling (the fit's scatter over the tuning seeds 101-105 is ~0.05 at a residual σ of
// ~3.4 dB); the tags lie on the road, so the floor image coincides with the tag and only
// r1 + 20 log10(1 + Γ_floor) is identified: within 1 dB (the Rician fading's mean in dB,
// ~-0.3 dB at K = 6 dB, is absorbed in it).
constexpr double kReflectionTol = 0.1;
constexpr double kFloorTagR1TolDb = 1.0;

TEST(SiteSurvey, TightLawRoundTripOnASimulatedSurveyDrive) {
  namespace tight = estimators::tight;
  const sim::Scenario scenario = preset_scenario("default");
  ASSERT_EQ(scenario.channel.propagation, sim::PropagationModel::kImage);
  const io::Dataset survey = sim::simulate(scenario, 101);
  const geo::Road road(*survey.meta.road);
  std::vector<tight::TrackPose> track;
  for (const auto& row : survey.groundtruth) track.push_back({row.t, row.position, row.yaw});
  tight::PairingSite site;
  site.tags = &survey.tags;
  site.antennas = &survey.meta.antennas;
  site.road = &road;
  tight::PairingCounts counts;
  const auto pairs = tight::pair_with_track(survey.rfid, track, site, &counts);
  EXPECT_EQ(counts.paired + counts.beyond_range, counts.readings);
  tight::SurveyLawOptions options;
  tight::ImageLaw geometry;
  geometry.width_m = road.width_m();
  geometry.height_m = road.spec().height_m;
  geometry.frequency_hz = scenario.channel.image.frequency_hz;
  options.image = geometry;
  const tight::SurveyLaw law = tight::fit_survey_law(pairs, options);
  ASSERT_TRUE(law.image_chosen) << law.reason;
  const auto& truth = scenario.channel.image;
  EXPECT_NEAR(law.image->wall_reflection, truth.wall_reflection, kReflectionTol);
  EXPECT_NEAR(law.image->ceiling_reflection, truth.ceiling_reflection, kReflectionTol);
  EXPECT_NEAR(law.image->r1 + 20.0 * std::log10(1.0 + law.image->floor_reflection),
              scenario.channel.r1_dbm + 20.0 * std::log10(1.0 + truth.floor_reflection),
              kFloorTagR1TolDb);
  EXPECT_LT(law.image_residuals.rms, 0.9 * law.distance_residuals.rms);
}

// The benchmark's survey (S §6.1 stands on the site's axis) fits tight's law too: the image
// law in the image-model tunnel, the log-distance law (n = 2, r1 = -70 dBm: T Table V, the
// channel of the Togashi profile) on the open road. Only four tags are surveyed, each with
// its own r1 (1 dB tag-to-tag spread), and the receiver sensitivity truncates the deep fades
// of the farthest stands (which flattens n), so r1 within 3 dB (it trades with n: 0.1 of n
// is ~1.2 dB of r1 at mid range) and n within 0.2.
constexpr double kStandR1TolDb = 3.0;
constexpr double kStandExponentTol = 0.2;
TEST(SiteSurvey, FitsTightsLawFromTheSurveyReadings) {
  SiteSurveyOptions options;
  options.model = ranging::ModelKind::kLogDistance;  // fast; tight's law is what is tested
  options.tight_law = true;
  const sim::Scenario tunnel = preset_scenario("default");
  const SiteSurvey in_tunnel = survey_site(tunnel, 1, options);
  ASSERT_TRUE(in_tunnel.tight_law.has_value());
  EXPECT_TRUE(in_tunnel.tight_law->image_chosen) << in_tunnel.tight_law->reason;
  const auto& truth = tunnel.channel.image;
  const auto& image = *in_tunnel.tight_law->image;
  EXPECT_NEAR(image.wall_reflection, truth.wall_reflection, kReflectionTol);
  EXPECT_NEAR(image.ceiling_reflection, truth.ceiling_reflection, kReflectionTol);
  EXPECT_NEAR(image.r1 + 20.0 * std::log10(1.0 + image.floor_reflection),
              tunnel.channel.r1_dbm + 20.0 * std::log10(1.0 + truth.floor_reflection),
              kStandR1TolDb);
  const SiteSurvey open = survey_site(preset_scenario("togashi_main_0p5"), 1, options);
  ASSERT_TRUE(open.tight_law.has_value());
  EXPECT_FALSE(open.tight_law->image_chosen) << open.tight_law->reason;
  EXPECT_NEAR(open.tight_law->distance.exponent, 2.0, kStandExponentTol);
  EXPECT_NEAR(open.tight_law->distance.r1, -70.0, kStandR1TolDb);
  EXPECT_FALSE(survey_site(tunnel, 1, {}).tight_law.has_value()) << "off by default";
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
